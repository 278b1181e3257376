#pragma once
// What the Evolution page shows of a run's current best: the Fig. 2 rows (input, ground truth,
// filter output, thresholded output, overlay) per dataset image, the readable exported code
// and the Fig. 9 graph. Plain C++ over the core libraries (no Qt), computed off the GUI thread.

#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>
#include <handeye/imaging/imaging.h>
#include <handeye/project/project.h>

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace handeye::evolution {

/// One row of the Fig. 2 grid. All images are 8-bit BGR at the image's size.
struct PreviewRow {
  std::string name;
  bool validation = false;
  cv::Mat input;        ///< grey input
  cv::Mat truth;        ///< ground-truth mask (white on black)
  cv::Mat output;       ///< filter output, min-max scaled
  cv::Mat thresholded;  ///< thresholded output (white on black)
  cv::Mat overlay;      ///< Fig. 2 overlay: prediction tinted over the grey input
  cv::Mat confusion;    ///< Fig. 5 overlay: green TP, red FN, blue FP
  double mcc = 0.0;     ///< of this image
  bool hasTruth = true; ///< false for a project image without a mask of the class (truth black)
  imaging::ObjectErrors objects;  ///< missed and false objects (when hasTruth)
};

/// Everything the page shows of one best genome.
struct BestPreview {
  std::int64_t runId = 0;
  std::int64_t bestRowId = 0;  ///< BestRecord::rowId the preview was made for
  cgp::Genome genome;
  std::vector<PreviewRow> rows;
  std::string code;  ///< filter.cpp as `evolve export` writes it
  std::string svg;   ///< the Fig. 9 graph as stand-alone SVG; empty with graphError set
  std::string graphError;
};

/// The figures of a run's stored result JSON the runs table shows; -1 where absent (a run that
/// is still going has no result yet).
struct RunFigures {
  double trainMcc = -1.0;
  double validationMcc = -1.0;
  double evaluations = -1.0;
  double skipped = -1.0;
  double validationImages = -1.0;  ///< 0: the run had none (show "none", not an MCC)
};
RunFigures runFigures(const std::string& resultJson);

/// Whether a run was evolved with validation images, from its stored dataset JSON. A run made
/// with --allow-no-validation has none: its validation figures are shown as "none", not 0.
bool runHasValidation(const std::string& datasetJson);
/// Whether a run's vote is validated out of fold, from its stored settings JSON: several groups
/// with --group-data folds. Its final filter's validation figure is then each group's filter on
/// its own fold, not the vote on the validation images (which trained two of its members).
bool runValidatesOutOfFold(const std::string& settingsJson);

/// Computes the preview of `genomeJson` on the dataset of run `runId` of `projectFile`, opening
/// its own read-only connection (safe on a worker thread). `withGraph` renders the graph with
/// Graphviz (slower). Fails when the run, its dataset or the genome cannot be read.
Result<BestPreview> makeBestPreview(const std::filesystem::path& projectFile, std::int64_t runId,
                                    const std::string& genomeJson, bool withGraph = true);

/// The Fig. 2 rows of `genomeJson` applied to project images `images` (any role, labelled or
/// not), at the working size of run `runId`: the ground truth is the latest mask of the run's
/// class when the image has one (hasTruth, mcc), black otherwise. Opens its own read-only
/// connection (safe on a worker thread). Fails for an unknown run or image.
Result<std::vector<PreviewRow>> applyPreview(const std::filesystem::path& projectFile, std::int64_t runId,
                                             const std::string& genomeJson,
                                             const std::vector<project::Id>& images);

}  // namespace handeye::evolution
