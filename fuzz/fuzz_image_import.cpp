// An image file (interchange::importImages): the first byte picks the extension (png, jpg, bmp,
// tif), the rest is the file "new.<ext>" of an image folder.
#include "importcommon.h"

#include <handeye/interchange/interchange.h>

using namespace handeye;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size < 1) return 0;
  static const char* const kExtensions[] = {".png", ".jpg", ".bmp", ".tif"};
  const std::string ext = kExtensions[data[0] % 4];
  const auto dir = fuzz::scratch() / "images";
  std::error_code ec;
  std::filesystem::remove_all(dir, ec);
  std::filesystem::create_directories(dir, ec);
  fuzz::writeFile(dir / ("new" + ext), data + 1, size - 1);
  fuzz::checkImport([&](project::Project& p) -> Result<void> {
    auto before = p.images();
    auto done = interchange::importImages(p, dir);
    if (!done) return Error{done.error()};
    // A successful import stores pixels that load at their recorded size: one image per page,
    // none when the project holds the pixels already (the fixture's own images, as seeds).
    auto after = p.images();
    if (!before || !after || *done < 0 || after->size() != before->size() + static_cast<std::size_t>(*done))
      std::abort();
    for (const auto& im : *after) {
      auto pixels = p.loadImage(im.id);
      if (!pixels || pixels->cols != im.width || pixels->rows != im.height) std::abort();
    }
    return success();
  });
  return 0;
}
