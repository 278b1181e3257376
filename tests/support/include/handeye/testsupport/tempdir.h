#pragma once
// A fresh folder under the system's temporary directory, removed with everything in it.

#include <filesystem>
#include <random>
#include <string>
#include <system_error>

namespace handeye::testsupport {

class TempDir {
 public:
  /// `prefix` names the folder ("handeye_evo_cli" -> /tmp/handeye_evo_cli_<random>).
  explicit TempDir(const std::string& prefix = "handeye_test") {
    std::random_device rd;
    m_path = std::filesystem::temp_directory_path() / (prefix + "_" + std::to_string(rd()));
    std::filesystem::create_directories(m_path);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(m_path, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;

  const std::filesystem::path& path() const { return m_path; }
  std::string str(const std::string& name) const { return (m_path / name).string(); }
  std::filesystem::path operator/(const std::string& name) const { return m_path / name; }

 private:
  std::filesystem::path m_path;
};

}  // namespace handeye::testsupport
