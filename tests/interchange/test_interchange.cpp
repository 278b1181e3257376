// Tests of core/interchange: image / mask folders, COCO (RLE and polygons), labelme; round
// trips into fresh projects and every error path leaving the project unchanged.

#include <handeye/imaging/imaging.h>
#include <handeye/interchange/interchange.h>
#include <handeye/project/project.h>

#include <handeye/testsupport/exifjpeg.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <unistd.h>

#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <set>

namespace fs = std::filesystem;
namespace ix = handeye::interchange;
using handeye::project::Id;
using handeye::project::Project;
using handeye::project::Role;
using nlohmann::json;

namespace {

class Interchange : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    m_dir = fs::temp_directory_path() /
            ("handeye_ix_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::remove_all(m_dir);
    fs::create_directories(m_dir);
  }
  void TearDown() override { fs::remove_all(m_dir); }

  std::unique_ptr<Project> newProject(const std::string& name) {
    auto p = Project::create(m_dir / (name + ".handeye"));
    EXPECT_TRUE(p.ok()) << p.message();
    return std::move(p).value();
  }

  fs::path m_dir;
};

cv::Mat randomImage(std::mt19937& rng, cv::Size size) {
  cv::Mat m(size, CV_8UC3);
  std::uniform_int_distribution<int> v(0, 255);
  for (int y = 0; y < size.height; ++y)
    for (int x = 0; x < size.width; ++x)
      m.at<cv::Vec3b>(y, x) = cv::Vec3b(v(rng), v(rng), v(rng));
  return m;
}

// Blobs with holes and a 1-px line: hard cases for polygons.
cv::Mat randomMask(std::mt19937& rng, cv::Size size) {
  cv::Mat m(size, CV_8UC1, cv::Scalar(0));
  std::uniform_int_distribution<int> px(0, size.width - 1), py(0, size.height - 1), r(3, 12);
  for (int i = 0; i < 4; ++i) cv::circle(m, {px(rng), py(rng)}, r(rng), 255, cv::FILLED);
  for (int i = 0; i < 3; ++i) cv::circle(m, {px(rng), py(rng)}, r(rng) / 3, 0, cv::FILLED);
  cv::line(m, {px(rng), py(rng)}, {px(rng), py(rng)}, 255, 1);
  return m;
}

bool same(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::norm(a, b, cv::NORM_INF) == 0.0;
}

// Total number of mask revisions in the project: an unchanged project keeps this count.
int revisionCount(Project& p) {
  int n = 0;
  auto images = p.images();
  auto classes = p.classes();
  EXPECT_TRUE(images.ok() && classes.ok());
  for (const auto& i : images.value())
    for (const auto& c : classes.value()) {
      auto r = p.maskRevisions(i.id, c.id);
      EXPECT_TRUE(r.ok());
      n += static_cast<int>(r.value().size());
    }
  return n;
}

int classCount(Project& p) {
  auto c = p.classes();
  EXPECT_TRUE(c.ok());
  return static_cast<int>(c.value().size());
}

void writeText(const fs::path& f, const std::string& text) { std::ofstream(f) << text; }

// A project with `n` random images "img_001".. and one class with random masks.
struct Fixture {
  std::vector<cv::Mat> images;
  std::vector<cv::Mat> masks;
  std::vector<Id> ids;
  Id cls = 0;
};

Fixture populate(Project& p, int n, std::uint32_t seed, const std::string& className = "hand") {
  std::mt19937 rng(seed);
  Fixture f;
  auto cls = p.addClass(className, "#00ff00");
  EXPECT_TRUE(cls.ok()) << cls.message();
  f.cls = cls.value();
  for (int i = 0; i < n; ++i) {
    const cv::Size size(40 + 7 * i, 30 + 3 * i);
    f.images.push_back(randomImage(rng, size));
    f.masks.push_back(randomMask(rng, size));
    char name[16];
    std::snprintf(name, sizeof name, "img_%03d", i + 1);
    auto id = p.addImage(name, f.images.back(), i == n - 1 ? Role::Validation : Role::Train);
    EXPECT_TRUE(id.ok()) << id.message();
    f.ids.push_back(id.value());
    auto saved = p.saveMask(id.value(), f.cls, f.masks.back(), "test");
    EXPECT_TRUE(saved.ok()) << saved.message();
  }
  return f;
}

// Copies the images (not the masks) of `from` into `to` through an image folder.
void copyImages(Project& from, Project& to, const fs::path& folder) {
  auto exported = ix::exportImages(from, folder);
  ASSERT_TRUE(exported.ok()) << exported.message();
  auto imported = ix::importImages(to, folder);
  ASSERT_TRUE(imported.ok()) << imported.message();
  EXPECT_EQ(imported.value(), exported.value());
}

cv::Mat maskOf(Project& p, const std::string& image, const std::string& cls) {
  auto i = p.imageByName(image);
  auto c = p.classByName(cls);
  if (!i.ok() || !i.value() || !c.ok() || !c.value()) return cv::Mat();
  auto m = p.loadMask(i.value()->id, c.value()->id);
  if (!m.ok() || !m.value()) return cv::Mat();
  return *m.value();
}

}  // namespace

TEST_F(Interchange, ListImageFilesSortsAndFilters) {
  cv::Mat img(4, 4, CV_8UC3, cv::Scalar(1, 2, 3));
  for (const char* n : {"c.png", "a.JPG", "b.bmp", "d.tiff", "e.webp", "f.ppm"}) {
    ASSERT_TRUE(cv::imwrite((m_dir / n).string(), img)) << n;
  }
  writeText(m_dir / "notes.txt", "x");
  fs::create_directories(m_dir / "sub.png");  // a folder with an image-like name
  auto files = ix::listImageFiles(m_dir);
  ASSERT_TRUE(files.ok()) << files.message();
  ASSERT_EQ(files.value().size(), 6u);
  EXPECT_EQ(files.value()[0].filename(), "a.JPG");
  EXPECT_EQ(files.value()[3].filename(), "d.tiff");
  EXPECT_EQ(files.value()[5].filename(), "f.ppm");
  // Every listed file decodes (imgcodecs of Debian 12 reads WebP and PNM).
  for (const fs::path& f : files.value()) {
    auto pixels = handeye::imaging::readImage(f.string());
    EXPECT_TRUE(pixels.ok()) << pixels.message();
  }
  EXPECT_TRUE(ix::isImageFile("x.Jpeg"));
  EXPECT_FALSE(ix::isImageFile("x.gif"));
}

TEST_F(Interchange, ListImageFilesErrors) {
  const fs::path missing = m_dir / "nope";
  EXPECT_EQ(ix::listImageFiles(missing).message(),
            "folder '" + missing.string() + "' does not exist");
  const fs::path empty = m_dir / "empty";
  fs::create_directories(empty);
  writeText(empty / "readme.md", "x");
  EXPECT_EQ(ix::listImageFiles(empty).message(),
            "folder '" + empty.string() +
                "' has no images (png, jpg, jpeg, bmp, tif, tiff, webp, pgm, ppm, pnm)");
  writeText(m_dir / "file.txt", "x");
  EXPECT_EQ(ix::listImageFiles(m_dir / "file.txt").message(),
            "'" + (m_dir / "file.txt").string() + "' is not a folder");
}

TEST_F(Interchange, ImportImagesCommitsEachAndReports) {
  std::mt19937 rng(1);
  const fs::path dir = m_dir / "x";
  fs::create_directories(dir);
  std::vector<cv::Mat> pics;
  for (int i = 0; i < 3; ++i) {
    pics.push_back(randomImage(rng, {20 + i, 10}));
    const std::string name = std::string("p").append(std::to_string(i)).append(".png");
    cv::imwrite((dir / name).string(), pics.back());
  }
  auto p = newProject("a");
  std::vector<std::string> seen;
  auto n = ix::importImages(*p, dir, Role::Validation,
                            [&](const std::string& name, int done, int total) {
                              EXPECT_EQ(total, 3);
                              EXPECT_EQ(done, static_cast<int>(seen.size()) + 1);
                              // Committed before the callback: visible already.
                              auto info = p->imageByName(name);
                              EXPECT_TRUE(info.ok() && info.value().has_value());
                              seen.push_back(name);
                            });
  ASSERT_TRUE(n.ok()) << n.message();
  EXPECT_EQ(n.value(), 3);
  EXPECT_EQ(seen, (std::vector<std::string>{"p0", "p1", "p2"}));
  auto info = p->imageByName("p1");
  ASSERT_TRUE(info.ok() && info.value());
  EXPECT_EQ(info.value()->role, Role::Validation);
  auto back = p->loadImage(info.value()->id);
  ASSERT_TRUE(back.ok());
  EXPECT_TRUE(same(back.value(), pics[1]));
  // Importing the same folder again changes nothing and still succeeds.
  auto again = ix::importImages(*p, dir);
  ASSERT_TRUE(again.ok()) << again.message();
  EXPECT_EQ(p->images().value().size(), 3u);
}

TEST_F(Interchange, ImportImagesReportsSamePixelsApart) {
  // The project stores each content once: a file whose pixels are already stored under another
  // name (in the project, or earlier in the same folder) is reported apart, not as imported.
  std::mt19937 rng(7);
  const cv::Mat a = randomImage(rng, {12, 9}), b = randomImage(rng, {12, 9});
  auto p = newProject("a");
  ASSERT_TRUE(p->addImage("original", a).ok());
  const fs::path dir = m_dir / "dups";
  fs::create_directories(dir);
  cv::imwrite((dir / "copy.png").string(), a);  // same pixels as "original"
  cv::imwrite((dir / "new.png").string(), b);
  cv::imwrite((dir / "new2.png").string(), b);  // same pixels as new.png, same folder
  std::vector<std::string> imported;
  std::vector<ix::SamePixels> same;
  auto n = ix::importImages(
      *p, dir, Role::Train, [&](const std::string& name, int, int) { imported.push_back(name); },
      &same);
  ASSERT_TRUE(n.ok()) << n.message();
  EXPECT_EQ(n.value(), 1);
  EXPECT_EQ(imported, (std::vector<std::string>{"new"}));
  ASSERT_EQ(same.size(), 2u);
  EXPECT_EQ(same[0].name, "copy");
  EXPECT_EQ(same[0].existing, "original");
  EXPECT_EQ(same[1].name, "new2");
  EXPECT_EQ(same[1].existing, "new");
  std::vector<std::string> names;
  const auto all = p->images();
  ASSERT_TRUE(all.ok());
  for (const auto& info : all.value()) names.push_back(info.name);
  EXPECT_EQ(names, (std::vector<std::string>{"original", "new"}));  // every reported name exists
}

// An image stack (a multi-page TIFF, as napari, ilastik and ImageJ save them) imports one
// image per page, and its mask stack one mask per page; before, only the first page came in.
TEST_F(Interchange, ImageAndMaskStacksImportPageByPage) {
  auto p = newProject("a");
  std::mt19937 rng(8);
  const fs::path dir = m_dir / "stack";
  fs::create_directories(dir);
  std::vector<cv::Mat> images, masks;
  for (int i = 0; i < 3; ++i) {
    cv::Mat grey;
    cv::cvtColor(randomImage(rng, {32, 24}), grey, cv::COLOR_BGR2GRAY);
    images.push_back(grey);
    masks.push_back(randomMask(rng, {32, 24}));
  }
  ASSERT_TRUE(cv::imwritemulti((dir / "scan.tif").string(), images));
  ASSERT_EQ(cv::imcount((dir / "scan.tif").string()), 3u);
  ASSERT_TRUE(cv::imwrite((dir / "single.png").string(), images[0] / 2));
  std::vector<std::string> seen;
  auto n = ix::importImages(*p, dir, Role::Train, [&](const std::string& name, int, int) { seen.push_back(name); });
  ASSERT_TRUE(n.ok()) << n.message();
  EXPECT_EQ(n.value(), 4);
  EXPECT_EQ(seen, (std::vector<std::string>{"scan_001", "scan_002", "scan_003", "single"}));
  for (int i = 0; i < 3; ++i) {
    auto info = p->imageByName("scan_00" + std::to_string(i + 1));
    ASSERT_TRUE(info.ok() && info.value());
    auto stored = p->loadImage(info.value()->id);
    ASSERT_TRUE(stored.ok());
    cv::Mat grey = stored.value();
    if (grey.channels() == 3) cv::cvtColor(stored.value(), grey, cv::COLOR_BGR2GRAY);
    EXPECT_TRUE(same(grey, images[i])) << i;
  }

  const fs::path maskDir = m_dir / "stack-masks";
  fs::create_directories(maskDir);
  ASSERT_TRUE(cv::imwritemulti((maskDir / "scan_mask.tif").string(), masks));
  auto r = ix::importMasks(*p, maskDir, "hand");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 3);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(same(maskOf(*p, "scan_00" + std::to_string(i + 1), "hand"), masks[i])) << i;

  // A page of the wrong size is named, and nothing is saved.
  const int before = revisionCount(*p);
  std::vector<cv::Mat> bad = masks;
  bad[1] = cv::Mat::zeros(10, 10, CV_8UC1);
  ASSERT_TRUE(cv::imwritemulti((maskDir / "scan_mask.tif").string(), bad));
  EXPECT_EQ(ix::importMasks(*p, maskDir, "hand").message(),
            "mask '" + (maskDir / "scan_mask.tif").string() + "' page 2 is 10x10 but its image 'scan_002' is 32x24");
  EXPECT_EQ(revisionCount(*p), before);
  // Pages beyond the image stack are listed as skipped.
  std::vector<cv::Mat> longer = masks;
  longer.push_back(masks[0]);
  ASSERT_TRUE(cv::imwritemulti((maskDir / "scan_mask.tif").string(), longer));
  r = ix::importMasks(*p, maskDir, "hand");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 3);
  EXPECT_EQ(r.value().skipped, (std::vector<std::string>{"scan_mask.tif page 4"}));
}

TEST_F(Interchange, ImportImagesChecksEverythingFirst) {
  std::mt19937 rng(2);
  const fs::path dir = m_dir / "x";
  fs::create_directories(dir);
  cv::imwrite((dir / "a.png").string(), randomImage(rng, {8, 8}));
  writeText(dir / "b.png", "this is not a png");
  cv::imwrite((dir / "c.png").string(), randomImage(rng, {8, 8}));
  auto p = newProject("a");
  auto r = ix::importImages(*p, dir);
  EXPECT_EQ(r.message(), "image '" + (dir / "b.png").string() + "' does not decode");
  EXPECT_TRUE(p->images().value().empty());  // a.png was not written either

  fs::remove(dir / "b.png");
  cv::imwrite((dir / "a.bmp").string(), randomImage(rng, {8, 8}));
  r = ix::importImages(*p, dir);
  EXPECT_EQ(r.message(), "folder '" + dir.string() + "' has two images named 'a' (a.bmp, a.png)");
  EXPECT_TRUE(p->images().value().empty());

  fs::remove(dir / "a.bmp");
  ASSERT_TRUE(p->addImage("c", randomImage(rng, {8, 8})).ok());
  r = ix::importImages(*p, dir);
  EXPECT_EQ(r.message(), "image '" + (dir / "c.png").string() +
                             "': the project already has a different image named 'c'");
  EXPECT_EQ(p->images().value().size(), 1u);
}

TEST_F(Interchange, ImportMasksMatchesByStem) {
  auto p = newProject("a");
  std::mt19937 rng(3);
  const cv::Mat img = randomImage(rng, {32, 24});
  auto id = p->addImage("img_004", img);
  ASSERT_TRUE(id.ok());
  const fs::path dir = m_dir / "m";
  fs::create_directories(dir);
  cv::Mat mask = randomMask(rng, {32, 24});
  cv::Mat colour;
  cv::cvtColor(mask, colour, cv::COLOR_GRAY2BGR);
  colour.setTo(cv::Scalar(0, 0, 7), mask);  // any non-zero channel is foreground
  cv::imwrite((dir / "img_004.png").string(), colour);
  cv::imwrite((dir / "orphan.png").string(), mask);
  std::vector<std::string> seen;
  auto r = ix::importMasks(*p, dir, "finger",
                           [&](const std::string& name, int, int) { seen.push_back(name); });
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 1);
  EXPECT_EQ(r.value().skipped, (std::vector<std::string>{"orphan.png"}));
  EXPECT_EQ(seen, (std::vector<std::string>{"img_004"}));
  auto cls = p->classByName("finger");
  ASSERT_TRUE(cls.ok() && cls.value());
  EXPECT_TRUE(same(maskOf(*p, "img_004", "finger"), mask));
  auto revs = p->maskRevisions(id.value(), cls.value()->id);
  ASSERT_TRUE(revs.ok());
  EXPECT_EQ(revs.value().back().note, "import");

  // A dataset's "<image>_mask" and "<image>_segmentation" names match once the suffix is
  // dropped, and say so; an exact name wins over a suffix.
  ASSERT_TRUE(p->addImage("ISIC_0001", randomImage(rng, {32, 24})).ok());
  ASSERT_TRUE(p->addImage("x_mask", randomImage(rng, {32, 24})).ok());
  const fs::path sfx = m_dir / "suffixes";
  fs::create_directories(sfx);
  const cv::Mat a = randomMask(rng, {32, 24}), b = randomMask(rng, {32, 24}), c = randomMask(rng, {32, 24});
  cv::imwrite((sfx / "img_004_MASK.png").string(), a);
  cv::imwrite((sfx / "ISIC_0001_segmentation.png").string(), b);
  cv::imwrite((sfx / "x_mask.png").string(), c);
  r = ix::importMasks(*p, sfx, "lesion");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 3);
  EXPECT_TRUE(r.value().skipped.empty());
  EXPECT_EQ(r.value().warnings, (std::vector<std::string>{
                                    "1 mask(s) matched their image without the suffix '_mask'",
                                    "1 mask(s) matched their image without the suffix '_segmentation'"}));
  EXPECT_TRUE(same(maskOf(*p, "img_004", "lesion"), a));
  EXPECT_TRUE(same(maskOf(*p, "ISIC_0001", "lesion"), b));
  EXPECT_TRUE(same(maskOf(*p, "x_mask", "lesion"), c));

  // A folder where no file names an image is an error, not "imported 0".
  const fs::path none = m_dir / "none";
  fs::create_directories(none);
  cv::imwrite((none / "frame_17.png").string(), a);
  const int before = revisionCount(*p);
  EXPECT_EQ(ix::importMasks(*p, none, "lesion").message(),
            "none of the 1 files in '" + none.string() +
                "' is named like a project image (masks are matched by file stem, as 'frame_17.png' "
                "would be to an image 'frame_17')");
  EXPECT_EQ(revisionCount(*p), before);
}

// A folder of label images (one class per value, as ilastik, CVAT and Pascal VOC export):
// refused as a whole until the class's labels are chosen, then those pixels only; masks with
// none of them are labelled empty and counted, and a choice no mask holds is an error.
TEST_F(Interchange, ImportMasksOfLabelImagesByTheirLabels) {
  auto p = newProject("a");
  std::mt19937 rng(5);
  for (const char* name : {"a", "b", "c"}) ASSERT_TRUE(p->addImage(name, randomImage(rng, {32, 24})).ok());
  const fs::path dir = m_dir / "labels";
  fs::create_directories(dir);
  cv::Mat a(24, 32, CV_8UC1, cv::Scalar(0)), b = a.clone(), c = a.clone();
  a(cv::Rect(0, 0, 16, 24)).setTo(1);
  a(cv::Rect(16, 0, 10, 24)).setTo(2);
  b(cv::Rect(4, 4, 12, 12)).setTo(2);
  c(cv::Rect(4, 4, 12, 12)).setTo(1);
  cv::imwrite((dir / "a.png").string(), a);
  cv::imwrite((dir / "b.png").string(), b);
  cv::imwrite((dir / "c.png").string(), c);
  const int before = revisionCount(*p);
  auto refused = ix::importMasks(*p, dir, "cup");
  EXPECT_NE(refused.message().find("a.png' holds several labels: 1 (384 px), 2 (240 px)"), std::string::npos)
      << refused.message();
  EXPECT_EQ(revisionCount(*p), before);
  auto r = ix::importMasks(*p, dir, "cup", {}, handeye::imaging::parseMaskValues("2").value());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 3);
  EXPECT_EQ(r.value().warnings,
            (std::vector<std::string>{"1 mask(s) hold none of the labels '2': their images are labelled as holding no 'cup'"}));
  cv::Mat expected;
  cv::compare(a, 2, expected, cv::CMP_EQ);
  EXPECT_TRUE(same(maskOf(*p, "a", "cup"), expected));
  cv::compare(b, 2, expected, cv::CMP_EQ);
  EXPECT_TRUE(same(maskOf(*p, "b", "cup"), expected));
  EXPECT_EQ(cv::countNonZero(maskOf(*p, "c", "cup")), 0);
  const int after = revisionCount(*p);
  EXPECT_EQ(ix::importMasks(*p, dir, "cup", {}, handeye::imaging::parseMaskValues("7").value()).message(),
            "none of the 3 masks in '" + dir.string() + "' holds the labels '7': nothing was imported");
  EXPECT_EQ(revisionCount(*p), after);
}

// CVAT's "Segmentation mask" export (labelmap.txt beside SegmentationClass/, colours) and
// labelme2voc's (class_names.txt, values): the class's labels are taken from the label map.
TEST_F(Interchange, ImportMasksTakesTheLabelsTheExportsLabelMapNames) {
  auto p = newProject("a");
  std::mt19937 rng(6);
  ASSERT_TRUE(p->addImage("frame_000000", randomImage(rng, {32, 24})).ok());
  const fs::path cvat = m_dir / "cvat";
  fs::create_directories(cvat / "SegmentationClass");
  writeText(cvat / "labelmap.txt", "# label:color_rgb:parts:actions\r\nbackground:0,0,0::\r\ncup:51,221,255::\r\n"
                                   "hand:250,50,83::\r\n");
  cv::Mat colours(24, 32, CV_8UC3, cv::Scalar(0, 0, 0));
  colours(cv::Rect(0, 0, 10, 24)).setTo(cv::Scalar(83, 50, 250));   // hand (BGR)
  colours(cv::Rect(10, 0, 12, 24)).setTo(cv::Scalar(255, 221, 51));  // cup
  cv::imwrite((cvat / "SegmentationClass" / "frame_000000.png").string(), colours);
  auto r = ix::importMasks(*p, cvat / "SegmentationClass/", "Hand");
  ASSERT_TRUE(r.ok()) << r.message();
  ASSERT_EQ(r.value().warnings.size(), 1u);
  EXPECT_EQ(r.value().warnings[0],
            "the labels of 'Hand' are #fa3253, as '" + (cvat / "labelmap.txt").string() + "' names them");
  cv::Mat expected = cv::Mat::zeros(24, 32, CV_8UC1);
  expected(cv::Rect(0, 0, 10, 24)).setTo(255);
  EXPECT_TRUE(same(maskOf(*p, "frame_000000", "Hand"), expected));
  // A class the label map does not name: the file is refused as a label image.
  EXPECT_NE(ix::importMasks(*p, cvat / "SegmentationClass", "lid").message().find("holds several labels"),
            std::string::npos);

  const fs::path voc = m_dir / "voc";
  fs::create_directories(voc / "SegmentationClassPNG");
  writeText(voc / "class_names.txt", "_background_\nhand\ncup\n");
  cv::Mat indices(24, 32, CV_8UC1, cv::Scalar(0));
  indices(cv::Rect(0, 0, 10, 24)).setTo(1);
  indices(cv::Rect(10, 0, 12, 24)).setTo(2);
  cv::imwrite((voc / "SegmentationClassPNG" / "frame_000000.png").string(), indices);
  r = ix::importMasks(*p, voc / "SegmentationClassPNG", "cup");
  ASSERT_TRUE(r.ok()) << r.message();
  cv::compare(indices, 2, expected, cv::CMP_EQ);
  EXPECT_TRUE(same(maskOf(*p, "frame_000000", "cup"), expected));
  // Labels given by hand win over the label map.
  r = ix::importMasks(*p, voc / "SegmentationClassPNG", "cup", {}, handeye::imaging::parseMaskValues("1").value());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_TRUE(r.value().warnings.empty());
  cv::compare(indices, 1, expected, cv::CMP_EQ);
  EXPECT_TRUE(same(maskOf(*p, "frame_000000", "cup"), expected));
}

TEST_F(Interchange, ImportMasksSizeMismatchWritesNothing) {
  auto p = newProject("a");
  std::mt19937 rng(4);
  ASSERT_TRUE(p->addImage("img_001", randomImage(rng, {64, 48})).ok());
  ASSERT_TRUE(p->addImage("img_004", randomImage(rng, {32, 24})).ok());
  const fs::path dir = m_dir / "m";
  fs::create_directories(dir);
  cv::imwrite((dir / "img_001.png").string(), randomMask(rng, {64, 48}));
  cv::imwrite((dir / "img_004.png").string(), randomMask(rng, {64, 48}));
  const int before = revisionCount(*p);
  auto r = ix::importMasks(*p, dir, "hand");
  EXPECT_EQ(r.message(), "mask '" + (dir / "img_004.png").string() +
                             "' is 64x48 but its image 'img_004' is 32x24");
  EXPECT_EQ(revisionCount(*p), before);
  EXPECT_EQ(classCount(*p), 0);  // the class is not created either
  EXPECT_FALSE(ix::importMasks(*p, dir, "").ok());
  // A file of a few KB that declares 60000x50000 pixels is refused by its header, before
  // anything is decoded (decoding one that declares 16000x15000 allocated 1.3 GB first).
  std::vector<std::uint8_t> jpeg;
  ASSERT_TRUE(cv::imencode(".jpg", randomMask(rng, {32, 24}), jpeg));
  jpeg = handeye::testsupport::withDeclaredSize(jpeg, 60000, 50000);
  cv::imwrite((dir / "img_001.png").string(), randomMask(rng, {64, 48}));
  std::ofstream((dir / "img_004.png"), std::ios::binary)
      .write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
  EXPECT_EQ(ix::importMasks(*p, dir, "hand").message(),
            "mask '" + (dir / "img_004.png").string() + "' is 60000x50000 but its image 'img_004' is 32x24");
  EXPECT_EQ(revisionCount(*p), before);
  const fs::path images = m_dir / "huge";
  fs::create_directories(images);
  std::ofstream((images / "pano.jpg"), std::ios::binary)
      .write(reinterpret_cast<const char*>(jpeg.data()), static_cast<std::streamsize>(jpeg.size()));
  EXPECT_EQ(ix::importImages(*p, images).message(),
            "image '" + (images / "pano.jpg").string() + "' is 60000x50000, larger than 8192x8192");
  EXPECT_EQ(p->images().value().size(), 2u);
  writeText(dir / "img_001.png", "garbage");
  EXPECT_EQ(ix::importMasks(*p, dir, "hand").message(),
            "mask '" + (dir / "img_001.png").string() + "' does not decode");
}

TEST_F(Interchange, ExportMasksRoundTripsPixels) {
  auto a = newProject("a");
  const Fixture f = populate(*a, 4, 10);
  auto n = ix::exportMasks(*a, m_dir / "out");
  ASSERT_TRUE(n.ok()) << n.message();
  EXPECT_EQ(n.value(), 4);
  const fs::path folder = m_dir / "out" / "hand";
  ASSERT_TRUE(fs::exists(folder / "img_002.png"));
  cv::Mat onDisk = cv::imread((folder / "img_002.png").string(), cv::IMREAD_UNCHANGED);
  EXPECT_EQ(onDisk.type(), CV_8UC1);
  EXPECT_EQ(cv::countNonZero(onDisk == 255) + cv::countNonZero(onDisk == 0),
            static_cast<int>(onDisk.total()));
  for (const auto& e : fs::directory_iterator(folder)) {
    EXPECT_EQ(e.path().extension(), ".png") << "left-over " << e.path();
  }
  auto b = newProject("b");
  copyImages(*a, *b, m_dir / "images");
  auto r = ix::importMasks(*b, folder, "hand");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 4);
  for (int i = 0; i < 4; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "img_%03d", i + 1);
    EXPECT_TRUE(same(maskOf(*b, name, "hand"), f.masks[i])) << name;
  }
  EXPECT_EQ(ix::exportMasks(*a, m_dir / "out", "nope").message(), "class 'nope' does not exist");
}

namespace {

// The mask with its holes filled: the background parts (4-connected) of each object
// (8-connected) that do not reach the image's border join the object.
cv::Mat holesFilled(const cv::Mat& mask) {
  cv::Mat out = mask.clone();
  cv::Mat objects;
  const int n = cv::connectedComponents(mask, objects, 8, CV_32S);
  for (int l = 1; l < n; ++l) {
    cv::Mat outside, parts;
    cv::compare(objects, l, outside, cv::CMP_NE);
    const int k = cv::connectedComponents(outside, parts, 4, CV_32S);
    for (int q = 1; q < k; ++q) {
      cv::Mat part;
      cv::compare(parts, q, part, cv::CMP_EQ);
      cv::Mat border = part.clone();
      border(cv::Rect(1, 1, part.cols - 2, part.rows - 2)).setTo(0);
      if (cv::countNonZero(border) == 0) out.setTo(255, part);
    }
  }
  return out;
}

// Every annotation of `doc` for `imageId` is one 8-connected part of `mask` with its own bbox
// and area, iscrowd 0, and together they are the whole mask: returns how many there are.
int checkObjects(const json& doc, long long imageId, const cv::Mat& mask) {
  cv::Mat united = cv::Mat::zeros(mask.size(), CV_8UC1);
  int count = 0;
  for (const json& a : doc["annotations"]) {
    if (a["image_id"] != imageId) continue;
    ++count;
    EXPECT_EQ(a["iscrowd"], 0);
    cv::Mat one;
    if (a["segmentation"].is_object()) {
      auto rle = handeye::imaging::rleFromString(a["segmentation"]["counts"].get<std::string>(),
                                                 mask.rows, mask.cols);
      EXPECT_TRUE(rle.ok()) << rle.message();
      if (!rle.ok()) return -1;
      one = handeye::imaging::decodeRle(rle.value()).value();
    } else {
      auto polys = a["segmentation"].get<std::vector<std::vector<double>>>();
      one = handeye::imaging::rasterisePolygons(mask.size(), polys,
                                                handeye::imaging::PolygonFill::Union).value();
    }
    cv::Mat labels;
    EXPECT_EQ(cv::connectedComponents(one, labels, 8), 2) << "annotation " << a["id"];
    std::vector<cv::Point> pts;
    cv::findNonZero(one, pts);
    const cv::Rect box = cv::boundingRect(pts);
    EXPECT_EQ(a["bbox"], json::array({box.x, box.y, box.width, box.height}));
    EXPECT_EQ(a["area"], cv::countNonZero(one));
    cv::Mat overlap;
    cv::bitwise_and(united, one, overlap);
    EXPECT_EQ(cv::countNonZero(overlap), 0) << "annotation " << a["id"] << " overlaps another";
    cv::bitwise_or(united, one, united);
  }
  EXPECT_EQ(cv::norm(united, mask, cv::NORM_INF), 0.0) << "image " << imageId;
  return count;
}

}  // namespace

TEST_F(Interchange, CocoRleRoundTripIsExact) {
  auto a = newProject("a");
  const Fixture f = populate(*a, 5, 20);
  // An image labelled as holding no hand keeps its empty mask through the file.
  ASSERT_TRUE(a->saveMask(f.ids[2], f.cls, cv::Mat::zeros(f.masks[2].size(), CV_8UC1), "none").ok());
  std::vector<cv::Mat> masks = f.masks;
  masks[2] = cv::Mat::zeros(f.masks[2].size(), CV_8UC1);
  const fs::path file = m_dir / "coco.json";
  auto w = ix::exportCoco(*a, file, "hand", false);
  ASSERT_TRUE(w.ok()) << w.message();
  const json doc = json::parse(std::ifstream(file));
  ASSERT_EQ(doc["images"].size(), 5u);
  ASSERT_EQ(doc["categories"].size(), 1u);
  EXPECT_EQ(doc["categories"][0]["name"], "hand");
  int objects = 0;
  for (int i = 0; i < 5; ++i) {
    const int n = checkObjects(doc, f.ids[i], masks[i]);
    cv::Mat labels;
    EXPECT_EQ(n, cv::connectedComponents(masks[i], labels, 8) - 1) << "image " << i;
    objects += n;
  }
  EXPECT_EQ(static_cast<int>(doc["annotations"].size()), objects);
  EXPECT_EQ(w.value().objects, objects);
  EXPECT_GT(objects, 5);  // the fixture's masks have several parts
  EXPECT_EQ(w.value().images, 5);
  ASSERT_TRUE(doc["annotations"][0]["segmentation"]["counts"].is_string());
  EXPECT_EQ(doc["annotations"][0]["segmentation"]["size"][0], f.masks[0].rows);
  EXPECT_EQ(doc["annotations"][0]["segmentation"]["size"][1], f.masks[0].cols);

  auto b = newProject("b");
  copyImages(*a, *b, m_dir / "images");
  auto r = ix::importCoco(*b, file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 5);
  for (int i = 0; i < 5; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "img_%03d", i + 1);
    EXPECT_TRUE(same(maskOf(*b, name, "hand"), masks[i])) << name;
  }
  auto cls = b->classByName("hand");
  ASSERT_TRUE(cls.ok() && cls.value());
  EXPECT_EQ(cls.value()->color, "#00ff00");  // colour travels in the category
}

TEST_F(Interchange, CocoPolygonsHoldEveryObjectWithoutItsHoles) {
  auto a = newProject("a");
  const Fixture f = populate(*a, 4, 30);
  const fs::path file = m_dir / "coco_poly.json";
  auto w = ix::exportCoco(*a, file, {}, true);
  ASSERT_TRUE(w.ok()) << w.message();
  const json doc = json::parse(std::ifstream(file));
  ASSERT_FALSE(doc["annotations"].empty());
  EXPECT_TRUE(doc["annotations"][0]["segmentation"].is_array());
  int holed = 0, holedImages = 0;
  for (int i = 0; i < 4; ++i) {
    const cv::Mat filled = holesFilled(f.masks[i]);
    checkObjects(doc, f.ids[i], filled);
    // Objects with holes: the parts of the filled mask that differ from the mask.
    cv::Mat labels, diff;
    const int n = cv::connectedComponents(filled, labels, 8, CV_32S);
    cv::compare(filled, f.masks[i], diff, cv::CMP_NE);
    std::set<int> withHoles;
    for (int y = 0; y < diff.rows; ++y)
      for (int x = 0; x < diff.cols; ++x)
        if (diff.at<std::uint8_t>(y, x)) withHoles.insert(labels.at<int>(y, x));
    EXPECT_LT(static_cast<int>(withHoles.size()), n);
    holed += static_cast<int>(withHoles.size());
    holedImages += withHoles.empty() ? 0 : 1;
  }
  EXPECT_GT(holed, 0);  // the fixture punches holes
  EXPECT_EQ(w.value().filledHoles, holed);
  EXPECT_EQ(w.value().holeImages, holedImages);
  auto b = newProject("b");
  copyImages(*a, *b, m_dir / "images");
  auto r = ix::importCoco(*b, file);
  ASSERT_TRUE(r.ok()) << r.message();
  for (int i = 0; i < 4; ++i) {
    char name[16];
    std::snprintf(name, sizeof name, "img_%03d", i + 1);
    EXPECT_TRUE(same(maskOf(*b, name, "hand"), holesFilled(f.masks[i]))) << name;
  }
}

TEST_F(Interchange, CocoPolygonsOfOneObjectAreUnitedAsPycocotoolsDoes) {
  auto p = newProject("a");
  ASSERT_TRUE(p->addImage("a", cv::Mat(20, 30, CV_8UC3, cv::Scalar(5, 5, 5))).ok());
  // Two overlapping squares in one annotation (an object drawn in two strokes) and, in a file
  // of an earlier handeye version, a square with a hole written as a polygon of its own.
  const std::vector<double> big = {2, 2, 12, 2, 12, 12, 2, 12};
  const std::vector<double> inner = {5, 5, 9, 5, 9, 9, 5, 9};
  json doc = {{"images", {{{"id", 1}, {"file_name", "a.jpg"}, {"width", 30}, {"height", 20}}}},
              {"categories", {{{"id", 1}, {"name", "part"}}}},
              {"annotations", {{{"id", 1}, {"image_id", 1}, {"category_id", 1}, {"iscrowd", 0},
                                {"segmentation", {big, inner}}}}}};
  const fs::path file = m_dir / "other.json";
  writeText(file, doc.dump());
  auto r = ix::importCoco(*p, file);
  ASSERT_TRUE(r.ok()) << r.message();
  cv::Mat expected = cv::Mat::zeros(20, 30, CV_8UC1);
  expected(cv::Rect(2, 2, 10, 10)).setTo(255);
  EXPECT_TRUE(same(maskOf(*p, "a", "part"), expected));

  doc["info"] = {{"description", "exported by handeye"}, {"version", "1.0"}};
  writeText(file, doc.dump());
  ASSERT_TRUE(ix::importCoco(*p, file).ok());
  expected(cv::Rect(5, 5, 4, 4)).setTo(0);
  EXPECT_TRUE(same(maskOf(*p, "a", "part"), expected));

  // Points a fraction of a pixel outside the image (tools round past the edge) move onto it,
  // counted; farther out (beyond 2 % of the side) is an error.
  doc.erase("info");
  doc["annotations"][0]["segmentation"] = {{-0.3, 2, 12, 2, 12, 20.2, -0.3, 20.2}};
  writeText(file, doc.dump());
  auto edge = ix::importCoco(*p, file);
  ASSERT_TRUE(edge.ok()) << edge.message();
  EXPECT_EQ(edge.value().warnings,
            (std::vector<std::string>{"4 polygon coordinate(s) just outside their image were moved onto its edge"}));
  expected = cv::Mat::zeros(20, 30, CV_8UC1);
  expected(cv::Rect(0, 2, 12, 18)).setTo(255);
  EXPECT_TRUE(same(maskOf(*p, "a", "part"), expected));
  doc["annotations"][0]["segmentation"] = {{-1, 2, 12, 2, 12, 20, 0, 20}};
  writeText(file, doc.dump());
  EXPECT_EQ(ix::importCoco(*p, file).message(),
            "coco '" + file.string() + "': annotation 1: polygon 1 has point (-1, 2) outside the 30x20 image");
  doc["annotations"][0]["segmentation"] = {big, inner};

  // A labelled category that is not in the file is an error, and nothing is saved.
  const int before = revisionCount(*p);
  doc["images"][0]["handeye_labelled_category_ids"] = {1, 7};
  writeText(file, doc.dump());
  EXPECT_EQ(ix::importCoco(*p, file).message(),
            "coco '" + file.string() + "': image 'a' is labelled for unknown category_id 7");
  EXPECT_EQ(revisionCount(*p), before);
}

TEST_F(Interchange, CocoUncompressedRleAndUnionOfAnnotations) {
  auto p = newProject("a");
  ASSERT_TRUE(p->addImage("pic", cv::Mat(2, 3, CV_8UC3, cv::Scalar(9, 9, 9))).ok());
  // 2x3 image; column-major counts [1, 2, 3]: pixels (1,0) and (0,1) set.
  json doc = {
      {"images", {{{"id", 7}, {"file_name", "sub/pic.jpg"}, {"width", 3}, {"height", 2}},
                  {{"id", 8}, {"file_name", "unknown.png"}, {"width", 3}, {"height", 2}}}},
      {"categories", {{{"id", 1}, {"name", "cup"}}}},
      {"annotations",
       {{{"id", 1}, {"image_id", 7}, {"category_id", 1},
         {"segmentation", {{"size", {2, 3}}, {"counts", {1, 2, 3}}}}},
        {{"id", 2}, {"image_id", 7}, {"category_id", 1},
         {"segmentation", {{0, 0}, {1, 0}, {1, 1}, {0, 1}}}},  // placeholder, replaced below
        {{"id", 3}, {"image_id", 8}, {"category_id", 1},
         {"segmentation", {{"size", {2, 3}}, {"counts", {6}}}}}}}};
  // Second annotation: the pixel (2, 1) as a polygon square at pixel corners.
  doc["annotations"][1]["segmentation"] = json::array({json::array({2, 1, 3, 1, 3, 2, 2, 2})});
  writeText(m_dir / "c.json", doc.dump());
  auto r = ix::importCoco(*p, m_dir / "c.json");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 1);
  EXPECT_EQ(r.value().skipped, (std::vector<std::string>{"unknown.png"}));
  const cv::Mat expected = (cv::Mat_<std::uint8_t>(2, 3) << 0, 255, 0, 255, 0, 255);
  EXPECT_TRUE(same(maskOf(*p, "pic", "cup"), expected));

  // A box-only annotation (segmentation [], as CVAT writes rectangles) is reported and left
  // out: an empty mask would say the boxed object is background.
  ASSERT_TRUE(p->addImage("boxed", cv::Mat(2, 3, CV_8UC3, cv::Scalar(1, 2, 3))).ok());
  doc["images"].push_back({{"id", 9}, {"file_name", "boxed.png"}, {"width", 3}, {"height", 2}});
  doc["annotations"].push_back({{"id", 4}, {"image_id", 9}, {"category_id", 1},
                                {"segmentation", json::array()}, {"bbox", {0, 0, 2, 2}}});
  writeText(m_dir / "c.json", doc.dump());
  r = ix::importCoco(*p, m_dir / "c.json");
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 1);  // pic again
  EXPECT_EQ(r.value().warnings,
            (std::vector<std::string>{
                "annotation 4 (image 'boxed') has a box but no segmentation: not imported"}));
  EXPECT_TRUE(maskOf(*p, "boxed", "cup").empty());
}

TEST_F(Interchange, CocoNumbersOutOfRangeAreRefusedNotConverted) {
  // get<int>() of 1e12 was undefined behaviour (UBSan in fuzz_coco_json, seed huge_width.json).
  auto p = newProject("a");
  populate(*p, 1, 40);
  const int before = revisionCount(*p);
  const fs::path file = m_dir / "n.json";
  auto doc = [] {
    return json{{"images", {{{"id", 1}, {"file_name", "img_001.png"}, {"width", 40}, {"height", 30}}}},
                {"categories", {{{"id", 1}, {"name", "hand"}}}},
                {"annotations",
                 {{{"id", 1}, {"image_id", 1}, {"category_id", 1},
                   {"segmentation", {{"size", {30, 40}}, {"counts", {1200}}}}}}}};
  };
  struct Case {
    void (*edit)(json&);
    std::string message;
  };
  const std::vector<Case> cases = {
      {[](json& d) { d["images"][0]["width"] = 1e12; },
       "image 'img_001': width 1000000000000.0 is not a whole number in [0, 1048576]"},
      {[](json& d) { d["images"][0]["height"] = 30.5; },
       "image 'img_001': height 30.5 is not a whole number in [0, 1048576]"},
      {[](json& d) { d["images"][0]["id"] = 1e30; },
       "image id 1e+30 is not a whole number in [-9007199254740991, 9007199254740991]"},
      {[](json& d) { d["categories"][0]["id"] = "one"; }, "category 'hand': id \"one\" is not a number"},
      {[](json& d) { d["annotations"][0]["image_id"] = -1e300; },
       "annotation 1: image_id -1e+300 is not a whole number in [-9007199254740991, 9007199254740991]"},
      {[](json& d) { d["annotations"][0]["category_id"] = 18446744073709551615ULL; },
       "annotation 1: category_id 18446744073709551615 is not a whole number in [-9007199254740991, "
       "9007199254740991]"},
      {[](json& d) { d["annotations"][0]["segmentation"]["size"] = {3e9, 40}; },
       "annotation 1: rle height 3000000000.0 is not a whole number in [0, 1048576]"},
      {[](json& d) { d["annotations"][0]["segmentation"]["counts"] = {4294967296ULL}; },
       "annotation 1: rle counts must be non-negative integers below 2^32"},
  };
  for (const Case& c : cases) {
    json d = doc();
    c.edit(d);
    writeText(file, d.dump());
    auto r = ix::importCoco(*p, file);
    ASSERT_FALSE(r.ok()) << c.message;
    EXPECT_EQ(r.message(), "coco '" + file.string() + "': " + c.message);
  }
  EXPECT_EQ(revisionCount(*p), before);
  // The unmodified document imports: the checks refuse only what is out of range.
  writeText(file, doc().dump());
  auto ok = ix::importCoco(*p, file);
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(ok->imported, 1);
}

TEST_F(Interchange, CocoErrorsLeaveProjectUnchanged) {
  auto p = newProject("a");
  populate(*p, 2, 40);
  const int before = revisionCount(*p);
  const int classes = classCount(*p);
  const fs::path file = m_dir / "bad.json";
  writeText(file, "{\"images\": [");
  auto r = ix::importCoco(*p, file);
  EXPECT_EQ(r.message().rfind("coco '" + file.string() + "' is not valid JSON: ", 0), 0u)
      << r.message();
  // A number beyond a double is nlohmann's out_of_range, not a parse_error: it escaped as an
  // exception (found by fuzz_coco_json).
  writeText(file, "{\"images\": [{\"id\": 1e3032}], \"annotations\": [], \"categories\": []}");
  r = ix::importCoco(*p, file);
  EXPECT_EQ(r.message().rfind("coco '" + file.string() + "' is not valid JSON: ", 0), 0u) << r.message();
  EXPECT_NE(r.message().find("1e3032"), std::string::npos) << r.message();
  json doc = {{"images", {{{"id", 1}, {"file_name", "img_001.png"}, {"width", 40}, {"height", 30}}}},
              {"categories", {{{"id", 1}, {"name", "other"}}}},
              {"annotations",
               {{{"id", 1}, {"image_id", 1}, {"category_id", 1},
                 {"segmentation", {{"size", {30, 40}}, {"counts", "0"}}}}}}};
  writeText(file, doc.dump());
  r = ix::importCoco(*p, file);
  EXPECT_EQ(r.message(), "coco '" + file.string() +
                             "': annotation 1: rle counts add up to 0 pixels but the mask is "
                             "40x30 (1200 pixels)");
  doc["annotations"][0]["segmentation"] = json::array({json::array({1, 1, 50, 1, 1, 9})});
  writeText(file, doc.dump());
  r = ix::importCoco(*p, file);
  EXPECT_EQ(r.message(), "coco '" + file.string() +
                             "': annotation 1: polygon 1 has point (50, 1) outside the 40x30 image");
  doc["images"][0]["width"] = 41;
  writeText(file, doc.dump());
  r = ix::importCoco(*p, file);
  EXPECT_EQ(r.message(), "coco '" + file.string() +
                             "': image 'img_001' is 41x30 but the project image is 40x30");
  doc["images"][0]["width"] = 40;
  doc["annotations"][0]["category_id"] = 5;
  writeText(file, doc.dump());
  EXPECT_EQ(ix::importCoco(*p, file).message(),
            "coco '" + file.string() + "': annotation 1 has unknown category_id 5");
  writeText(file, "[1, 2]");
  EXPECT_FALSE(ix::importCoco(*p, file).ok());
  EXPECT_FALSE(ix::importCoco(*p, m_dir / "missing.json").ok());
  EXPECT_EQ(revisionCount(*p), before);
  EXPECT_EQ(classCount(*p), classes);
  EXPECT_EQ(ix::exportCoco(*p, m_dir / "x.json", "nope").message(), "class 'nope' does not exist");
}

TEST_F(Interchange, LabelmeGoodFile) {
  auto p = newProject("a");
  ASSERT_TRUE(p->addImage("a", cv::Mat(480, 640, CV_8UC3, cv::Scalar(5, 5, 5))).ok());
  json doc = {{"version", "5.2.1"},
              {"imagePath", "..\\images\\a.jpg"},
              {"imageWidth", 640},
              {"imageHeight", 480},
              {"imageData", nullptr},
              {"shapes",
               {{{"label", "hand"}, {"shape_type", "rectangle"}, {"points", {{10, 20}, {19, 29}}}},
                {{"label", "hand"}, {"shape_type", "polygon"},
                 {"points", {{100, 100}, {140, 100}, {140, 130}, {100, 130}}}},
                {{"label", "cup"}, {"shape_type", "circle"}, {"points", {{300, 300}, {310, 300}}}},
                {{"label", "hand"}, {"shape_type", "point"}, {"points", {{5, 5}}}}}}};
  const fs::path file = m_dir / "a.json";
  writeText(file, doc.dump());
  auto r = ix::importLabelme(*p, file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 2);
  EXPECT_EQ(r.value().warnings.size(), 1u);  // the point shape
  const cv::Mat hand = maskOf(*p, "a", "hand");
  ASSERT_FALSE(hand.empty());
  // Rectangle corners are inclusive pixel centres: 10x10 pixels.
  EXPECT_EQ(cv::countNonZero(hand(cv::Rect(0, 0, 60, 60))), 100);
  EXPECT_EQ(hand.at<std::uint8_t>(20, 10), 255);
  EXPECT_EQ(hand.at<std::uint8_t>(29, 19), 255);
  EXPECT_EQ(hand.at<std::uint8_t>(30, 19), 0);
  // The polygon covers pixels whose centres lie inside it.
  EXPECT_EQ(hand.at<std::uint8_t>(115, 120), 255);
  EXPECT_EQ(hand.at<std::uint8_t>(99, 120), 0);
  const cv::Mat cup = maskOf(*p, "a", "cup");
  ASSERT_FALSE(cup.empty());
  const double area = cv::countNonZero(cup);
  EXPECT_NEAR(area, 3.14159 * 10.5 * 10.5, 30);
  EXPECT_EQ(cup.at<std::uint8_t>(300, 300), 255);
  // A class filter takes only that label.
  auto only = ix::importLabelme(*p, file, "cup");
  ASSERT_TRUE(only.ok());
  EXPECT_EQ(only.value().imported, 1);
}

TEST_F(Interchange, LabelmeErrorsSaveNothing) {
  auto p = newProject("a");
  ASSERT_TRUE(p->addImage("a", cv::Mat(480, 640, CV_8UC3, cv::Scalar(5, 5, 5))).ok());
  const fs::path dir = m_dir / "lm";
  fs::create_directories(dir);
  json good = {{"imagePath", "a.png"},
               {"shapes", {{{"label", "hand"}, {"points", {{1, 1}, {9, 1}, {9, 9}}}}}}};
  writeText(dir / "1.json", good.dump());
  json bad = good;
  bad["shapes"].push_back({{"label", "hand"}, {"shape_type", "polygon"},
                           {"points", {{10, 10}, {700, 20}, {30, 40}}}});
  writeText(dir / "a.json", bad.dump());
  auto r = ix::importLabelme(*p, dir);
  EXPECT_EQ(r.message(), "labelme '" + (dir / "a.json").string() +
                             "': polygon 2 has point (700, 20) outside the 640x480 image");
  EXPECT_EQ(revisionCount(*p), 0);
  EXPECT_EQ(classCount(*p), 0);
  writeText(dir / "a.json", "{\"shapes\": [ oops");
  r = ix::importLabelme(*p, dir);
  EXPECT_EQ(r.message().rfind("labelme '" + (dir / "a.json").string() + "' is not valid JSON: ", 0),
            0u)
      << r.message();
  EXPECT_NE(r.message().find("parse error"), std::string::npos);
  EXPECT_EQ(revisionCount(*p), 0);
  writeText(dir / "a.json", "{\"shapes\": [], \"imageWidth\": -1e999}");
  r = ix::importLabelme(*p, dir);
  EXPECT_EQ(r.message().rfind("labelme '" + (dir / "a.json").string() + "' is not valid JSON: ", 0), 0u)
      << r.message();
  EXPECT_EQ(revisionCount(*p), 0);
  bad = good;
  bad["imageWidth"] = 320;
  bad["imageHeight"] = 240;
  writeText(dir / "a.json", bad.dump());
  EXPECT_EQ(ix::importLabelme(*p, dir / "a.json").message(),
            "labelme '" + (dir / "a.json").string() + "' is for a 320x240 image but 'a' is 640x480");
  // A huge width is a range error naming the file, not an int overflow ("-2147483648x...").
  bad = good;
  bad["imageWidth"] = 1e12;
  bad["imageHeight"] = 480;
  writeText(dir / "a.json", bad.dump());
  EXPECT_EQ(ix::importLabelme(*p, dir / "a.json").message(),
            "labelme '" + (dir / "a.json").string() +
                "': imageWidth 1000000000000.0 is not a pixel count (1 to 1048576)");
  bad["imageWidth"] = -640;
  writeText(dir / "a.json", bad.dump());
  EXPECT_EQ(ix::importLabelme(*p, dir / "a.json").message(),
            "labelme '" + (dir / "a.json").string() +
                "': imageWidth -640 is not a pixel count (1 to 1048576)");
  EXPECT_EQ(revisionCount(*p), 0);
  // An empty label names the file and the shape (it would otherwise become a class "").
  bad = good;
  bad["shapes"][0]["label"] = "";
  writeText(dir / "a.json", bad.dump());
  EXPECT_EQ(ix::importLabelme(*p, dir / "a.json").message(),
            "labelme '" + (dir / "a.json").string() + "': polygon 1 has an empty label");
  EXPECT_EQ(ix::importLabelme(*p, dir / "a.json", "hand").message(),
            "labelme '" + (dir / "a.json").string() + "': polygon 1 has an empty label");
  EXPECT_EQ(revisionCount(*p), 0);
  EXPECT_EQ(classCount(*p), 0);
  bad = good;
  bad["shapes"][0]["points"] = {{1, 1}, {2, 2}};
  writeText(dir / "a.json", bad.dump());
  EXPECT_EQ(ix::importLabelme(*p, dir / "a.json").message(),
            "labelme '" + (dir / "a.json").string() +
                "': polygon 1 has 2 points, at least 3 are needed");
  EXPECT_EQ(revisionCount(*p), 0);
  EXPECT_EQ(ix::importLabelme(*p, m_dir / "none").message(),
            "labelme '" + (m_dir / "none").string() + "' does not exist");
  // With the bad file gone the folder imports, and an unknown image is reported, not fatal.
  fs::remove(dir / "a.json");
  json other = good;
  other["imagePath"] = "zzz.png";
  writeText(dir / "2.json", other.dump());
  r = ix::importLabelme(*p, dir);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 1);
  EXPECT_EQ(r.value().skipped, (std::vector<std::string>{"2.json"}));
  EXPECT_EQ(revisionCount(*p), 1);
}

std::string base64(const std::vector<std::uint8_t>& bytes) {
  static const char* kDigits = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (std::size_t i = 0; i < bytes.size(); i += 3) {
    const std::uint32_t n = (std::uint32_t(bytes[i]) << 16) |
                            (i + 1 < bytes.size() ? std::uint32_t(bytes[i + 1]) << 8 : 0) |
                            (i + 2 < bytes.size() ? std::uint32_t(bytes[i + 2]) : 0);
    out += kDigits[(n >> 18) & 63];
    out += kDigits[(n >> 12) & 63];
    out += i + 1 < bytes.size() ? kDigits[(n >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kDigits[n & 63] : '=';
  }
  return out;
}

// labelme 5.3 on saves masks (its AI masks, or a polygon converted to a mask) as shape_type
// "mask": the box's inclusive corners and a base64 PNG of 0/1 over exactly that box.
TEST_F(Interchange, LabelmeMaskShapes) {
  auto p = newProject("a");
  ASSERT_TRUE(p->addImage("a", cv::Mat(48, 64, CV_8UC3, cv::Scalar(5, 5, 5))).ok());
  std::mt19937 rng(7);
  cv::Mat box(9, 13, CV_8UC1);  // 13 wide, 9 high: corners (20, 30) and (32, 38)
  for (int y = 0; y < box.rows; ++y)
    for (int x = 0; x < box.cols; ++x) box.at<std::uint8_t>(y, x) = rng() % 2;
  std::vector<std::uint8_t> png;
  ASSERT_TRUE(cv::imencode(".png", box, png));
  json doc = {{"version", "5.5.0"},
              {"imagePath", "a.jpg"},
              {"imageWidth", 64},
              {"imageHeight", 48},
              {"shapes",
               {{{"label", "hand"},
                 {"shape_type", "mask"},
                 {"points", {{32.0, 38.0}, {20.0, 30.0}}},  // any two opposite corners
                 {"mask", base64(png)}},
                // Old labelme files: shape_type null is a polygon.
                {{"label", "hand"}, {"shape_type", nullptr}, {"points", {{0, 0}, {4, 0}, {4, 4}, {0, 4}}}}}}};
  const fs::path file = m_dir / "a.json";
  writeText(file, doc.dump());
  auto r = ix::importLabelme(*p, file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r.value().imported, 1);
  EXPECT_TRUE(r.value().warnings.empty());
  const cv::Mat hand = maskOf(*p, "a", "hand");
  ASSERT_EQ(hand.size(), cv::Size(64, 48));
  cv::Mat expected(48, 64, CV_8UC1, cv::Scalar(0));
  expected(cv::Rect(20, 30, 13, 9)).setTo(255, box);
  // The polygon as every labelme polygon: pixel centres shifted to pixel corners.
  auto polygon = handeye::imaging::rasterisePolygons({64, 48}, {{0.5, 0.5, 4.5, 0.5, 4.5, 4.5, 0.5, 4.5}});
  ASSERT_TRUE(polygon.ok());
  ASSERT_GT(cv::countNonZero(polygon.value()), 0);
  cv::bitwise_or(expected, polygon.value(), expected);
  EXPECT_TRUE(same(hand, expected));

  // Each broken mask shape names the file and the shape, and nothing is saved.
  const int before = revisionCount(*p);
  auto refused = [&](const std::function<void(json&)>& edit) {
    json bad = doc;
    edit(bad["shapes"][0]);
    writeText(file, bad.dump());
    auto res = ix::importLabelme(*p, file);
    EXPECT_EQ(revisionCount(*p), before);
    return res.ok() ? std::string("ok") : res.message();
  };
  const std::string name = "labelme '" + file.string() + "': mask 1 ";
  EXPECT_EQ(refused([](json& s) { s.erase("mask"); }), name + "has no \"mask\" (a base64 PNG)");
  EXPECT_EQ(refused([](json& s) { s["points"] = {{20, 30}, {33, 38}}; }),
            name + "has a 13x9 mask for its 14x9 box");
  EXPECT_EQ(refused([](json& s) { s["points"] = {{20, 30}, {64, 38}}; }),
            name + "has its box's corner (64, 38) outside the 64x48 image");
  EXPECT_EQ(refused([](json& s) { s["points"] = {{20, 30}}; }), name + "needs 2 points (the box's corners)");
  EXPECT_EQ(refused([](json& s) { s["mask"] = "iVBO%w0K"; }),
            name + "has a \"mask\" that is not base64: character '%' at 4 is not base64");
  // A header that claims a huge image is refused before anything is decoded.
  std::vector<std::uint8_t> huge = png;
  huge[17] = 0x01, huge[18] = 0x86, huge[19] = 0xA0;  // width 100000
  EXPECT_EQ(refused([&](json& s) { s["mask"] = base64(huge); }), name + "has a 100000x9 mask for its 13x9 box");
  EXPECT_EQ(refused([](json& s) { s["mask"] = "aGVsbG8gd29ybGQ="; }),  // "hello world"
            name + "has a \"mask\" that is not a PNG image");
  EXPECT_EQ(refused([&](json& s) { s["mask"] = base64(png).substr(0, 9); }),
            name + "has a \"mask\" that is not base64: base64 of 9 digits and 0 '=' is cut short");
}

TEST_F(Interchange, AtomicWritesLeaveNoHalfFile) {
  const fs::path file = m_dir / "out.json";
  ASSERT_TRUE(ix::writeFileAtomically(file, "first").ok());
  ASSERT_TRUE(ix::writeFileAtomically(file, "second").ok());
  std::ifstream in(file);
  std::string text;
  in >> text;
  EXPECT_EQ(text, "second");
  int entries = 0;
  for (const auto& e : fs::directory_iterator(m_dir)) {
    (void)e;
    ++entries;
  }
  EXPECT_EQ(entries, 1);  // no temporary file left
  const fs::path nowhere = m_dir / "missing" / "x.json";
  EXPECT_EQ(ix::writeFileAtomically(nowhere, "x").message(),
            "cannot write '" + nowhere.string() + "': folder '" + (m_dir / "missing").string() +
                "' does not exist");
  // An export into a folder that cannot be written fails and leaves the old file untouched.
  if (::geteuid() != 0) {
    fs::permissions(m_dir, fs::perms::owner_read | fs::perms::owner_exec);
    EXPECT_FALSE(ix::writeFileAtomically(file, "third").ok());
    fs::permissions(m_dir, fs::perms::owner_all);
    std::ifstream again(file);
    again >> text;
    EXPECT_EQ(text, "second");
  }
}
