#pragma once
// The capture path of section 3.1 (icVision): a filter segments the left and right camera
// image, the largest blob's centroid gives v0..v3, the encoders v4..v12. Frames come from a
// streaming source (image pairs + encoders) so a robot bridge can feed them; two sources are
// here: the simulator rendering the table grid, and a replay of a recorded folder. No Qt.

#include <handeye/common/result.h>
#include <handeye/localize/features.h>
#include <handeye/localize/simulator.h>

#include <opencv2/core.hpp>

#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace handeye::localize {

/// One synchronised reading: both images, the nine encoders and (when known) the true position.
struct Frame {
  std::string id;
  cv::Mat left, right;  ///< BGR
  Joints encoders{};
  std::optional<Target> truth;
  int point = -1, pose = -1;
  std::vector<double> trueJoints;  ///< simulator only
};

/// A stream of frames. next() gives nullopt at the end, an error when a frame cannot be read.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  virtual Result<std::optional<Frame>> next() = 0;
  /// "simulator", "replay".
  virtual std::string kind() const = 0;
};

/// The simulator's table grid rendered as image pairs: posesPerPoint poses per reference
/// point; one pose in ten is a free random pose (the stochastic controller does not always
/// keep the block in view), so some frames miss the object.
class SimulatorSource : public FrameSource {
 public:
  SimulatorSource(const Simulator& sim, int posesPerPoint, std::uint64_t seed);
  Result<std::optional<Frame>> next() override;
  std::string kind() const override { return "simulator"; }

 private:
  const Simulator& m_sim;
  std::vector<Eigen::Vector3d> m_points;
  int m_poses;
  int m_point = 0, m_pose = 0;
  std::uint64_t m_rng;
};

/// A recorded folder: frames.csv with a header naming `frame` and v4..v12 (optionally p0..p2
/// and point), and the images <frame>_left.png / <frame>_right.png beside it.
class ReplaySource : public FrameSource {
 public:
  /// Reads frames.csv; fails naming the file and line on a missing column or bad number.
  static Result<std::unique_ptr<ReplaySource>> open(const std::filesystem::path& dir);
  Result<std::optional<Frame>> next() override;
  std::string kind() const override { return "replay"; }

 private:
  std::filesystem::path m_dir;
  std::vector<Frame> m_frames;  ///< without images; loaded in next()
  std::size_t m_at = 0;
};

/// Writes frames as a folder ReplaySource reads (frames.csv + PNGs).
Result<void> writeReplayFolder(const std::filesystem::path& dir, const std::vector<Frame>& frames);

/// A segmentation filter: BGR image in, 0/255 CV_8UC1 mask of the image's size out.
using SegmentFn = std::function<Result<cv::Mat>(const cv::Mat& bgr)>;
/// The red-object colour threshold of Fig. 3: R > 100, R > 1.8 G, R > 1.8 B.
cv::Mat redThreshold(const cv::Mat& bgr);

/// The largest blob of a mask: its centroid, or the reason there is none ("the object is not
/// found in the left image", "ambiguous blobs in the right image: 2 of similar size").
struct BlobResult {
  std::optional<cv::Point2d> centroid;
  std::string rejection;
};
BlobResult largestBlob(const cv::Mat& mask, const std::string& which, int minArea = 6);

/// A dataset row from a frame: features from the blob centroids and encoders; a rejected row
/// (reason set) when either image has no clear blob. Errors only from the filter itself.
Result<Sample> captureSample(const Frame& frame, const SegmentFn& filter);

}  // namespace handeye::localize
