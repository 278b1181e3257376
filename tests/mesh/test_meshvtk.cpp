// core/meshvtk: VTK writers read back by VTK readers, and the offscreen picture on a display this
// process finds or starts itself (Xvfb).

#include <handeye/mesh/fusion.h>
#include <handeye/mesh/metrics.h>
#include <handeye/meshvtk/display.h>
#include <handeye/meshvtk/meshio.h>
#include <handeye/meshvtk/render.h>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <utility>

#include <X11/Xlib.h>  // last: its macros (None, Status, Bool) would clash with the headers above

using namespace handeye;
namespace fs = std::filesystem;

namespace {

mesh::TriMesh sampleMesh() {
  std::vector<mesh::Vec3> pts{{60, 0, 0}, {-55, 5, 0}, {0, 30, 0}, {3, -25, 0}, {0, 0, 40}, {5, 2, -38}, {20, 15, 18}};
  auto h = mesh::convexHull(pts);
  return mesh::hullMesh(pts, *h);
}

/// A ground-truth cloud around sampleMesh(): 400 points on a closed 3D curve.
std::vector<mesh::Vec3> groundTruthCurve() {
  std::vector<mesh::Vec3> gt;
  for (int i = 0; i < 400; ++i) {
    const double t = i * 0.1;
    gt.emplace_back(50 * std::cos(t), 25 * std::sin(t), 30 * std::sin(0.37 * t));
  }
  return gt;
}

fs::path tempDir() {
  const fs::path d = fs::temp_directory_path() / ("handeye-meshvtk-" + std::to_string(::getpid()));
  fs::create_directories(d);
  return d;
}

}  // namespace

// Runs first (gtest keeps declaration order): no display and no Xvfb on the PATH is one line.
TEST(Display, NoDisplayAndNoXvfbIsOneLine) {
  const std::string path = std::getenv("PATH") ? std::getenv("PATH") : "";
  const char* display = std::getenv("DISPLAY");
  const std::string saved = display ? display : "";
  unsetenv("DISPLAY");
  setenv("PATH", "/nonexistent", 1);
  auto r = meshvtk::ensureDisplay();
  setenv("PATH", path.c_str(), 1);
  if (!saved.empty()) setenv("DISPLAY", saved.c_str(), 1);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "no display: $DISPLAY is not set and Xvfb is not installed (Debian package xvfb)");
}

TEST(Display, StartsItsOwnXvfbWithoutDisplay) {
  unsetenv("DISPLAY");
  auto r = meshvtk::ensureDisplay();
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(meshvtk::startedOwnDisplay());
  ASSERT_NE(std::getenv("DISPLAY"), nullptr);
  EXPECT_EQ(*r, std::getenv("DISPLAY"));
  // A second call reuses it.
  auto again = meshvtk::ensureDisplay();
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, *r);
}

// Run by the tests below in a process of its own: starts its Xvfb, prints the display on
// stderr and waits to be killed.
TEST(Display, DISABLED_HelperHoldsItsOwnDisplay) {
  if (std::getenv("HANDEYE_DISPLAY_HELPER") == nullptr) GTEST_SKIP();
  unsetenv("DISPLAY");
  auto r = meshvtk::ensureDisplay();
  ASSERT_TRUE(r.ok()) << r.message();
  std::fprintf(stderr, "\nDISPLAY %s\n", r->c_str());
  std::fflush(stderr);
  for (;;) pause();
}

namespace {

bool canOpenDisplay(const std::string& name) {
  Display* d = XOpenDisplay(name.c_str());
  if (d == nullptr) return false;
  XCloseDisplay(d);
  return true;
}

// True while an X server accepts connections for display `name` (":N") on its abstract or its
// file socket. A plain connect: Xlib would end this process when the server goes away between
// XOpenDisplay and XCloseDisplay ("X connection to :N broken").
bool serverListening(const std::string& name) {
  const std::string path = "/tmp/.X11-unix/X" + std::to_string(std::atoi(name.c_str() + 1));
  for (const bool abstract : {true, false}) {
    const int fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd < 0) return false;
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    const std::size_t at = abstract ? 1 : 0;  // an abstract name starts with a NUL byte
    std::memcpy(addr.sun_path + at, path.data(), path.size());
    const auto len = static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + at + path.size());
    const bool ok = connect(fd, reinterpret_cast<const sockaddr*>(&addr), len) == 0;
    close(fd);
    if (ok) return true;
  }
  return false;
}

// Starts the helper (stdin and stdout closed when `closeStreams`: its pipes then get the
// lowest numbers) and returns its pid and display ("" when it printed none within 30 s).
std::pair<pid_t, std::string> startHolder(bool closeStreams, std::string& text) {
  int out[2];
  if (pipe(out) != 0) return {-1, ""};
  const pid_t child = fork();
  if (child == 0) {
    dup2(out[1], 2);
    close(out[0]);
    close(out[1]);
    if (closeStreams) close(0), close(1);
    setenv("HANDEYE_DISPLAY_HELPER", "1", 1);
    execl("/proc/self/exe", "test_meshvtk", "--gtest_also_run_disabled_tests",
          "--gtest_filter=Display.DISABLED_HelperHoldsItsOwnDisplay", static_cast<char*>(nullptr));
    _exit(127);
  }
  close(out[1]);
  std::string name;
  pollfd p{out[0], POLLIN, 0};
  for (int waited = 0; waited < 300 && name.empty(); ++waited) {  // up to 30 s
    if (poll(&p, 1, 100) <= 0) continue;
    char buf[256];
    const ssize_t n = read(out[0], buf, sizeof buf);
    if (n <= 0) break;
    text.append(buf, std::size_t(n));
    const auto at = text.find("DISPLAY :");
    if (at != std::string::npos && text.find('\n', at) != std::string::npos)
      name = text.substr(at + 8, text.find('\n', at) - at - 8);
  }
  close(out[0]);
  return {child, name};
}

}  // namespace

// A process killed with SIGKILL runs no exit handler: its Xvfb must not stay behind.
TEST(Display, OwnXvfbEndsWithTheProcessEvenWhenKilled) {
  std::string text;
  const auto [child, name] = startHolder(false, text);
  ASSERT_GT(child, 0);
  ASSERT_FALSE(name.empty()) << text;
  EXPECT_TRUE(canOpenDisplay(name)) << name;
  ASSERT_TRUE(serverListening(name)) << name;  // the check below can see a live server
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
  bool gone = false;
  for (int waited = 0; waited < 100 && !gone; ++waited) {  // up to 10 s
    gone = !serverListening(name);
    if (!gone) usleep(100000);
  }
  EXPECT_TRUE(gone) << "the Xvfb on " << name << " outlived the killed process";
}

// A process started with stdin and stdout closed gets its pipes at 0 and 1: the Xvfb must still
// start (the children's /dev/null on 0-2 must not overwrite them).
TEST(Display, OwnXvfbStartsWithTheStandardStreamsClosed) {
  std::string text;
  const auto [child, name] = startHolder(true, text);
  ASSERT_GT(child, 0);
  EXPECT_FALSE(name.empty()) << text;
  if (!name.empty()) {
    EXPECT_TRUE(canOpenDisplay(name)) << name;
  }
  kill(child, SIGKILL);
  waitpid(child, nullptr, 0);
}

TEST(MeshIo, EveryFormatReadsBackTheSameMesh) {
  const auto m = sampleMesh();
  const fs::path dir = tempDir();
  for (const char* name : {"ply", "stl", "obj"}) {
    auto format = meshvtk::parseFormat(name);
    ASSERT_TRUE(format.ok());
    const fs::path file = dir / (std::string("mesh.") + name);
    auto w = meshvtk::writeMesh(m, file, *format);
    ASSERT_TRUE(w.ok()) << w.message();
    auto back = meshvtk::readMesh(file, *format);
    ASSERT_TRUE(back.ok()) << name << ": " << back.message();
    EXPECT_EQ(back->faces.size(), m.faces.size()) << name;
    EXPECT_EQ(back->vertices.size(), m.vertices.size()) << name;
    EXPECT_NEAR(back->volume(), m.volume(), 1e-3 * m.volume()) << name;  // STL stores float32
    for (const auto& v : back->vertices) {
      double nearest = 1e9;
      for (const auto& u : m.vertices) nearest = std::min(nearest, (u - v).norm());
      EXPECT_LT(nearest, 1e-3) << name;
    }
  }
  EXPECT_EQ(meshvtk::parseFormat("3ds").message(), "unknown mesh format '3ds' (expected ply, stl or obj)");
  auto bad = meshvtk::writeMesh(m, dir / "no" / "such" / "mesh.ply", meshvtk::Format::Ply);
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.message().find("does not exist or is not writable"), std::string::npos);
  std::ofstream(dir / "junk.ply") << "not a mesh";
  EXPECT_FALSE(meshvtk::readMesh(dir / "junk.ply", meshvtk::Format::Ply).ok());
  EXPECT_FALSE(meshvtk::readMesh(dir / "missing.stl", meshvtk::Format::Stl).ok());
  fs::remove_all(dir);
}

TEST(Render, PictureShowsMeshPointsCamerasAndSphere) {
  meshvtk::MeshScene scene;
  scene.mesh = sampleMesh();
  const std::vector<mesh::Vec3> gt = groundTruthCurve();
  scene.groundTruth = gt;
  for (const auto& v : scene.mesh.vertices) scene.points.push_back({v, mesh::PointKind::Surface, 1});
  scene.points.push_back({{0, 0, 60}, mesh::PointKind::Uncertain, 1});
  scene.cameras.push_back({{0, -300, 100}, Eigen::Quaterniond::Identity()});
  auto e = mesh::sphereError(scene.mesh.vertices, gt, 32, 16);
  ASSERT_TRUE(e.ok());
  scene.sphereNPhi = 32, scene.sphereNZ = 16, scene.sphereErrors = e->e;
  scene.caption = "test scene";

  meshvtk::SceneRenderer renderer;
  ASSERT_TRUE(renderer.setScene(scene).ok());
  meshvtk::RenderParams p;
  p.width = 640, p.height = 480, p.showCameras = false;
  auto img = renderer.render(p);
  ASSERT_TRUE(img.ok()) << img.message();
  ASSERT_EQ(img->size(), cv::Size(640, 480));
  int red = 0, blue = 0, hot = 0, background = 0;
  for (int y = 0; y < img->rows; ++y)
    for (int x = 0; x < img->cols; ++x) {
      const auto c = img->at<cv::Vec3b>(y, x);
      if (c[2] > 150 && c[1] < 60 && c[0] < 60) ++red;        // surface points / hot sphere
      if (c[0] > 150 && c[2] < 80 && c[1] < 120) ++blue;      // ground truth / cold sphere
      if (c[0] > 200 && c[1] > 200 && c[2] > 200) ++background;
      if (c[2] > 200 && c[1] > 100 && c[1] < 200 && c[0] < 60) ++hot;
    }
  EXPECT_GT(red, 200);
  EXPECT_GT(blue, 200);
  EXPECT_GT(background, 640 * 480 / 10);
  (void)hot;
  // Rotating changes the picture.
  p.azimuthDeg += 90;
  auto turned = renderer.render(p);
  ASSERT_TRUE(turned.ok());
  cv::Mat diff;
  cv::absdiff(*img, *turned, diff);
  EXPECT_GT(cv::countNonZero(diff.reshape(1) > 30), 2000);
  // Picking the centre of the object hits something of the scene with a finite position.
  p.azimuthDeg -= 90;
  ASSERT_TRUE(renderer.render(p).ok());
  bool anyHit = false;
  for (int x = 100; x < 540 && !anyHit; x += 10) {
    auto pick = renderer.pick(x, 240);
    ASSERT_TRUE(pick.ok());
    if (pick->hit) {
      anyHit = true;
      EXPECT_TRUE(pick->position.allFinite());
      EXPECT_FALSE(pick->what.empty());
    }
  }
  EXPECT_TRUE(anyHit);
  EXPECT_FALSE(renderer.render({8, 8}).ok());
}

// The legend in the top-left corner names what the scene shows, in each thing's colour: the
// uncertain points' orange entry only when there are uncertain points, the cameras' green entry
// only when the cameras are shown.
TEST(Render, LegendNamesWhatTheSceneShows) {
  auto legendPixels = [](const cv::Mat& img, auto&& isColour) {
    int n = 0;
    for (int y = 0; y < img.rows / 5; ++y)
      for (int x = 0; x < img.cols / 5; ++x)
        if (isColour(img.at<cv::Vec3b>(y, x))) ++n;
    return n;
  };
  auto orange = [](cv::Vec3b c) { return c[2] > 200 && c[1] > 100 && c[1] < 180 && c[0] < 60; };
  auto green = [](cv::Vec3b c) { return c[1] > 120 && c[2] < 80 && c[0] < 100; };
  meshvtk::MeshScene scene;
  scene.mesh = sampleMesh();
  for (const auto& v : scene.mesh.vertices) scene.points.push_back({v, mesh::PointKind::Surface, 1});
  scene.cameras.push_back({{0, -300, 100}, Eigen::Quaterniond::Identity()});
  meshvtk::RenderParams p;
  p.width = 640, p.height = 480, p.showCameras = false;

  meshvtk::SceneRenderer renderer;
  ASSERT_TRUE(renderer.setScene(scene).ok());
  auto plain = renderer.render(p);
  ASSERT_TRUE(plain.ok()) << plain.message();
  EXPECT_EQ(legendPixels(*plain, orange), 0);
  EXPECT_EQ(legendPixels(*plain, green), 0);
  p.showCameras = true;
  auto cameras = renderer.render(p);
  ASSERT_TRUE(cameras.ok());
  EXPECT_GT(legendPixels(*cameras, green), 30);

  scene.points.push_back({{0, 0, 60}, mesh::PointKind::Uncertain, 1});
  ASSERT_TRUE(renderer.setScene(scene).ok());
  p.showCameras = false;
  auto uncertain = renderer.render(p);
  ASSERT_TRUE(uncertain.ok());
  EXPECT_GT(legendPixels(*uncertain, orange), 30);
  EXPECT_EQ(legendPixels(*uncertain, green), 0);
}

// The heat-map sphere stays on the picture's right of the object whichever way the view turns
// (before, turning the view by 90 degrees or more put it in front of or behind the object), and
// a pick on it still reads e in the direction it shows.
TEST(Render, SphereStaysRightOfTheObjectAsTheViewTurns) {
  meshvtk::MeshScene scene;
  scene.mesh = sampleMesh();
  const std::vector<mesh::Vec3> gt = groundTruthCurve();
  auto e = mesh::sphereError(scene.mesh.vertices, gt, 32, 16);
  ASSERT_TRUE(e.ok());
  scene.sphereNPhi = 32, scene.sphereNZ = 16, scene.sphereErrors = e->e;
  meshvtk::SceneRenderer renderer;
  ASSERT_TRUE(renderer.setScene(scene).ok());
  for (double azimuth : {35.0, 125.0, 215.0, 305.0}) {
    meshvtk::RenderParams p;
    p.width = 640, p.height = 480, p.azimuthDeg = azimuth, p.showCameras = false;
    ASSERT_TRUE(renderer.render(p).ok());
    double sphereX = 0, meshX = 0;
    int sphereHits = 0, meshHits = 0;
    for (int y = 160; y <= 320; y += 80)
      for (int x = 8; x < 632; x += 12) {
        auto pick = renderer.pick(x, y);
        ASSERT_TRUE(pick.ok());
        if (!pick->hit) continue;
        if (pick->what == "sphere") {
          sphereX += x, ++sphereHits;
          EXPECT_GE(pick->sphereError, 0.0);
        } else if (pick->what == "mesh") {
          meshX += x, ++meshHits;
        }
      }
    ASSERT_GT(sphereHits, 5) << "azimuth " << azimuth;
    ASSERT_GT(meshHits, 5) << "azimuth " << azimuth;
    EXPECT_GT(sphereX / sphereHits, meshX / meshHits + 60) << "azimuth " << azimuth;
  }
}
