// Genome JSON (cgp::fromJson), the format of stored bests, checkpoints and `evolve apply
// --genome`. Property: whatever parses is valid, and serialising it again gives JSON that parses
// back to the same serialisation.
#include <handeye/cgp/genome.h>

#include <cstdio>
#include <cstdlib>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string json(reinterpret_cast<const char*>(data), size);
  auto genome = handeye::cgp::fromJson(json);
  if (!genome) {
    if (genome.message().empty()) std::abort();  // every refusal says why
    return 0;
  }
  if (!handeye::cgp::validate(*genome)) std::abort();
  const std::string again = handeye::cgp::toJson(*genome);
  auto reparsed = handeye::cgp::fromJson(again);
  if (!reparsed || handeye::cgp::toJson(*reparsed) != again) {
    std::fprintf(stderr, "round trip differs: %s\n", reparsed.message().c_str());
    std::abort();
  }
  (void)handeye::cgp::activeNodes(*genome);
  return 0;
}
