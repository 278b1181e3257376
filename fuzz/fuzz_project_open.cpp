// Project::open on arbitrary bytes: read-only first (what `project info` and the GUI do), then
// writable (migrations). Property: an open either fails with a message or yields a project whose
// every listed image and mask either loads or fails with a message.
#include "fuzzsupport.h"

#include <cstdio>
#include <cstdlib>

namespace fs = std::filesystem;
using namespace handeye;

namespace {

void readEverything(project::Project& p) {
  if (auto images = p.images()) {
    int n = 0;
    for (const auto& im : *images) {
      if (++n > 8) break;
      auto pixels = p.loadImage(im.id);
      if (pixels && (pixels->cols != im.width || pixels->rows != im.height)) std::abort();
    }
    if (auto classes = p.classes())
      for (const auto& c : *classes) {
        if (auto masks = p.latestMasks(c.id))
          for (const auto& m : *masks) (void)p.loadMask(m.imageId, c.id, m.revision);
      }
  }
  (void)p.artefacts();
  if (auto runs = p.runs())
    for (const auto& r : *runs) {
      (void)p.generationStats(r.id);
      (void)p.bests(r.id);
      (void)p.latestCheckpoint(r.id);
    }
}

void clean(const fs::path& file) {
  std::error_code ec;
  for (const char* suffix : {"", "-wal", "-shm", "-journal"}) fs::remove(file.string() + suffix, ec);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const fs::path file = fuzz::scratch() / "input.handeye";
  clean(file);
  fuzz::writeFile(file, data, size);
  for (bool readOnly : {true, false}) {
    auto opened = project::Project::open(file, readOnly);
    if (!opened) {
      if (opened.message().empty()) std::abort();
      continue;
    }
    readEverything(**opened);
    if (!readOnly) (void)(*opened)->integrityCheck();
  }
  clean(file);
  return 0;
}
