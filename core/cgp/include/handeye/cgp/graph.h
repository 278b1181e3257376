#pragma once
// The active graph of a genome as a picture (paper 000, Fig. 9): one box per active node with
// its function, parameters and a thumbnail of its output; inputs at the bottom, the thresholded
// output at the top. Rendering uses Graphviz `dot`. No Qt.

#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>

#include <opencv2/core.hpp>

#include <array>
#include <filesystem>
#include <string>

namespace handeye::cgp {

/// Graphviz text of the active graph. Nodes are named `in<k>` (inputs the graph reads),
/// `n<i>` (active node i) and `output` (the thresholded result). When `thumbDir` is non-empty
/// every box shows the image `<thumbDir>/in<k>.png`, `<thumbDir>/n<i>.png` or
/// `<thumbDir>/output.png` (see writeThumbnails). The genome must be valid.
std::string graphDot(const Genome& g, const std::string& thumbDir = {});

/// Runs the filter on `inputs` (seven CV_32FC1 planes of one size) and writes the thumbnails
/// graphDot refers to into `dir` (created): outputs min-max scaled to 8 bits, `width` pixels
/// wide keeping the aspect ratio. Fails on an invalid genome, bad inputs or a failed write.
Result<void> writeThumbnails(const Genome& g, const std::array<cv::Mat, kInputCount>& inputs,
                             const std::filesystem::path& dir, int width = 64);

/// Writes the active graph with thumbnails of every node's output on `inputs`. By extension of
/// `out`: ".dot" (thumbnails beside it in `<stem>_thumbs/`, referenced relatively), ".svg"
/// (stand-alone: thumbnails embedded as data URIs) or ".png" (rendered). Fails with "graph
/// file 'x.txt' must end in .dot, .svg or .png", "graphviz 'dot' was not found; install the
/// graphviz package", "graphviz 'dot' failed: <its stderr>", or the write/input error.
Result<void> writeGraph(const Genome& g, const std::array<cv::Mat, kInputCount>& inputs,
                        const std::filesystem::path& out);

}  // namespace handeye::cgp
