// Labeler logic tests: tools, patches / undo, the session (autosave, revisions, classes, roles,
// bad input), the headless commands and the SIGKILL crash test. No display.
//
// Run as `test_labeler_logic --crash-child <project>` it is the child process of the crash
// test: it paints and saves revisions forever, printing "saved <revision>" after each commit.

#include "labelcommands.h"

#include <cgpruntime.h>
#include <handeye/cgp/genome.h>

#include "labelsession.h"
#include "maskedit.h"
#include "testproject.h"

#include <handeye/demo/demo.h>

#include <gtest/gtest.h>

#include <QCoreApplication>
#include <QElapsedTimer>
#include <QJsonArray>
#include <QJsonDocument>
#include <QJsonObject>
#include <QFile>
#include <QProcess>
#include <QTemporaryDir>
#include <QTextStream>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <set>

using namespace handeye;
using namespace handeye::labeler;

namespace {

int count(const cv::Mat& m) { return cv::countNonZero(m); }

cv::Mat zeros(int w = 100, int h = 80) { return cv::Mat::zeros(h, w, CV_8UC1); }

bool equal(const cv::Mat& a, const cv::Mat& b) {
  return a.size() == b.size() && a.type() == b.type() && cv::countNonZero(a != b) == 0;
}

}  // namespace

// ---- tools ----------------------------------------------------------------------------------

TEST(Brush, DiscHasTheAreaOfItsRadius) {
  cv::Mat m = zeros(101, 101);
  const int r = 10;
  const cv::Rect box = paintSegment(m, {50, 50}, {50, 50}, r, false);
  const double area = count(m);
  EXPECT_NEAR(area, M_PI * r * r, 0.06 * M_PI * r * r);
  // Every painted pixel lies within the radius (plus rasterisation), the centre is painted.
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x)
      if (m.at<uchar>(y, x)) {
        EXPECT_LE(std::hypot(x - 50, y - 50), r + 1.0);
      }
  EXPECT_EQ(m.at<uchar>(50, 50), 255);
  EXPECT_EQ(m.at<uchar>(50, 50 + r), 255);
  EXPECT_EQ(m.at<uchar>(50, 50 + r + 2), 0);
  // The returned rectangle holds all painted pixels.
  EXPECT_EQ(count(m(box)), count(m));
}

TEST(Brush, SegmentIsAThickLineWithRoundCaps) {
  cv::Mat m = zeros(200, 100);
  const int r = 5;
  const cv::Rect box = paintSegment(m, {20, 50}, {150, 50}, r, false);
  for (int x = 20; x <= 150; ++x) {
    EXPECT_EQ(m.at<uchar>(50 - r, x), 255) << x;
    EXPECT_EQ(m.at<uchar>(50 + r, x), 255) << x;
    EXPECT_EQ(m.at<uchar>(50 + r + 2, x), 0) << x;
  }
  EXPECT_EQ(m.at<uchar>(50, 20 - r), 255);   // round cap at the start
  EXPECT_EQ(m.at<uchar>(50 - r, 20 - r), 0);  // ... not a square one
  EXPECT_EQ(count(m(box)), count(m));
}

TEST(Brush, EraserClearsWhatTheBrushWouldPaint) {
  cv::Mat painted = zeros();
  paintSegment(painted, {10, 10}, {60, 40}, 6, false);
  cv::Mat m(80, 100, CV_8UC1, cv::Scalar(255));
  paintSegment(m, {10, 10}, {60, 40}, 6, true);
  EXPECT_TRUE(equal(m, 255 - painted));
}

TEST(Brush, ClipsAtTheBorder) {
  cv::Mat m = zeros(50, 50);
  const cv::Rect box = paintSegment(m, {-5, -5}, {3, 3}, 8, false);
  EXPECT_EQ(box & cv::Rect(0, 0, 50, 50), box);
  EXPECT_GT(count(m), 0);
}

TEST(Polygon, FillsExactlyTheRectangle) {
  cv::Mat m = zeros();
  const cv::Rect r = fillPolygon(m, {{10, 20}, {39, 20}, {39, 49}, {10, 49}}, false);
  EXPECT_EQ(count(m), 30 * 30);
  EXPECT_EQ(count(m(cv::Rect(10, 20, 30, 30))), 30 * 30);
  EXPECT_EQ(r, cv::Rect(10, 20, 30, 30));
}

TEST(Polygon, ErasesExactlyTheRectangle) {
  cv::Mat m(80, 100, CV_8UC1, cv::Scalar(255));
  fillPolygon(m, {{10, 20}, {39, 20}, {39, 49}, {10, 49}}, true);
  EXPECT_EQ(count(m), 100 * 80 - 30 * 30);
  EXPECT_EQ(count(m(cv::Rect(10, 20, 30, 30))), 0);
}

TEST(Polygon, FewerThanThreePointsChangeNothing) {
  cv::Mat m = zeros();
  EXPECT_EQ(fillPolygon(m, {{1, 1}, {50, 50}}, false).area(), 0);
  EXPECT_EQ(count(m), 0);
}

TEST(FloodFill, SelectsTheSimilarColourWithinTolerance) {
  // Left half grey 100 with +-4 noise, right half 180.
  cv::Mat img(60, 80, CV_8UC3);
  cv::RNG rng(3);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(96), cv::Scalar::all(105));
  img(cv::Rect(40, 0, 40, 60)).setTo(cv::Scalar::all(180));
  cv::Mat m = zeros(80, 60);
  auto r = floodFillSimilar(m, img, {5, 5}, 10, false);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(count(m), 40 * 60);
  EXPECT_EQ(count(m(cv::Rect(0, 0, 40, 60))), 40 * 60);
  EXPECT_EQ(r.value(), cv::Rect(0, 0, 40, 60));

  cv::Mat all = zeros(80, 60);
  ASSERT_TRUE(floodFillSimilar(all, img, {5, 5}, 100, false).ok());
  EXPECT_EQ(count(all), 80 * 60);

  cv::Mat tight = zeros(80, 60);
  ASSERT_TRUE(floodFillSimilar(tight, img, {5, 5}, 0, false).ok());
  EXPECT_LT(count(tight), 40 * 60);

  // Right click erases the same region.
  cv::Mat full(60, 80, CV_8UC1, cv::Scalar(255));
  ASSERT_TRUE(floodFillSimilar(full, img, {70, 5}, 10, true).ok());
  EXPECT_EQ(count(full), 40 * 60);
  EXPECT_EQ(count(full(cv::Rect(40, 0, 40, 60))), 0);
}

// The default tolerance keeps a click on the object on the object: over every demo image
// (both tasks), seeds spread over the eroded ground truth, the filled region lies mostly
// inside the ground truth and never floods the image. Prints the figures per tolerance so
// the choice of kDefaultFloodTolerance can be checked.
TEST(FloodFill, DefaultToleranceStaysOnTheDemoObjects) {
  auto images = handeye::demo::naoHandTask();
  for (auto& i : handeye::demo::icubFingertipTask()) images.push_back(std::move(i));
  ASSERT_FALSE(images.empty());
  const auto measure = [&](int tolerance, double& meanPrecision, double& worstShare, double& meanRecall) {
    double sumP = 0, sumR = 0;
    int n = 0;
    worstShare = 0;
    for (const auto& d : images) {
      cv::Mat inner;
      cv::erode(d.mask, inner, cv::Mat(), cv::Point(-1, -1), 2);
      std::vector<cv::Point> on;
      cv::findNonZero(inner, on);
      if (on.empty()) continue;
      for (int k = 0; k < 8; ++k) {
        const cv::Point seed = on[(on.size() * (2 * k + 1)) / 16];
        cv::Mat region;
        ASSERT_TRUE(floodRegion(d.image, seed, tolerance, region).ok());
        const double filled = cv::countNonZero(region);
        sumP += cv::countNonZero(region & d.mask) / filled;
        sumR += cv::countNonZero(region & d.mask) / double(cv::countNonZero(d.mask));
        worstShare = std::max(worstShare, filled / double(region.total()));
        ++n;
      }
    }
    meanPrecision = sumP / n;
    meanRecall = sumR / n;
  };
  for (int t : {4, 8, 10, 12, 16, 20, 30}) {
    double p = 0, share = 0, r = 0;
    measure(t, p, share, r);
    std::printf("tolerance %2d: mean precision %.3f, mean recall %.3f, largest fill %.1f%% of the image\n", t, p,
                r, 100 * share);
  }
  double p = 0, share = 0, r = 0;
  measure(kDefaultFloodTolerance, p, share, r);
  EXPECT_GT(p, 0.9);
  EXPECT_LT(share, 0.2);
  EXPECT_GT(r, 0.02);  // it does fill something beyond the clicked pixel
}

// Issue 11 item 6: a flush stores a revision only when the mask differs from the last stored one.
TEST(Session, UnchangedMaskWritesNoRevision) {
  QTemporaryDir dir;
  const QString path = QString::fromStdString(labtest::makeProject(dir, 2));
  LabelSession s;
  ASSERT_TRUE(s.open(path).ok());
  const auto img = s.currentImageId();
  const auto cls = s.currentClassId();
  // An edit painted back before the save: nothing to store (no revision exists yet).
  EditRecorder rec;
  rec.begin(s.mask());
  rec.touch(paintSegment(s.mask(), {20, 20}, {40, 20}, 3, false));
  const MaskPatch patch = rec.finish(s.mask());
  s.maskEdited(patch.rect, "brush");
  ASSERT_TRUE(s.applyPatch(img, cls, patch, true));
  EXPECT_EQ(s.flush().value(), 0);
  EXPECT_EQ(s.revisions()->size(), 0u);
  // Redo and save: revision 1. Undo + redo (net nothing) writes nothing.
  ASSERT_TRUE(s.applyPatch(img, cls, patch, false));
  EXPECT_EQ(s.flush().value(), 1);
  ASSERT_TRUE(s.applyPatch(img, cls, patch, true));
  ASSERT_TRUE(s.applyPatch(img, cls, patch, false));
  EXPECT_TRUE(s.hasUnsavedChanges());
  EXPECT_EQ(s.flush().value(), 0);
  EXPECT_FALSE(s.hasUnsavedChanges());
  // A real change is stored.
  ASSERT_TRUE(s.applyPatch(img, cls, patch, true));
  EXPECT_EQ(s.flush().value(), 2);
  EXPECT_EQ(s.revisions()->size(), 2u);
  // After switching away and back the comparison is with the stored revision 2.
  ASSERT_TRUE(s.selectImage(1).ok());
  ASSERT_TRUE(s.selectImage(0).ok());
  s.maskEdited({0, 0, 1, 1}, "touch");
  EXPECT_EQ(s.flush().value(), 0);
}

TEST(FloodFill, RefusesASeedOutsideTheImage) {
  cv::Mat img(10, 10, CV_8UC3, cv::Scalar::all(0));
  cv::Mat m = zeros(10, 10);
  auto r = floodFillSimilar(m, img, {12, 3}, 5, false);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "flood fill seed (12, 3) is outside the image");
  EXPECT_EQ(count(m), 0);
}

TEST(GrabCut, SeparatesABrightSquareFromADarkBackground) {
  cv::Mat img(120, 160, CV_8UC3);
  cv::RNG rng(5);
  rng.fill(img, cv::RNG::UNIFORM, cv::Scalar::all(10), cv::Scalar::all(50));
  const cv::Rect square(60, 40, 40, 40);
  cv::Mat noise(square.size(), CV_8UC3);
  rng.fill(noise, cv::RNG::UNIFORM, cv::Scalar::all(200), cv::Scalar::all(240));
  noise.copyTo(img(square));
  cv::Mat strokes = zeros(160, 120);
  cv::line(strokes, {70, 60}, {90, 60}, cv::Scalar(1), 3);          // inside the square
  cv::rectangle(strokes, {40, 20}, {120, 100}, cv::Scalar(2), 3);    // around it
  cv::Mat m = zeros(160, 120);
  auto r = grabCutStrokes(m, img, strokes);
  ASSERT_TRUE(r.ok()) << r.message();
  cv::Mat truth = zeros(160, 120);
  truth(square).setTo(255);
  const int inter = count(m & truth);
  const int uni = count(m | truth);
  EXPECT_GT(static_cast<double>(inter) / uni, 0.95);
  // The ROI is around the strokes, not the whole image.
  EXPECT_LT(r.value().area(), 160 * 120);
  EXPECT_EQ(count(m), count(m(r.value())));
}

TEST(GrabCut, NeedsBothKindsOfStroke) {
  cv::Mat img(50, 50, CV_8UC3, cv::Scalar::all(0));
  cv::Mat m = zeros(50, 50);
  cv::Mat strokes = zeros(50, 50);
  cv::circle(strokes, {20, 20}, 3, cv::Scalar(1), cv::FILLED);
  auto r = grabCutStrokes(m, img, strokes);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "grabcut needs a background stroke (right button)");
  EXPECT_EQ(count(m), 0);
}

// ---- patches and undo --------------------------------------------------------------------------

TEST(Patch, HoldsOnlyTheChangedRectangle) {
  cv::Mat a = zeros();
  cv::Mat b = a.clone();
  b.at<uchar>(10, 20) = 255;
  b.at<uchar>(30, 5) = 255;
  const MaskPatch p = diffPatch(a, b);
  EXPECT_EQ(p.rect, cv::Rect(5, 10, 16, 21));
  EXPECT_EQ(p.bytes(), 2u * 16 * 21);
  EXPECT_TRUE(diffPatch(a, a).empty());
}

TEST(Undo, RandomSequenceUndoesAndRedoesExactly) {
  cv::RNG rng(11);
  cv::Mat m = zeros(200, 150);
  std::vector<cv::Mat> states{m.clone()};
  std::vector<MaskPatch> patches;
  EditRecorder rec;
  for (int i = 0; i < 40; ++i) {
    rec.begin(m);
    const int tool = rng.uniform(0, 3);
    if (tool == 0) {
      cv::Point a(rng.uniform(0, 200), rng.uniform(0, 150));
      for (int k = 0; k < 5; ++k) {
        cv::Point b(rng.uniform(0, 200), rng.uniform(0, 150));
        rec.touch(paintSegment(m, a, b, rng.uniform(1, 12), rng.uniform(0, 2) == 1));
        a = b;
      }
    } else {
      std::vector<cv::Point> poly;
      for (int k = 0; k < 4; ++k) poly.emplace_back(rng.uniform(0, 200), rng.uniform(0, 150));
      rec.touch(fillPolygon(m, poly, tool == 2));
    }
    const MaskPatch p = rec.finish(m);
    // The patch covers every change.
    const cv::Rect changed = diffPatch(states.back(), m).rect;
    EXPECT_EQ(changed & p.rect, changed);
    patches.push_back(p);
    states.push_back(m.clone());
  }
  for (int i = static_cast<int>(patches.size()) - 1; i >= 0; --i) {
    applyPatch(m, patches[i], true);
    ASSERT_TRUE(equal(m, states[i])) << "undo " << i;
  }
  for (std::size_t i = 0; i < patches.size(); ++i) {
    applyPatch(m, patches[i], false);
    ASSERT_TRUE(equal(m, states[i + 1])) << "redo " << i;
  }
}

// ---- input checks ----------------------------------------------------------------------------

TEST(Checks, RefuseBadImagesAndMasks) {
  EXPECT_EQ(checkImage(cv::Mat(), "a.png").message(), "image 'a.png' is 0x0");
  EXPECT_EQ(checkImage(cv::Mat(10, 8200 + 1, CV_8UC1), "big.png").message(),
            "image 'big.png' is 8201x10, larger than 8192x8192");
  EXPECT_FALSE(checkImage(cv::Mat(10, 10, CV_16UC1), "d.png").ok());
  EXPECT_TRUE(checkImage(cv::Mat(10, 10, CV_8UC3), "ok.png").ok());
  EXPECT_EQ(checkMaskSize(cv::Mat(480, 640, CV_8UC1), {320, 240}, "img_004.png").message(),
            "mask 'img_004.png' is 640x480 but its image is 320x240");
  EXPECT_TRUE(checkMaskSize(cv::Mat(240, 320, CV_8UC1), {320, 240}, "x").ok());
  EXPECT_FALSE(parseColor("#12345").has_value());
  EXPECT_FALSE(parseColor("#12345g").has_value());
  EXPECT_EQ(*parseColor("#ff8000"), cv::Scalar(0, 128, 255));
}

// ---- session ---------------------------------------------------------------------------------

class SessionTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(m_dir.isValid());
    m_path = labtest::makeProject(m_dir);
    ASSERT_FALSE(m_path.empty());
    auto r = m_session.open(QString::fromStdString(m_path));
    ASSERT_TRUE(r.ok()) << r.message();
  }
  QTemporaryDir m_dir;
  std::string m_path;
  LabelSession m_session;
};

TEST_F(SessionTest, OpensFirstImageAndClassWithAnEmptyMask) {
  EXPECT_EQ(m_session.images().size(), 3u);
  EXPECT_EQ(m_session.currentIndex(), 0);
  ASSERT_TRUE(m_session.currentClass().has_value());
  EXPECT_EQ(m_session.currentClass()->name, "hand");
  EXPECT_EQ(m_session.mask().size(), cv::Size(160, 120));
  EXPECT_EQ(count(m_session.mask()), 0);
  EXPECT_FALSE(m_session.hasUnsavedChanges());
}

TEST_F(SessionTest, FlushSavesOneRevisionAndSwitchingSavesFirst) {
  paintSegment(m_session.mask(), {20, 20}, {60, 20}, 5, false);
  const cv::Mat painted = m_session.mask().clone();
  m_session.maskEdited({0, 0, 160, 120}, "brush");
  EXPECT_TRUE(m_session.hasUnsavedChanges());
  // Switching images saves the pending edit first.
  ASSERT_TRUE(m_session.selectImage(1).ok());
  EXPECT_FALSE(m_session.hasUnsavedChanges());
  EXPECT_EQ(count(m_session.mask()), 0);
  EXPECT_EQ(m_session.images()[0].revisions, 1);
  auto p = project::Project::open(m_path, true);
  ASSERT_TRUE(p.ok());
  const auto img0 = m_session.images()[0].info.id;
  auto revs = (*p)->maskRevisions(img0, m_session.currentClassId());
  ASSERT_TRUE(revs.ok());
  ASSERT_EQ(revs->size(), 1u);
  EXPECT_EQ(revs->front().note, "brush");
  EXPECT_EQ(revs->front().foreground, count(painted));
  ASSERT_TRUE(m_session.selectImage(0).ok());
  EXPECT_TRUE(equal(m_session.mask(), painted));
}

TEST_F(SessionTest, AutosaveHappensAfterTheDebounce) {
  m_session.setAutosaveDelay(50);
  int saved = 0;
  QObject::connect(&m_session, &LabelSession::saved, [&](int r) { saved = r; });
  m_session.setEditing(true);
  paintSegment(m_session.mask(), {30, 30}, {30, 30}, 4, false);
  m_session.maskEdited({20, 20, 20, 20}, "brush");
  QElapsedTimer t;
  t.start();
  // While the stroke is still open, nothing is saved.
  while (t.elapsed() < 200) QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
  EXPECT_EQ(saved, 0);
  m_session.setEditing(false);
  t.restart();
  while (saved == 0 && t.elapsed() < 2000) QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
  EXPECT_EQ(saved, 1);
  EXPECT_FALSE(m_session.hasUnsavedChanges());
}

TEST_F(SessionTest, RevisionsAreAppendOnlyAndRestoreAppends) {
  const project::Id cls = m_session.currentClassId();
  const project::Id img = m_session.currentImageId();
  std::vector<cv::Mat> saved;
  for (int i = 0; i < 3; ++i) {
    paintSegment(m_session.mask(), {10 + 30 * i, 50}, {10 + 30 * i, 50}, 6, false);
    m_session.maskEdited({0, 0, 160, 120}, "brush");
    auto r = m_session.flush();
    ASSERT_TRUE(r.ok());
    EXPECT_EQ(r.value(), i + 1);
    saved.push_back(m_session.mask().clone());
  }
  auto restored = m_session.restoreRevision(1);
  ASSERT_TRUE(restored.ok()) << restored.message();
  EXPECT_EQ(restored->revision, 4);
  EXPECT_TRUE(equal(m_session.mask(), saved[0]));
  auto revs = m_session.revisions();
  ASSERT_TRUE(revs.ok());
  ASSERT_EQ(revs->size(), 4u);
  // Older revisions are untouched.
  for (int i = 0; i < 3; ++i) {
    auto m = m_session.project()->loadMask(img, cls, i + 1);
    ASSERT_TRUE(m.ok() && m->has_value());
    EXPECT_TRUE(equal(**m, saved[i])) << "revision " << i + 1;
  }
  EXPECT_FALSE(m_session.restoreRevision(9).ok());
  EXPECT_EQ(m_session.revisions()->size(), 4u);
}

TEST_F(SessionTest, UndoPatchesRestoreTheMaskAndSaveNewRevisions) {
  const cv::Mat before = m_session.mask().clone();
  EditRecorder rec;
  rec.begin(m_session.mask());
  rec.touch(paintSegment(m_session.mask(), {40, 40}, {80, 60}, 7, false));
  const MaskPatch patch = rec.finish(m_session.mask());
  const cv::Mat after = m_session.mask().clone();
  m_session.maskEdited(patch.rect, "brush");
  ASSERT_EQ(m_session.flush().value(), 1);
  ASSERT_TRUE(m_session.applyPatch(m_session.currentImageId(), m_session.currentClassId(), patch, true));
  EXPECT_TRUE(equal(m_session.mask(), before));
  ASSERT_EQ(m_session.flush().value(), 2);
  ASSERT_TRUE(m_session.applyPatch(m_session.currentImageId(), m_session.currentClassId(), patch, false));
  EXPECT_TRUE(equal(m_session.mask(), after));
  // A patch of another image is not applied.
  EXPECT_FALSE(m_session.applyPatch(m_session.images()[2].info.id, m_session.currentClassId(), patch, true));
  EXPECT_TRUE(equal(m_session.mask(), after));
}

TEST_F(SessionTest, ClassNamesEmptyOrDuplicateChangeNothing) {
  auto empty = m_session.addClass("  ", "#00ff00");
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.message(), "class name is empty");
  auto dup = m_session.addClass("hand", "#00ff00");
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.message(), "class name 'hand' is already used");
  auto badColor = m_session.addClass("cup", "green");
  EXPECT_FALSE(badColor.ok());
  EXPECT_EQ(m_session.project()->classes()->size(), 1u);
  auto ok = m_session.addClass("cup", "#00ff00");
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(m_session.currentClassId(), ok.value());
  EXPECT_FALSE(m_session.renameClass(ok.value(), "hand").ok());
  EXPECT_TRUE(m_session.renameClass(ok.value(), "mug").ok());
  EXPECT_EQ(m_session.currentClass()->name, "mug");
}

TEST_F(SessionTest, DeleteClassRemovesItsMasks) {
  paintSegment(m_session.mask(), {10, 10}, {10, 10}, 3, false);
  m_session.maskEdited({0, 0, 20, 20}, "brush");
  ASSERT_TRUE(m_session.flush().ok());
  const auto cls = m_session.currentClassId();
  EXPECT_EQ(m_session.maskCountOfClass(cls).value(), 1);
  ASSERT_TRUE(m_session.deleteClass(cls).ok());
  EXPECT_TRUE(m_session.classes().empty());
  EXPECT_EQ(m_session.currentClassId(), 0);
  EXPECT_TRUE(m_session.mask().empty());
}

TEST_F(SessionTest, RolesAreStored) {
  ASSERT_TRUE(m_session.setRole(2, project::Role::Validation).ok());
  EXPECT_EQ(m_session.images()[2].info.role, project::Role::Validation);
  auto p = project::Project::open(m_path, true);
  EXPECT_EQ((*p)->image(m_session.images()[2].info.id)->role, project::Role::Validation);
  EXPECT_FALSE(m_session.setRole(7, project::Role::Train).ok());
}

TEST_F(SessionTest, GenomeErrorsKeepThePreviousPrediction) {
  auto r = m_session.loadGenome("{\"format\":", "broken.json");
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(m_session.hasGenome());
  EXPECT_TRUE(m_session.prediction().empty());
}

TEST(SessionOpen, ShowsTheLabelStateOfMasksSavedBefore) {
  QTemporaryDir dir;
  const std::string path = labtest::makeProject(dir, 2);
  {
    auto p = project::Project::open(path);
    ASSERT_TRUE(p.ok());
    const auto img = (*p)->imageByName("img_1").value()->id;
    const auto cls = (*p)->classByName("hand").value()->id;
    cv::Mat m = cv::Mat::zeros(120, 160, CV_8UC1);
    ASSERT_TRUE((*p)->saveMask(img, cls, m).ok());
    ASSERT_TRUE((*p)->saveMask(img, cls, m + 255).ok());
  }
  LabelSession s;
  ASSERT_TRUE(s.open(QString::fromStdString(path)).ok());
  EXPECT_EQ(s.images()[0].revisions, 0);
  EXPECT_EQ(s.images()[1].revisions, 2);
  ASSERT_TRUE(s.selectImage(1).ok());
  EXPECT_EQ(cv::countNonZero(s.mask()), 160 * 120);
}

TEST_F(SessionTest, GenomeArtefactGivesThePrediction) {
  cgp::Genome g;
  cgp::Node n;
  n.function = cgprt::findFunction("max");
  ASSERT_GE(n.function, 0);
  g.nodes.push_back(n);  // max(grey, grey)
  g.threshold = 128;
  const std::string json = cgp::toJson(g);
  auto id = m_session.project()->addArtefact("genome", "best", {json.begin(), json.end()});
  ASSERT_TRUE(id.ok());
  auto other = m_session.project()->addArtefact("cgp-export", "code", {'x'});
  ASSERT_TRUE(other.ok());
  auto wrong = m_session.loadGenomeArtefact(other.value());
  ASSERT_FALSE(wrong.ok());
  EXPECT_EQ(wrong.message(), "artefact 'code' is a 'cgp-export', not a genome");
  EXPECT_FALSE(m_session.hasGenome());
  auto r = m_session.loadGenomeArtefact(id.value());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(m_session.genomeLabel(), "best");
  cv::Mat grey;
  cv::cvtColor(m_session.image(), grey, cv::COLOR_BGR2GRAY);
  EXPECT_TRUE(equal(m_session.prediction(), grey > 128));
  EXPECT_GT(count(m_session.prediction()), 0);
}

TEST(SessionOpen, RefusesAMissingProject) {
  LabelSession s;
  auto r = s.open("/nonexistent/dir/x.handeye");
  EXPECT_FALSE(r.ok());
  EXPECT_FALSE(s.isOpen());
  EXPECT_FALSE(r.message().empty());
}

// ---- headless commands -----------------------------------------------------------------------

namespace {

struct CmdRun {
  int code = 0;
  QString out;
  QString err;
};

CmdRun runCommand(const QString& name, const QStringList& args) {
  CmdRun r;
  QTextStream out(&r.out);
  QTextStream err(&r.err);
  api::CommandIO io{out, err};
  for (const auto& c : labelCommands())
    if (c.name == name) {
      r.code = c.run(args, io);
      out.flush();
      err.flush();
      return r;
    }
  r.code = -100;
  return r;
}

}  // namespace

class CommandTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(m_dir.isValid());
    m_path = QString::fromStdString(labtest::makeProject(m_dir));
    ASSERT_FALSE(m_path.isEmpty());
  }
  std::unique_ptr<project::Project> open() { return std::move(project::Project::open(m_path.toStdString()).value()); }
  QTemporaryDir m_dir;
  QString m_path;
};

TEST_F(CommandTest, ClassesAddRenameDelete) {
  CmdRun r = runCommand("classes", {m_path, "--add", "cup", "--color", "#00ff00"});
  EXPECT_EQ(r.code, 0) << r.err.toStdString();
  r = runCommand("classes", {m_path, "--add", "cup"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.trimmed(), "error: class name 'cup' is already used");
  r = runCommand("classes", {m_path, "--add", "", "--color", "#00ff00"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.trimmed(), "error: class name is empty");
  r = runCommand("classes", {m_path, "--add", "x", "--color", "red"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(open()->classes()->size(), 2u);
  r = runCommand("classes", {m_path, "--rename", "cup", "mug"});
  EXPECT_EQ(r.code, 0) << r.err.toStdString();
  r = runCommand("classes", {m_path, "--rename", "nothing", "b"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.trimmed(), "error: class 'nothing' does not exist");
  r = runCommand("classes", {m_path, "--json"});
  ASSERT_EQ(r.code, 0);
  const auto doc = QJsonDocument::fromJson(r.out.toUtf8());
  const auto classes = doc.object()["classes"].toArray();
  ASSERT_EQ(classes.size(), 2);
  EXPECT_EQ(classes[1].toObject()["name"].toString(), "mug");
  EXPECT_EQ(classes[1].toObject()["color"].toString(), "#00ff00");
  r = runCommand("classes", {m_path, "--delete", "mug"});
  EXPECT_EQ(r.code, 0);
  EXPECT_EQ(open()->classes()->size(), 1u);
}

TEST_F(CommandTest, RevisionsAndRestore) {
  {
    auto p = open();
    const auto img = p->imageByName("img_1").value()->id;
    const auto cls = p->classByName("hand").value()->id;
    cv::Mat m = cv::Mat::zeros(120, 160, CV_8UC1);
    ASSERT_TRUE(p->saveMask(img, cls, m, "first").ok());
    m(cv::Rect(0, 0, 10, 10)).setTo(255);
    ASSERT_TRUE(p->saveMask(img, cls, m, "second").ok());
  }
  CmdRun r = runCommand("revisions", {m_path, "img_1", "--class", "hand", "--json"});
  ASSERT_EQ(r.code, 0) << r.err.toStdString();
  auto revs = QJsonDocument::fromJson(r.out.toUtf8()).object()["revisions"].toArray();
  ASSERT_EQ(revs.size(), 2);
  EXPECT_EQ(revs[1].toObject()["foreground"].toInt(), 100);
  EXPECT_EQ(revs[0].toObject()["note"].toString(), "first");

  r = runCommand("restore", {m_path, "img_1", "--class", "hand", "--revision", "1"});
  ASSERT_EQ(r.code, 0) << r.err.toStdString();
  auto p = open();
  const auto img = p->imageByName("img_1").value()->id;
  const auto cls = p->classByName("hand").value()->id;
  EXPECT_EQ(p->maskRevisions(img, cls)->size(), 3u);
  EXPECT_EQ(cv::countNonZero(**p->loadMask(img, cls)), 0);

  r = runCommand("restore", {m_path, "img_1", "--class", "hand", "--revision", "x"});
  EXPECT_EQ(r.code, 1);
  r = runCommand("restore", {m_path, "img_9", "--class", "hand", "--revision", "1"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.trimmed(), "error: image 'img_9' does not exist");
  r = runCommand("revisions", {m_path, "img_1", "--class", "cat"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.trimmed(), "error: class 'cat' does not exist");
  EXPECT_EQ(p->maskRevisions(img, cls)->size(), 3u);
}

TEST_F(CommandTest, SetRole) {
  CmdRun r = runCommand("set-role", {m_path, "img_2", "validation"});
  ASSERT_EQ(r.code, 0) << r.err.toStdString();
  EXPECT_EQ(open()->imageByName("img_2").value()->role, project::Role::Validation);
  r = runCommand("set-role", {m_path, "img_2", "testing"});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.trimmed(), "error: role 'testing' is not train, validation or unused");
  EXPECT_EQ(open()->imageByName("img_2").value()->role, project::Role::Validation);
  r = runCommand("set-role", {m_path, "img_2"});
  EXPECT_EQ(r.code, 2);
  r = runCommand("set-role", {m_dir.filePath("missing.handeye"), "img_2", "train"});
  EXPECT_EQ(r.code, 1);
  EXPECT_FALSE(QFile::exists(m_dir.filePath("missing.handeye")));
}

TEST_F(CommandTest, HelpAnswersWithUsage) {
  CmdRun r = runCommand("revisions", {"--help"});
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(r.out.contains("revisions PROJECT IMAGE --class NAME"));
}

namespace {
void writeFile(const QString& path, const QByteArray& bytes) {
  QFile f(path);
  ASSERT_TRUE(f.open(QIODevice::WriteOnly));
  f.write(bytes);
}
}  // namespace

TEST_F(CommandTest, ImportLabelmePolygon) {
  const QString json = m_dir.filePath("img_1.json");
  writeFile(json, R"({"version":"5.0.1","flags":{},"imagePath":"img_1.png","imageHeight":120,
    "imageWidth":160,"imageData":null,"shapes":[{"label":"hand","shape_type":"polygon",
    "points":[[10,10],[49,10],[49,29],[10,29]],"group_id":null,"flags":{}}]})");
  CmdRun r = runCommand("import-labelme", {m_path, json, "--class", "hand", "--json"});
  ASSERT_EQ(r.code, 0) << r.err.toStdString();
  EXPECT_EQ(QJsonDocument::fromJson(r.out.toUtf8()).object()["imported"].toInt(), 1);
  auto p = open();
  const auto img = p->imageByName("img_1").value()->id;
  const auto cls = p->classByName("hand").value()->id;
  auto m = p->loadMask(img, cls);
  ASSERT_TRUE(m.ok() && m->has_value());
  // labelme points are pixel centres: the polygon covers about 40 x 20 pixels.
  EXPECT_NEAR(cv::countNonZero(**m), 40 * 20, 80);
  EXPECT_EQ((**m).at<uchar>(20, 30), 255);
  EXPECT_EQ((**m).at<uchar>(60, 100), 0);
}

TEST_F(CommandTest, ImportLabelmeBadInputSavesNothing) {
  const QString outside = m_dir.filePath("img_0.json");
  writeFile(outside, R"({"imagePath":"img_0.png","imageHeight":120,"imageWidth":160,
    "shapes":[{"label":"hand","shape_type":"polygon","points":[[10,10],[700,20],[30,40]]}]})");
  CmdRun r = runCommand("import-labelme", {m_path, outside, "--class", "hand"});
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(r.err.startsWith("error: ")) << r.err.toStdString();
  EXPECT_TRUE(r.err.contains("outside")) << r.err.toStdString();
  EXPECT_EQ(r.err.count('\n'), 1);
  const QString malformed = m_dir.filePath("img_2.json");
  writeFile(malformed, R"({"imagePath":"img_2.png","shapes":[{"label":)");
  r = runCommand("import-labelme", {m_path, malformed, "--class", "hand"});
  EXPECT_EQ(r.code, 1);
  EXPECT_TRUE(r.err.contains("img_2.json")) << r.err.toStdString();
  r = runCommand("import-labelme", {m_path, malformed});
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(r.err.trimmed(), "error: --class NAME is required");
  auto p = open();
  const auto cls = p->classByName("hand").value()->id;
  EXPECT_EQ(p->maskCountOfClass(cls).value(), 0);
}

TEST_F(SessionTest, MaskFolderOfTheWrongSizeSavesNothing) {
  QTemporaryDir masks;
  cv::Mat wrong = cv::Mat::zeros(48, 64, CV_8UC1);
  wrong(cv::Rect(0, 0, 10, 10)).setTo(255);
  ASSERT_TRUE(cv::imwrite(masks.filePath("img_0.png").toStdString(), wrong));
  cv::Mat right = cv::Mat::zeros(120, 160, CV_8UC1);
  ASSERT_TRUE(cv::imwrite(masks.filePath("img_1.png").toStdString(), right));
  auto r = m_session.importMaskFolder(masks.path());
  ASSERT_FALSE(r.ok());
  EXPECT_TRUE(QString::fromStdString(r.message()).contains("64x48")) << r.message();
  EXPECT_EQ(m_session.maskCountOfClass(m_session.currentClassId()).value(), 0);
  // The right size imports (and is shown when it is the current image).
  ASSERT_TRUE(cv::imwrite(masks.filePath("img_0.png").toStdString(), 255 - right));
  auto ok = m_session.importMaskFolder(masks.path());
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(ok->imported, 2);
  EXPECT_EQ(cv::countNonZero(m_session.mask()), 160 * 120);
  EXPECT_EQ(m_session.images()[0].revisions, 1);
}

TEST_F(SessionTest, MaskFolderOfLabelImagesImportsTheChosenLabels) {
  QTemporaryDir masks;
  cv::Mat labels(120, 160, CV_8UC1, cv::Scalar(1));
  labels(cv::Rect(0, 0, 40, 120)).setTo(2);
  ASSERT_TRUE(cv::imwrite(masks.filePath("img_0.png").toStdString(), labels));
  auto refused = m_session.importMaskFolder(masks.path());
  ASSERT_FALSE(refused.ok());
  EXPECT_NE(refused.message().find("holds several labels: 1 (14400 px), 2 (4800 px)"), std::string::npos)
      << refused.message();
  EXPECT_EQ(m_session.maskCountOfClass(m_session.currentClassId()).value(), 0);
  EXPECT_FALSE(m_session.importMaskFolder(masks.path(), "1;2").ok());
  auto ok = m_session.importMaskFolder(masks.path(), "2");
  ASSERT_TRUE(ok.ok()) << ok.message();
  EXPECT_EQ(ok->imported, 1);
  EXPECT_EQ(cv::countNonZero(m_session.mask()), 40 * 120);
  EXPECT_EQ(cv::countNonZero(m_session.mask()(cv::Rect(0, 0, 40, 120))), 40 * 120);
}

TEST_F(SessionTest, ExportThenImportCocoRoundTrips) {
  paintSegment(m_session.mask(), {40, 40}, {90, 70}, 9, false);
  const cv::Mat painted = m_session.mask().clone();
  m_session.maskEdited({0, 0, 160, 120}, "brush");
  const QString file = m_dir.filePath("coco.json");
  auto n = m_session.exportCoco(file);
  ASSERT_TRUE(n.ok()) << n.message();
  EXPECT_EQ(n.value(), 1);
  m_session.mask().setTo(0);
  m_session.maskEdited({0, 0, 160, 120}, "clear");
  ASSERT_TRUE(m_session.flush().ok());
  auto r = m_session.importCoco(file);
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->imported, 1);
  EXPECT_TRUE(equal(m_session.mask(), painted));
}

// ---- crash test ------------------------------------------------------------------------------

namespace {

// Stroke `i` of the crash child, from one random stream: the parent replays the same strokes to
// know every saved mask pixel for pixel without trusting what the child says.
void crashStroke(cv::Mat& mask, cv::RNG& rng, int i) {
  const cv::Point a(rng.uniform(0, 160), rng.uniform(0, 120));
  const cv::Point b(rng.uniform(0, 160), rng.uniform(0, 120));
  paintSegment(mask, a, b, rng.uniform(2, 10), i % 3 == 2);
}

int crashChild(const QString& path) {
  LabelSession s;
  if (auto r = s.open(path); !r) {
    std::fprintf(stderr, "%s\n", r.message().c_str());
    return 1;
  }
  cv::RNG rng(1);
  for (int i = 0;; ++i) {
    crashStroke(s.mask(), rng, i);
    s.maskEdited({0, 0, 160, 120}, "brush");
    auto r = s.flush();
    if (!r) {
      std::fprintf(stderr, "%s\n", r.message().c_str());
      return 1;
    }
    if (r.value() == 0) continue;  // the stroke changed nothing: no revision is written
    std::printf("saved %d %d\n", r.value(), i);
    std::fflush(stdout);
  }
}

}  // namespace

TEST(Crash, SigkillKeepsEveryReportedRevision) {
  QTemporaryDir dir;
  const QString path = QString::fromStdString(labtest::makeProject(dir, 1));
  ASSERT_FALSE(path.isEmpty());
  cv::Mat initial;  // the mask the child starts from (the session opens the same image and class)
  {
    LabelSession s;
    ASSERT_TRUE(s.open(path).ok());
    initial = s.mask().clone();
  }
  ASSERT_FALSE(initial.empty());
  QProcess child;
  child.start(QCoreApplication::applicationFilePath(), {"--crash-child", path});
  ASSERT_TRUE(child.waitForStarted(5000));
  std::map<int, int> reported;  // revision -> index of the last stroke in it
  QByteArray buffer;
  QElapsedTimer t;
  t.start();
  while (reported.size() < 25 && t.elapsed() < 20000) {
    child.waitForReadyRead(200);
    buffer += child.readAllStandardOutput();
    int nl;
    while ((nl = buffer.indexOf('\n')) >= 0) {
      const auto parts = buffer.left(nl).split(' ');
      buffer.remove(0, nl + 1);
      if (parts.size() == 3 && parts[0] == "saved") reported[parts[1].toInt()] = parts[2].toInt();
    }
    ASSERT_NE(child.state(), QProcess::NotRunning) << child.readAllStandardError().toStdString();
  }
  child.kill();  // SIGKILL
  ASSERT_TRUE(child.waitForFinished(5000));
  ASSERT_GE(reported.size(), 25u);
  auto p = project::Project::open(path.toStdString());
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_EQ((*p)->integrityCheck().value(), "ok");
  const auto img = (*p)->imageByName("img_0").value()->id;
  const auto cls = (*p)->classByName("hand").value()->id;
  auto revs = (*p)->maskRevisions(img, cls);
  ASSERT_TRUE(revs.ok());
  std::map<int, int> stored;
  for (const auto& m : revs.value()) stored[m.revision] = m.foreground;
  // Replay the strokes: after stroke i the mask must be exactly what revision(i) holds.
  std::map<int, cv::Mat> expected;  // stroke index -> mask after it
  int lastStroke = 0;
  for (const auto& [rev, stroke] : reported) lastStroke = std::max(lastStroke, stroke);
  {
    cv::Mat replay = initial.clone();
    cv::RNG rng(1);
    for (int i = 0; i <= lastStroke; ++i) {
      crashStroke(replay, rng, i);
      expected[i] = replay.clone();
    }
  }
  int distinct = 0;
  for (const auto& [rev, stroke] : reported) {
    ASSERT_TRUE(stored.count(rev)) << "revision " << rev << " was reported saved but is missing";
    auto mask = (*p)->loadMask(img, cls, rev);
    ASSERT_TRUE(mask.ok() && mask->has_value());
    const cv::Mat& want = expected.at(stroke);
    ASSERT_EQ((*mask)->size(), want.size()) << "revision " << rev;
    EXPECT_EQ(cv::countNonZero(**mask != want), 0) << "revision " << rev << " differs from stroke " << stroke;
    EXPECT_EQ(stored[rev], cv::countNonZero(want)) << "revision " << rev;
    if (stroke > 0 && !equal(expected.at(stroke), expected.at(stroke - 1))) ++distinct;
  }
  EXPECT_GT(distinct, 10);  // the strokes really changed the mask from one revision to the next
}

int main(int argc, char** argv) {
  QCoreApplication app(argc, argv);
  if (argc == 3 && std::string(argv[1]) == "--crash-child") return crashChild(QString::fromLocal8Bit(argv[2]));
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
