#pragma once
// Helpers shared by the interchange sources (private).

#include <handeye/interchange/interchange.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace handeye::interchange::detail {

/// A checked mask waiting to be saved.
struct PendingMask {
  project::Id image = 0;
  std::string imageName;
  std::string className;
  cv::Mat mask;  ///< CV_8UC1, the image's size
};

/// "640x480".
std::string sizeText(int width, int height);
/// Quoted path as the user wrote it: 'm/img_004.png'.
std::string quoted(const std::filesystem::path& p);

/// Saves the masks in one transaction, creating missing classes (colour from `colors` or a
/// default palette); calls `onImported` per mask after the commit. Returns the count.
Result<int> saveMasks(project::Project& project, const std::vector<PendingMask>& masks,
                      const std::map<std::string, std::string>& colors, const std::string& note,
                      const Progress& onImported);

/// Project images by name.
Result<std::map<std::string, project::ImageInfo>> imagesByName(project::Project& project);

/// Standard base64 (RFC 4648, "+/", padding optional, whitespace skipped), as Python's
/// b64encode writes it; "character '%' at 12 is not base64" and the like.
Result<std::vector<std::uint8_t>> decodeBase64(const std::string& text);

/// Reads a whole file; "cannot read 'x': reason".
Result<std::string> readFile(const std::filesystem::path& file);

}  // namespace handeye::interchange::detail
