// COCO instances JSON (interchange::importCoco) into a fixture project with images "img" (32x24) and "grey" (16x16).
#include "importcommon.h"

#include <handeye/interchange/interchange.h>

using namespace handeye;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto file = fuzz::scratch() / "input.json";
  fuzz::writeFile(file, data, size);
  fuzz::checkImport([&](project::Project& p) -> Result<void> {
    auto done = interchange::importCoco(p, file);
    if (!done) return Error{done.error()};
    return success();
  });
  return 0;
}
