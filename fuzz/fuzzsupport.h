#pragma once
// Shared pieces of the fuzz targets: a private scratch folder (on /dev/shm when it exists, so
// the file writes of each input stay in memory), writing an input to a file, and a small
// project fixture whose changes are rolled back after each input.

#include <handeye/project/project.h>

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>

namespace handeye::fuzz {

/// This process's scratch folder (created on first use, removed at exit).
const std::filesystem::path& scratch();

/// Writes size bytes to file (truncating); aborts when the file cannot be written.
void writeFile(const std::filesystem::path& file, const std::uint8_t* data, std::size_t size);

/// A project in the scratch folder with a 32x24 BGR image "img", a 16x16 grey image "grey"
/// (role validation) and the class "hand" with a mask on "img" (created on first use).
project::Project& fixtureProject();

/// Runs fn inside a transaction of the fixture project that is always rolled back, so every
/// input sees the same project. Returns what fn returned.
Result<void> rolledBack(const std::function<Result<void>()>& fn);

}  // namespace handeye::fuzz
