// exportFilter: the files, the generated code, the folder rules. (Building it: test_export_build.)
#include "testgenomes.h"

#include <handeye/cgp/export.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <iterator>

using namespace handeye::cgp;
using namespace testing_cgp;
namespace fs = std::filesystem;

namespace {

fs::path workDir(const std::string& name) {
  const fs::path p = fs::path(HANDEYE_TEST_WORK_DIR) / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string readAll(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
}

Genome listingGenome() {
  Genome g;
  g.nodes = {node("INP", 1, 1),                          // n0 -> in0, ptr 1
             node("gauss", 1, 1, 0.0, 7, -7),            // n1 = gauss(n0)
             node("erode", 1, 1, 0.0, 2),                // n2 inactive
             node("addc", 2, 1, 6.71329411864281),       // n3 = n1 + p0
             node("INP", 1, 1),                          // n4 -> in1
             node("min", 2, 1),                          // n5 = min(n3, n4)
             node("const", 1, 1, 3.0),                   // n6 inactive
             node("absdiff", 2, toInput(7, 5))};         // n7 = |n5 - in5|
  g.threshold = 12.5;
  g.inverted = true;
  return g;
}

}  // namespace

TEST(Export, WritesEveryFileAndTheRuntimeByteForByte) {
  const fs::path dir = workDir("export_files") / "hands";
  ExportOptions o;
  o.name = "hands";
  o.working = {64, 48};
  o.className = "HandFilter";
  o.source = "project hands.handeye, run 3\nint broken =";  // a line break must not leak into code
  o.scores = {{"training MCC", "0.912"}, {"validation MCC", "0.874"}};
  const Genome g = listingGenome();
  const auto r = exportFilter(g, dir, o);
  ASSERT_TRUE(r) << r.message();
  for (const char* f : {"filter.h", "filter.cpp", "cgpruntime.h", "cgpruntime.cpp", "main.cpp", "CMakeLists.txt",
                        "genome.json", "README.md", ".handeye-export"})
    EXPECT_TRUE(fs::is_regular_file(dir / f)) << f;
  const fs::path runtime = fs::path(HANDEYE_SOURCE_DIR) / "core/cgp/runtime";
  // (A failure right after editing core/cgp/runtime only means this binary is not rebuilt yet.)
  const bool sameHeader = readAll(dir / "cgpruntime.h") == readAll(runtime / "cgpruntime.h");
  const bool sameSource = readAll(dir / "cgpruntime.cpp") == readAll(runtime / "cgpruntime.cpp");
  EXPECT_TRUE(sameHeader) << "exported cgpruntime.h differs from core/cgp/runtime/cgpruntime.h";
  EXPECT_TRUE(sameSource) << "exported cgpruntime.cpp differs from core/cgp/runtime/cgpruntime.cpp";
  EXPECT_EQ(embeddedRuntimeSource(), readAll(dir / "cgpruntime.cpp"));
  EXPECT_EQ(embeddedRuntimeHeader(), readAll(dir / "cgpruntime.h"));
  EXPECT_GT(embeddedRuntimeSource().size(), 1000u);
  const auto back = fromJson(readAll(dir / "genome.json"));
  ASSERT_TRUE(back) << back.message();
  EXPECT_EQ(*back, g);
  const std::string readme = readAll(dir / "README.md");
  EXPECT_NE(readme.find("| validation MCC | 0.874 |"), std::string::npos);
  EXPECT_NE(readme.find("project hands.handeye, run 3"), std::string::npos);
  EXPECT_NE(readme.find("64 x 48"), std::string::npos);
  const std::string header = readAll(dir / "filter.h");
  EXPECT_NE(header.find("class HandFilter"), std::string::npos);
  EXPECT_NE(header.find("/// The evolved filter (project hands.handeye, run 3 int broken =)."), std::string::npos);
  EXPECT_NE(header.find("kWorkingWidth = 64;"), std::string::npos);
  EXPECT_NE(header.find("kThreshold = 12.5;"), std::string::npos);
  EXPECT_NE(header.find("kInverted = true;"), std::string::npos);
  EXPECT_NE(readAll(dir / "CMakeLists.txt").find("add_executable(hands main.cpp)"), std::string::npos);
  // Nothing left beside the export.
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(dir.parent_path())) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1u);
}

TEST(Export, CodeIsOneLinePerActiveNodeWithInputSelectionFolded) {
  const Genome g = listingGenome();
  const std::string code = exportedFilterSource(g, ExportOptions{});
  EXPECT_NE(code.find("const cv::Mat node1 = cgprt::fn::gauss(in[0], {.p1 = 7"), std::string::npos) << code;
  EXPECT_NE(code.find("const cv::Mat node3 = cgprt::fn::addc(node1, {.p0 = 6.71329411864281});"), std::string::npos)
      << code;
  EXPECT_NE(code.find("const cv::Mat node5 = cgprt::fn::min(node3, in[1], {});"), std::string::npos) << code;
  EXPECT_NE(code.find("const cv::Mat node7 = cgprt::fn::absdiff(node5, in[5], {});  // in[5] saturation"),
            std::string::npos)
      << code;
  EXPECT_NE(code.find("// node 0: INP selects in[0] (grey)"), std::string::npos);
  EXPECT_NE(code.find("// node 4: INP selects in[1] (red)"), std::string::npos);
  EXPECT_NE(code.find("return node7;"), std::string::npos);
  EXPECT_EQ(code.find("node2"), std::string::npos);  // inactive nodes are not written
  EXPECT_EQ(code.find("node6"), std::string::npos);
  EXPECT_EQ(code.find("cgprt::fn::INP"), std::string::npos);

  Genome c;
  c.nodes = {node("const", 1, 1, -2.0)};
  EXPECT_NE(exportedFilterSource(c, ExportOptions{}).find("cgprt::fn::constant(in[0].size(), {.p0 = -2.0});"),
            std::string::npos);
  Genome s;
  s.nodes = {node("SKIP", 1, 1, 0.0, 3)};
  EXPECT_NE(exportedFilterSource(s, ExportOptions{}).find("return in[3].clone();"), std::string::npos);
}

TEST(Export, FolderRules) {
  const fs::path base = workDir("export_rules");
  const Genome g = listingGenome();
  ExportOptions o;
  // A foreign non-empty folder is never touched.
  fs::create_directories(base / "foreign");
  std::ofstream(base / "foreign" / "notes.txt") << "mine";
  EXPECT_EQ(exportFilter(g, base / "foreign", o).message(),
            "'" + (base / "foreign").string() + "' is not empty and is not a handeye export; choose an empty or new folder");
  EXPECT_EQ(readAll(base / "foreign" / "notes.txt"), "mine");
  // An empty folder is fine.
  fs::create_directories(base / "empty");
  EXPECT_TRUE(exportFilter(g, base / "empty", o));
  // A previous export needs overwrite.
  EXPECT_EQ(exportFilter(g, base / "empty", o).message(),
            "'" + (base / "empty").string() + "' already holds an export; set overwrite to replace it");
  Genome h = g;
  h.threshold = 99.25;
  o.overwrite = true;
  std::ofstream(base / "empty" / "stale.txt") << "old";
  ASSERT_TRUE(exportFilter(h, base / "empty", o));
  EXPECT_NE(readAll(base / "empty" / "filter.h").find("kThreshold = 99.25;"), std::string::npos);
  EXPECT_FALSE(fs::exists(base / "empty" / "stale.txt"));
  // A file in the way.
  std::ofstream(base / "file") << "x";
  EXPECT_EQ(exportFilter(g, base / "file", o).message(), "'" + (base / "file").string() + "' exists and is not a folder");
  // Only the folders made here remain (no temporary siblings).
  std::size_t entries = 0;
  for (const auto& e : fs::directory_iterator(base)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 3u);
}

TEST(Export, RejectsBadOptionsAndGenomes) {
  const fs::path base = workDir("export_bad");
  const Genome g = listingGenome();
  ExportOptions o;
  o.name = "my filter";
  EXPECT_EQ(exportFilter(g, base / "a", o).message(),
            "export name 'my filter' must start with a letter and hold only letters, digits, '_' and '-' (at most 64)");
  o.name = "ok";
  o.className = "class";
  EXPECT_EQ(exportFilter(g, base / "a", o).message(), "export class name 'class' is not a usable C++ identifier");
  o.className = "9Lives";
  EXPECT_EQ(exportFilter(g, base / "a", o).message(), "export class name '9Lives' is not a usable C++ identifier");
  o.className = "Filter";
  o.working = {64, 0};
  EXPECT_EQ(exportFilter(g, base / "a", o).message(), "export working size 64x0 must be positive in both dimensions or 0x0");
  o.working = {};
  Genome bad = g;
  bad.nodes[5].con1 = 0;
  EXPECT_EQ(exportFilter(bad, base / "a", o).message(),
            "cannot export an invalid genome: node 5: con1 = 0 is outside [1, 15]");
  EXPECT_FALSE(fs::exists(base / "a"));
}
