// A mask file (interchange::importMasks): the input is the file "img.png" of a mask folder (any
// format imgcodecs recognises by content), imported for the 32x24 image "img".
#include "importcommon.h"

#include <handeye/interchange/interchange.h>

using namespace handeye;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto dir = fuzz::scratch() / "masks";
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  fuzz::writeFile(dir / "img.png", data, size);
  fuzz::checkImport([&](project::Project& p) -> Result<void> {
    auto done = interchange::importMasks(p, dir, "hand");
    if (!done) return Error{done.error()};
    return success();
  });
  return 0;
}
