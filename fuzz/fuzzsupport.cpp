#include "fuzzsupport.h"

#include <opencv2/core.hpp>

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>

namespace fs = std::filesystem;

namespace handeye::fuzz {

namespace {

struct Scratch {
  fs::path dir;
  Scratch() {
    std::error_code ec;
    const fs::path base = fs::is_directory("/dev/shm", ec) ? fs::path("/dev/shm") : fs::temp_directory_path();
    std::string tmpl = (base / "handeye-fuzz-XXXXXX").string();
    if (!::mkdtemp(tmpl.data())) {
      std::perror("mkdtemp");
      std::abort();
    }
    dir = tmpl;
  }
  ~Scratch() {
    std::error_code ec;
    fs::remove_all(dir, ec);
  }
};

// A sentinel error that makes rolledBack() undo the fixture's transaction.
constexpr const char* kRollback = "handeye-fuzz: roll back";

}  // namespace

const fs::path& scratch() {
  static Scratch s;
  return s.dir;
}

void writeFile(const fs::path& file, const std::uint8_t* data, std::size_t size) {
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(data), std::streamsize(size));
  out.close();
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", file.c_str());
    std::abort();
  }
}

project::Project& fixtureProject() {
  static std::unique_ptr<project::Project> p = [] {
    const fs::path file = scratch() / "fixture.handeye";
    auto created = project::Project::create(file);
    if (!created) {
      std::fprintf(stderr, "%s\n", created.message().c_str());
      std::abort();
    }
    auto& pr = *created.value();
    cv::Mat img(24, 32, CV_8UC3);
    cv::randu(img, 0, 256);
    cv::Mat grey(16, 16, CV_8UC1);
    cv::randu(grey, 0, 256);
    auto id = pr.addImage("img", img);
    auto greyId = pr.addImage("grey", grey, project::Role::Validation);
    auto cls = pr.addClass("hand");
    if (!id || !greyId || !cls) std::abort();
    cv::Mat mask = cv::Mat::zeros(24, 32, CV_8UC1);
    mask(cv::Rect(4, 4, 10, 8)).setTo(255);
    if (!pr.saveMask(*id, *cls, mask)) std::abort();
    return std::move(created).value();
  }();
  return *p;
}

Result<void> rolledBack(const std::function<Result<void>()>& fn) {
  Result<void> inner = success();
  Result<void> outer = fixtureProject().transaction([&]() -> Result<void> {
    inner = fn();
    return fail(kRollback);
  });
  if (outer.ok() || outer.message() != kRollback) {
    std::fprintf(stderr, "the fixture transaction was not rolled back: %s\n", outer.message().c_str());
    std::abort();
  }
  return inner;
}

}  // namespace handeye::fuzz
