#pragma once
// What a finished run gives the user: the exported C++ filter, the Fig. 9 graph and the filter
// applied to images. Shared by the `evolve export|graph|apply` commands and the page. No Qt.

#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>
#include <handeye/imaging/imaging.h>
#include <handeye/project/project.h>

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace handeye::evolution {

/// Where a run's filter was evolved: its class and working size (from the run's dataset record).
struct RunFilter {
  cgp::Genome genome;
  std::string className;  ///< empty for a genome read from a file
  cv::Size workingSize;   ///< empty: filter every image at its own size
};
/// The best genome of a run with the class and working size it was evolved for.
Result<RunFilter> filterOfRun(project::Project& project, project::Id runId);

/// Result of exportRun.
struct ExportResult {
  std::filesystem::path dir;
  std::vector<std::string> files;  ///< relative paths of the written files, sorted
  project::Id artefactId = 0;      ///< the stored "cgp-export" artefact
};
/// Exports the run's best filter with cgp::exportFilter into `dir` (overwriting an earlier export
/// of ours) and stores the exported files as an artefact (kind "cgp-export", name
/// "run-<id>-export", data = JSON {"format":"handeye-cgp-export","files":{path: text}}).
/// `name` is the export's program name; empty gives "run<id>_<class>".
Result<ExportResult> exportRun(project::Project& project, project::Id runId,
                               const std::filesystem::path& dir, const std::string& name = {});

/// Writes the graph of the run's best genome to `out` (.svg, .png or .dot) with thumbnails of
/// the project image `imageName` (empty: the run's first training image). Returns the image name.
Result<std::string> graphOfRun(project::Project& project, project::Id runId,
                               const std::filesystem::path& out, const std::string& imageName = {});

/// The filter to apply: a run's best (runId > 0) or a genome JSON file.
struct ApplySource {
  project::Id runId = 0;
  std::filesystem::path genomeFile;
};
/// One applied image.
struct ApplyItem {
  std::string image;                 ///< the argument as given
  std::filesystem::path maskFile;    ///< <out>/<stem>.png, 0/255 at the image's size
  std::filesystem::path overlayFile; ///< <out>/<stem>_overlay.png, empty without ground truth
  int foreground = 0;                ///< foreground pixels of the mask
  double mcc = 0.0;                  ///< against the ground truth (when there is one)
  double iou = 0.0;
  imaging::ObjectErrors objects;     ///< missed and false objects (when there is a truth)
};
/// Applies the filter to every image (a file path, or the name of a project image) and writes
/// `<stem>.png` masks plus `<stem>_overlay.png` (Fig. 5: green TP, red FN, blue FP) for project
/// images that have a mask of the filter's class. All inputs are checked before any file is
/// written ("image 'x' is neither a file nor an image of 'p.handeye'", duplicate stems).
Result<std::vector<ApplyItem>> applyToImages(project::Project& project, const ApplySource& source,
                                             const std::vector<std::string>& images,
                                             const std::filesystem::path& outDir);

}  // namespace handeye::evolution
