#pragma once
// Incremental SHA-256 (FIPS 180-4), private to core/project: content hashes of images.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace handeye::project::detail {

/// Streaming SHA-256: update() any number of times, then hex() once.
class Sha256 {
 public:
  Sha256();
  /// Feeds bytes into the hash.
  void update(const void* data, std::size_t size);
  /// Finishes the hash and returns 64 lower-case hex digits; the object is spent afterwards.
  std::string hex();

 private:
  void block(const std::uint8_t* p);
  std::array<std::uint32_t, 8> m_h;
  std::array<std::uint8_t, 64> m_buffer{};
  std::size_t m_used = 0;
  std::uint64_t m_bytes = 0;
};

}  // namespace handeye::project::detail
