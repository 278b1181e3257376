#pragma once
// The demo project, created once per test binary (creation renders every scene) and copied for
// each test that changes it. Link handeye::demo.

#include <handeye/demo/demo.h>
#include <handeye/testsupport/tempdir.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace handeye::testsupport {

inline std::filesystem::path demoTemplate() {
  static TempDir dir("handeye_demo_template");
  static std::filesystem::path file = [] {
    std::filesystem::path f = dir.path() / "demo.handeye";
    auto r = demo::createDemoProject(f, 1);
    EXPECT_TRUE(r.ok()) << r.message();
    return f;
  }();
  return file;
}

/// A copy of the demo project in `dir`, named `name`.
inline std::filesystem::path copyDemo(const TempDir& dir, const std::string& name = "demo.handeye") {
  std::filesystem::path out = dir.path() / name;
  std::filesystem::copy_file(demoTemplate(), out);
  return out;
}

}  // namespace handeye::testsupport
