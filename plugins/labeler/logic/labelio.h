#pragma once
// The labeler's import / export: thin calls into core/interchange (PNG mask folders, COCO,
// labelme) on one label class, each all-or-nothing (nothing is saved when any input is bad).

#include <handeye/common/result.h>
#include <handeye/project/project.h>

#include <string>
#include <vector>

namespace handeye::labeler {

/// What an import did.
struct ImportSummary {
  int imported = 0;                   ///< masks saved as new revisions
  std::vector<std::string> skipped;   ///< entries that match no project image
  std::vector<std::string> warnings;  ///< other things ignored (e.g. unsupported shapes)
};

/// Imports a labelme JSON file (polygons of the image it names) as a new mask revision of
/// `cls`. Polygons outside the image, malformed JSON or an
/// unknown image fail and save nothing.
Result<ImportSummary> importLabelmeFile(project::Project& p, project::Id cls, const std::string& path);
/// Imports a folder of PNG masks matched to images by file stem; wrong sizes fail, nothing saved.
/// `labels`: which pixels are the class (imaging::parseMaskValues; empty: 0/non-zero masks).
Result<ImportSummary> importMaskFolder(project::Project& p, project::Id cls, const std::string& dir,
                                       const std::string& labels = {});
/// Imports COCO JSON annotations (polygons or RLE) into `cls`.
Result<ImportSummary> importCocoFile(project::Project& p, project::Id cls, const std::string& path);
/// Writes the latest mask of every image of `cls` as <image>.png into `dir`.
Result<int> exportMaskFolder(project::Project& p, project::Id cls, const std::string& dir);
/// Writes the latest masks of `cls` as COCO JSON (RLE, one object per connected part).
Result<int> exportCocoFile(project::Project& p, project::Id cls, const std::string& path);

}  // namespace handeye::labeler
