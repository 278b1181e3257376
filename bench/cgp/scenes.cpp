// handeye_bench_scenes OUT_DIR COUNT WIDTHxHEIGHT
// Writes COUNT demo fingertip scenes (projects/demo's icub-fingertips task, rendered at the given
// size from consecutive seeds) as OUT_DIR/images/*.png and their exact masks as
// OUT_DIR/masks/*.png, for the memory benchmark (bench/cgp/memory.sh). Every scene of a seed is
// used, whatever its role in the demo project.
#include <handeye/demo/demo.h>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;

int main(int argc, char** argv) {
  int count = 0, width = 0, height = 0;
  if (argc != 4 || (count = std::atoi(argv[2])) <= 0 || std::sscanf(argv[3], "%dx%d", &width, &height) != 2 ||
      width < 32 || height < 32) {
    std::fprintf(stderr, "usage: handeye_bench_scenes OUT_DIR COUNT WIDTHxHEIGHT (COUNT > 0, sizes >= 32)\n");
    return 2;
  }
  const fs::path out = argv[1];
  std::error_code ec;
  fs::create_directories(out / "images", ec);
  fs::create_directories(out / "masks", ec);
  int written = 0;
  for (std::uint64_t seed = 2; written < count; ++seed)
    for (const auto& scene : handeye::demo::icubFingertipTask(seed, {width, height})) {
      if (written == count) break;
      char name[64];
      std::snprintf(name, sizeof name, "scene_%04d.png", written);
      if (!cv::imwrite((out / "images" / name).string(), scene.image) ||
          !cv::imwrite((out / "masks" / name).string(), scene.mask)) {
        std::fprintf(stderr, "error: %s: cannot write\n", (out / "images" / name).c_str());
        return 1;
      }
      ++written;
    }
  std::printf("%d scenes of %dx%d in %s\n", written, width, height, out.c_str());
  return 0;
}
