#pragma once
// The labeler's import / export: thin calls into core/interchange (PNG mask folders, COCO,
// labelme) on one label class, each all-or-nothing (nothing is saved when any input is bad).

#include <handeye/common/result.h>
#include <handeye/project/project.h>

#include <string>

namespace handeye::labeler {

/// Imports a labelme JSON file (polygons of the image it names) as a new mask revision of
/// `cls`. Returns the number of masks saved. Polygons outside the image, malformed JSON or an
/// unknown image fail and save nothing.
Result<int> importLabelmeFile(project::Project& p, project::Id cls, const std::string& path);
/// Imports a folder of PNG masks matched to images by file stem; wrong sizes fail, nothing saved.
Result<int> importMaskFolder(project::Project& p, project::Id cls, const std::string& dir);
/// Imports COCO JSON annotations (polygons or RLE) into `cls`.
Result<int> importCocoFile(project::Project& p, project::Id cls, const std::string& path);
/// Writes the latest mask of every image of `cls` as <image>.png into `dir`.
Result<int> exportMaskFolder(project::Project& p, project::Id cls, const std::string& dir);
/// Writes the latest masks of `cls` as COCO JSON (RLE).
Result<int> exportCocoFile(project::Project& p, project::Id cls, const std::string& path);

}  // namespace handeye::labeler
