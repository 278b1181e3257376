#pragma once
// Export of an evolved filter as a small stand-alone C++ program (paper 000, Listing 1): readable
// cv::Mat code, one line per active node, built by the robot with CMake and OpenCV only. No Qt.

#include <handeye/cgp/genome.h>
#include <handeye/common/result.h>

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <utility>
#include <vector>

namespace handeye::cgp {

/// What an export is called and what its README says about where it came from.
struct ExportOptions {
  /// CMake project and executable name: letters, digits, '_' and '-', starting with a letter.
  std::string name = "handeye_filter";
  /// Size the filter was evolved at; images are resized to it (INTER_AREA) before filtering.
  /// Empty: every image is filtered at its own size.
  cv::Size working{};
  /// C++ class holding the filter (a C++ identifier, not a keyword).
  std::string className = "Filter";
  /// Free text naming the source, e.g. "project hands.handeye, run 12 (seed 1), generation 3400".
  std::string source;
  /// Rows of the README score table, e.g. {"training MCC", "0.912"}, {"validation MCC", "0.874"}.
  std::vector<std::pair<std::string, std::string>> scores;
  /// Replace `dir` when it holds a previous export of ours (never anything else).
  bool overwrite = false;
};

/// Writes the export folder `dir`: filter.h / filter.cpp (the readable filter), cgpruntime.h /
/// cgpruntime.cpp (the function set, byte-identical to the engine's), main.cpp (the CLI
/// `<name> [--raw] OUT_DIR IMAGE...`), CMakeLists.txt, genome.json, README.md and a
/// .handeye-export marker. The folder is written to a temporary sibling and renamed into place,
/// so `dir` never holds half an export. Fails on an invalid genome or options ("export name
/// 'a b' must ..."), when `dir` exists and is not empty and is not a previous export ("'x' is
/// not empty and is not a handeye export; choose an empty or new folder"), when it is a previous
/// export and overwrite is off ("'x' already holds an export; set overwrite to replace it"), or
/// when writing fails (message names the file).
Result<void> exportFilter(const Genome& g, const std::filesystem::path& dir,
                          const ExportOptions& options);

/// The text of filter.cpp that exportFilter writes (for previews). The genome must be valid.
std::string exportedFilterSource(const Genome& g, const ExportOptions& options);

/// The function set's sources embedded in this binary (what exports copy), byte for byte.
std::string embeddedRuntimeHeader();
/// See embeddedRuntimeHeader().
std::string embeddedRuntimeSource();

}  // namespace handeye::cgp
