#pragma once
// A recording: the in-hand views of one grasp and what is known about them, in the import
// layout (README "Mesh recordings"), one folder per recording named like the recording:
//   images/view_K.png   RGB image of view K
//   masks/view_K.png    object mask, 0 / 255
//   views.csv           view,qw,qx,qy,qz,fx,fy,cx,cy,d00,d01,...,d77
//   ground_truth.xyz    optional: "x y z" in mm per line, world frame
//   gt_masks/view_K.png optional: ground-truth masks (mask IoU)
//   approach.csv        optional: frame,qw,qx,qy,qz,distance_mm (grasp replay)
//   recording.json      optional: {"object": NAME, ...}; without it the object is the folder
//                       name up to its first '-'

#include <handeye/common/result.h>
#include <handeye/mesh/grasp.h>
#include <handeye/mesh/view.h>

#include <opencv2/core.hpp>

#include <filesystem>
#include <string>
#include <vector>

namespace handeye::mesh {

struct RecordedView {
  int index = 0;
  cv::Mat image;    ///< CV_8UC3 BGR
  cv::Mat mask;     ///< CV_8UC1 0 / 255
  cv::Mat gtMask;   ///< CV_8UC1 0 / 255, empty when unknown
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();
  Intrinsics intrinsics;
  DepthGrid depth{};
};

struct Recording {
  std::string name;
  std::string object;
  std::string metaJson = "{}";        ///< recording.json's content (simulator settings ...)
  std::vector<RecordedView> views;
  std::vector<Vec3> groundTruth;      ///< empty when unknown
  std::vector<ApproachFrame> approach;
};

/// The 73 column names of views.csv in order.
std::vector<std::string> viewsCsvColumns();

/// Reads a recording folder. Every problem is one line naming the file: a missing views.csv, a
/// header without some columns ("views.csv lacks the columns d76, d77"), a number that does not
/// parse, a quaternion that is not unit length ("views.csv line 3 (view 2): quaternion has length
/// 0.870, expected 1"), a missing or unreadable image or mask, a mask whose size differs from its
/// image's, a bad line in ground_truth.xyz. Depth zones may be 0 or NaN (invalid zones, handled
/// by the pipeline).
Result<Recording> readRecording(const std::filesystem::path& dir);

/// Writes a recording in the import layout into dir (created; existing files are replaced).
Result<void> writeRecording(const Recording& rec, const std::filesystem::path& dir);

/// The pipeline's input for one recorded view.
ViewInput viewInput(const RecordedView& v);

}  // namespace handeye::mesh
