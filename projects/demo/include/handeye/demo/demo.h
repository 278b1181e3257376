#pragma once
// The embedded demo project: synthetic scenes in the spirit of the papers, from a fixed seed,
// nothing downloaded. No Qt.

#include <handeye/common/result.h>
#include <handeye/project/project.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace handeye::demo {

struct DemoImage {
  std::string name;   ///< e.g. "nao_03", "icub_11"
  cv::Mat image;      ///< 8-bit BGR
  cv::Mat mask;       ///< 8-bit 0/255 exact ground truth
  project::Role role = project::Role::Train;
};

/// Nao-like task: three uniformly white fingers on a hand moving through a cluttered, textured
/// scene with varying lighting and blur; 8 images, one of them validation. Class "nao-hand".
std::vector<DemoImage> naoHandTask(std::uint64_t seed = 1, cv::Size size = {320, 240});
/// iCub-like fingertip task: dark rubber fingertips with dark distractors (chair legs, computer
/// cases); 10 training + 4 validation images. Class "icub-fingertips".
std::vector<DemoImage> icubFingertipTask(std::uint64_t seed = 2, cv::Size size = {320, 240});

/// Creates OUT.handeye with both tasks (classes "nao-hand" and "icub-fingertips"), the simulated
/// localization dataset "table" (1033 rows) and one simulated two-view mesh recording per test
/// object ("banana-demo" ... "hammer-demo"). Fails when
/// the file exists. Deterministic: the same seed gives byte-identical images and masks.
Result<void> createDemoProject(const std::filesystem::path& out, std::uint64_t seed = 1);

}  // namespace handeye::demo
