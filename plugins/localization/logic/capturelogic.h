#pragma once
// `locate capture`: frames from the simulator or a recorded folder, segmented by a colour
// threshold or an evolved CGP filter of the project, stored as a dataset with the rejected
// frames and their reasons.

#include "loclogic.h"

#include <handeye/localize/capture.h>

#include <map>
#include <string>

namespace handeye::localization {

struct CaptureRequest {
  std::string filter = "threshold";  ///< "threshold" or an evolution run id
  std::string replayDir;             ///< empty: the simulator
  int posesPerPoint = 4;
  std::uint64_t seed = 1;
  std::string name = "capture";
};

struct CaptureResult {
  StoredDataset stored;
  std::map<std::string, int> reasons;  ///< rejection reason -> frames
};

/// The segmentation filter named by `filter`: the red threshold or run RUN's best genome.
Result<localize::SegmentFn> segmentFilter(project::Project& p, const std::string& filter);

/// Captures every frame of the source and stores the dataset (one transaction). Fails without
/// storing anything when the filter finds the object in no frame.
Result<CaptureResult> capture(project::Project& p, const CaptureRequest& request);

}  // namespace handeye::localization
