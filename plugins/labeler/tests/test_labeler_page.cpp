// Page tests: the real LabelerPage on a temporary project under QT_QPA_PLATFORM=offscreen,
// driven with QTest mouse / key events; asserts on mask pixels, stored revisions and pixels of
// the grabbed page.

#include "labelerpage.h"
#include "testproject.h"

#include <handeye/cgp/genome.h>
#include <handeye/testsupport/grab.h>
#include <cgpruntime.h>

#include <QApplication>
#include <QComboBox>
#include <QLabel>
#include <QLineEdit>
#include <QListWidget>
#include <QPushButton>
#include <QSlider>
#include <QSpinBox>
#include <QStackedWidget>
#include <QToolBar>
#include <QToolButton>
#include <QWheelEvent>
#include <QMessageBox>
#include <QTemporaryDir>
#include <QCheckBox>
#include <QHBoxLayout>
#include <QUndoGroup>
#include <QUndoStack>
#include <QtTest>

#include <opencv2/imgproc.hpp>

using namespace handeye;
using namespace handeye::labeler;
using handeye::testsupport::grabLogical;

namespace {

/// A minimal real host: a project path, a job runner, a log.
class TestHost : public api::HostContext {
 public:
  QString path;
  QStringList lines;
  QStringList statuses;
  api::JobRunner runner;
  QString projectPath() const override { return path; }
  api::JobRunner* jobs() override { return &runner; }
  void log(const QString& line) override { lines << line; }
  void showStatus(const QString& message) override { statuses << message; }
};

int storedRevisions(const std::string& path, project::Id img, project::Id cls) {
  auto p = project::Project::open(path, true);
  if (!p) return -1;
  auto revs = (*p)->maskRevisions(img, cls);
  return revs ? static_cast<int>(revs->size()) : -1;
}

cv::Mat storedMask(const std::string& path, project::Id img, project::Id cls) {
  auto p = project::Project::open(path, true);
  if (!p) return {};
  auto m = (*p)->loadMask(img, cls);
  return m && m->has_value() ? **m : cv::Mat();
}

bool equal(const cv::Mat& a, const cv::Mat& b) {
  return !a.empty() && a.size() == b.size() && cv::countNonZero(a != b) == 0;
}

// Counts pixels of `img` that look like the red class colour blended over a dark background.
int reddish(const QImage& img) {
  int n = 0;
  for (int y = 0; y < img.height(); ++y)
    for (int x = 0; x < img.width(); ++x) {
      const QColor c = img.pixelColor(x, y);
      if (c.red() > 110 && c.green() < 60 && c.blue() < 60) ++n;
    }
  return n;
}

}  // namespace

class TestLabelerPage : public QObject {
  Q_OBJECT

 private:
  QTemporaryDir m_dir;
  std::string m_path;
  TestHost* m_host = nullptr;
  LabelerPage* m_page = nullptr;

  QPoint at(int x, int y) {
    return m_page->canvas()->toWidgetPoint(QPointF(x + 0.5, y + 0.5)).toPoint();
  }
  // Takes the page back from a test's own window at scope exit (the fixture deletes it).
  struct GiveBack {
    LabelerPage* page;
    ~GiveBack() { page->setParent(nullptr); }
  };
  // A mouse move without buttons, as the window system delivers it (QTest::mouseMove without a
  // button only moves QCursor, which the offscreen platform does not turn into events).
  void hover(QPoint pos) {
    LabelCanvas* c = m_page->canvas();
    QMouseEvent move(QEvent::MouseMove, QPointF(pos), QPointF(c->mapToGlobal(pos)), Qt::NoButton, Qt::NoButton,
                     Qt::NoModifier);
    QApplication::sendEvent(c, &move);
  }
  void clickRow(int row) {
    QListWidget* strip = m_page->strip();
    const QRect r = strip->visualItemRect(strip->item(row));
    QTest::mouseClick(strip->viewport(), Qt::LeftButton, {}, r.center());
  }
  // Presses a key where the keyboard focus is (as a user's key press goes).
  void key(int k, Qt::KeyboardModifiers mods = {}) {
    QWidget* target = QApplication::focusWidget() ? QApplication::focusWidget() : m_page->window();
    QTest::keyClick(target, static_cast<Qt::Key>(k), mods);
  }
  void activate() {
    m_page->window()->activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(m_page->window()));
  }
  void stroke(const std::vector<QPoint>& imagePoints) {
    LabelCanvas* c = m_page->canvas();
    QTest::mousePress(c, Qt::LeftButton, {}, at(imagePoints[0].x(), imagePoints[0].y()));
    for (const QPoint& p : imagePoints) QTest::mouseMove(c, at(p.x(), p.y()));
    QTest::mouseRelease(c, Qt::LeftButton, {}, at(imagePoints.back().x(), imagePoints.back().y()));
  }

 private slots:
  void init() {
    QVERIFY(m_dir.isValid());
    static int n = 0;
    m_path = labtest::makeProject(m_dir, 3, {160, 120}, "page" + std::to_string(++n) + ".handeye");
    QVERIFY(!m_path.empty());
    m_host = new TestHost;
    m_host->path = QString::fromStdString(m_path);
    m_page = new LabelerPage(m_host);
    m_page->setWindowTitle(QStringLiteral("Labeler[*]"));
    m_page->resize(1000, 640);
    m_page->show();
    QVERIFY(QTest::qWaitForWindowExposed(m_page));
    m_page->canvas()->fitToWindow();
    QVERIFY(m_page->session()->isOpen());
  }

  void cleanup() {
    delete m_page;
    delete m_host;
    m_page = nullptr;
    m_host = nullptr;
  }

  void strokeUndoRedoSwitchAndAutosave() {
    LabelSession* s = m_page->session();
    const project::Id img0 = s->currentImageId();
    const project::Id cls = s->currentClassId();
    m_page->canvas()->setBrushRadius(4);
    QCOMPARE(cv::countNonZero(s->mask()), 0);
    stroke({{20, 30}, {40, 30}, {60, 35}, {80, 40}});
    const cv::Mat painted = s->mask().clone();
    QCOMPARE(painted.at<uchar>(30, 20), uchar(255));
    QCOMPARE(painted.at<uchar>(40, 80), uchar(255));
    QCOMPARE(painted.at<uchar>(100, 20), uchar(0));
    QVERIFY(s->hasUnsavedChanges());
    QCOMPARE(m_page->saveStateText(), QStringLiteral("unsaved changes"));
    QCOMPARE(m_page->undoGroup()->activeStack()->count(), 1);
    // Autosave: one new revision within 2 s of the stroke's end.
    QTRY_COMPARE_WITH_TIMEOUT(storedRevisions(m_path, img0, cls), 1, 2000);
    QVERIFY(equal(storedMask(m_path, img0, cls), painted));
    QTRY_COMPARE(m_page->saveStateText(), QStringLiteral("saved"));

    m_page->undoGroup()->undo();
    QCOMPARE(cv::countNonZero(s->mask()), 0);
    QTRY_COMPARE_WITH_TIMEOUT(storedRevisions(m_path, img0, cls), 2, 2000);
    QCOMPARE(cv::countNonZero(storedMask(m_path, img0, cls)), 0);
    m_page->undoGroup()->redo();
    QVERIFY(equal(s->mask(), painted));

    // Switching images flushes the pending redo at once and shows the other image's mask.
    m_page->stepImage(1);
    QCOMPARE(s->currentIndex(), 1);
    QCOMPARE(storedRevisions(m_path, img0, cls), 3);
    QVERIFY(equal(storedMask(m_path, img0, cls), painted));
    QCOMPARE(cv::countNonZero(s->mask()), 0);
    QVERIFY(m_page->undoGroup()->activeStack() != nullptr);
    QCOMPARE(m_page->undoGroup()->activeStack()->count(), 0);
    m_page->stepImage(-1);
    QVERIFY(equal(s->mask(), painted));
    // The undo history of image 0 survived the switch.
    QCOMPARE(m_page->undoGroup()->activeStack()->count(), 1);
    QVERIFY(m_page->undoGroup()->canUndo());
    m_page->undoGroup()->undo();
    QCOMPARE(cv::countNonZero(s->mask()), 0);
    QVERIFY(m_page->saveNow().ok());
    QCOMPARE(storedRevisions(m_path, img0, cls), 4);
    // The strip shows the label state.
    QVERIFY(m_page->strip()->item(0)->text().contains(QStringLiteral("rev 4")));
    QVERIFY(m_page->strip()->item(1)->text().contains(QStringLiteral("no mask")));
  }

  void keysMoveBetweenImagesAndCloseAPolygon() {
    LabelSession* s = m_page->session();
    m_page->activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(m_page));
    m_page->canvas()->setFocus();
    QTest::keyClick(m_page->canvas(), Qt::Key_D);
    QCOMPARE(s->currentIndex(), 1);
    QTest::keyClick(m_page->canvas(), Qt::Key_PageUp);
    QCOMPARE(s->currentIndex(), 0);
    QTest::keyClick(m_page->canvas(), Qt::Key_P);
    QCOMPARE(m_page->canvas()->tool(), Tool::PolygonFill);
    for (const QPoint& p : {QPoint(10, 10), QPoint(29, 10), QPoint(29, 19), QPoint(10, 19)})
      QTest::mouseClick(m_page->canvas(), Qt::LeftButton, {}, at(p.x(), p.y()));
    QCOMPARE(m_page->canvas()->polygonPoints(), 4);
    QTest::keyClick(m_page->canvas(), Qt::Key_Return);
    QCOMPARE(m_page->canvas()->polygonPoints(), 0);
    QCOMPARE(cv::countNonZero(s->mask()), 20 * 10);
    QCOMPARE(cv::countNonZero(s->mask()(cv::Rect(10, 10, 20, 10))), 20 * 10);
    // Esc drops an open polygon without an edit.
    QTest::mouseClick(m_page->canvas(), Qt::LeftButton, {}, at(50, 50));
    QTest::keyClick(m_page->canvas(), Qt::Key_Escape);
    QCOMPARE(m_page->canvas()->polygonPoints(), 0);
    QCOMPARE(m_page->undoGroup()->activeStack()->count(), 1);
    // [ and ] change the brush size; F1 toggles the help overlay.
    const int r = m_page->canvas()->brushRadius();
    QTest::keyClick(m_page->canvas(), Qt::Key_BracketRight);
    QVERIFY(m_page->canvas()->brushRadius() > r);
    QTest::keyClick(m_page->canvas(), Qt::Key_F1);
    QVERIFY(m_page->canvas()->helpVisible());
    QTest::keyClick(m_page->canvas(), Qt::Key_M);
    QVERIFY(!m_page->canvas()->maskVisible());
  }

  void classErrorsChangeNothing() {
    LabelSession* s = m_page->session();
    const auto before = s->project()->classes()->size();
    QVERIFY(!m_page->addClassFromUi(QString()).ok());
    QTRY_VERIFY(m_page->errorBox()->isVisible());
    QCOMPARE(m_page->errorBox()->text(), QStringLiteral("class name is empty"));
    m_page->errorBox()->close();
    QVERIFY(!m_page->addClassFromUi(QStringLiteral("hand")).ok());
    QCOMPARE(m_page->errorBox()->text(), QStringLiteral("class name 'hand' is already used"));
    QCOMPARE(s->project()->classes()->size(), before);
    QCOMPARE(m_page->classList()->count(), static_cast<int>(before));
    QVERIFY(m_page->addClassFromUi(QStringLiteral("cup")).ok());
    QCOMPARE(m_page->classList()->count(), static_cast<int>(before) + 1);
  }

  void deleteClassAsksWithTheRevisionCount() {
    LabelSession* s = m_page->session();
    stroke({{30, 30}, {35, 35}});
    QVERIFY(m_page->saveNow().ok());
    QString asked;
    m_page->setConfirm([&](const QString& q) { asked = q; return false; });
    QVERIFY(m_page->deleteClassFromUi(s->currentClassId()).ok());
    QCOMPARE(asked, QStringLiteral("Delete class 'hand' and its 1 mask revisions?"));
    QCOMPARE(s->classes().size(), std::size_t(1));
    m_page->setConfirm([](const QString&) { return true; });
    QVERIFY(m_page->deleteClassFromUi(s->currentClassId()).ok());
    QCOMPARE(s->classes().size(), std::size_t(0));
    QCOMPARE(s->project()->classes()->size(), std::size_t(0));
  }

  void predictionOverlayAndAccept() {
    LabelSession* s = m_page->session();
    cgp::Genome g;
    cgp::Node n;
    n.function = cgprt::findFunction("max");
    QVERIFY(n.function >= 0);
    g.nodes.push_back(n);  // max(grey, grey): the grey input
    g.threshold = 128;     // the bright square only
    QVERIFY(s->loadGenome(cgp::toJson(g), QStringLiteral("grey>128")).ok());
    cv::Mat grey;
    cv::cvtColor(s->image(), grey, cv::COLOR_BGR2GRAY);
    const cv::Mat expected = grey > 128;
    QVERIFY(equal(s->prediction(), expected));
    QVERIFY(m_page->acceptPrediction().ok());
    QVERIFY(equal(s->mask(), expected));
    m_page->undoGroup()->undo();
    QCOMPARE(cv::countNonZero(s->mask()), 0);
    m_page->undoGroup()->redo();
    QVERIFY(equal(s->mask(), expected));
    // The prediction follows the current image.
    m_page->stepImage(1);
    cv::cvtColor(s->image(), grey, cv::COLOR_BGR2GRAY);
    QVERIFY(equal(s->prediction(), grey > 128));
  }

  void floodFillAndGrabCutTools() {
    LabelSession* s = m_page->session();
    m_page->canvas()->setTool(Tool::FloodFill);
    m_page->canvas()->setTolerance(40);
    // The bright square of img_0 is at (40, 30) size 53x40; click inside it.
    QTest::mouseClick(m_page->canvas(), Qt::LeftButton, {}, at(60, 45));
    QCOMPARE(cv::countNonZero(s->mask()), 53 * 40);
    QCOMPARE(cv::countNonZero(s->mask()(cv::Rect(40, 30, 53, 40))), 53 * 40);
    m_page->undoGroup()->undo();
    QCOMPARE(cv::countNonZero(s->mask()), 0);

    m_page->canvas()->setTool(Tool::GrabCut);
    m_page->canvas()->setBrushRadius(6);
    stroke({{55, 45}, {75, 50}});
    QCOMPARE(cv::countNonZero(s->mask()), 0);  // waits for a background stroke
    LabelCanvas* c = m_page->canvas();
    QTest::mousePress(c, Qt::RightButton, {}, at(20, 15));
    for (const QPoint& p : {QPoint(140, 15), QPoint(140, 100), QPoint(20, 100), QPoint(20, 15)})
      QTest::mouseMove(c, at(p.x(), p.y()));
    QTest::mouseRelease(c, Qt::RightButton, {}, at(20, 15));
    cv::Mat truth = cv::Mat::zeros(120, 160, CV_8UC1);
    truth(cv::Rect(40, 30, 53, 40)).setTo(255);
    const double iou = double(cv::countNonZero(s->mask() & truth)) / cv::countNonZero(s->mask() | truth);
    QVERIFY2(iou > 0.9, qPrintable(QString::number(iou)));
  }

  void wheelZoomsAndCtrlWheelSizesTheBrush() {
    LabelCanvas* c = m_page->canvas();
    const double zoom = c->zoom();
    const QPointF pos(c->width() / 2.0, c->height() / 2.0);
    const QPointF anchor = c->toImage(pos);
    QWheelEvent up(pos, c->mapToGlobal(pos), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::NoModifier,
                   Qt::NoScrollPhase, false);
    QApplication::sendEvent(c, &up);
    QVERIFY(c->zoom() > zoom * 1.2);
    // Zoom keeps the image point under the cursor.
    QVERIFY((c->toImage(pos) - anchor).manhattanLength() < 0.01);
    const int radius = c->brushRadius();
    QWheelEvent ctrl(pos, c->mapToGlobal(pos), QPoint(), QPoint(0, 120), Qt::NoButton, Qt::ControlModifier,
                     Qt::NoScrollPhase, false);
    QApplication::sendEvent(c, &ctrl);
    QVERIFY(c->brushRadius() > radius);
    QCOMPARE(c->zoom(), zoom * 1.25);
    // Middle-button drag pans.
    const QPointF before = c->toImage(pos);
    QTest::mousePress(c, Qt::MiddleButton, {}, pos.toPoint());
    QTest::mouseMove(c, (pos + QPointF(40, 0)).toPoint());
    QTest::mouseRelease(c, Qt::MiddleButton, {}, (pos + QPointF(40, 0)).toPoint());
    QVERIFY(c->toImage(pos).x() < before.x() - 1);
    c->fitToWindow();
    QCOMPARE(c->zoom(), zoom);
  }

  void revisionListAndRestore() {
    LabelSession* s = m_page->session();
    stroke({{30, 30}, {40, 40}});
    QVERIFY(m_page->saveNow().ok());
    const cv::Mat first = s->mask().clone();
    stroke({{100, 80}, {120, 90}});
    QVERIFY(m_page->saveNow().ok());
    QCOMPARE(m_page->revisionList()->count(), 2);
    // Newest first; select revision 1 and restore it.
    QCOMPARE(m_page->revisionList()->item(1)->data(Qt::UserRole).toInt(), 1);
    QVERIFY(s->restoreRevision(1).ok());
    QVERIFY(equal(s->mask(), first));
    QCOMPARE(m_page->revisionList()->count(), 3);
    QVERIFY(m_page->revisionList()->item(0)->text().startsWith(QStringLiteral("rev 3")));
  }

  void screenshotShowsTheOverlay() {
    const QImage before = grabLogical(m_page);
    const int redBefore = reddish(before);
    m_page->canvas()->setBrushRadius(15);
    stroke({{20, 90}, {60, 95}, {100, 100}});
    const QImage after = grabLogical(m_page);
    const int redAfter = reddish(after);
    // The stroke covers about 80 x 30 image pixels, each several screen pixels wide.
    QVERIFY2(redAfter - redBefore > 2000, qPrintable(QStringLiteral("%1 -> %2").arg(redBefore).arg(redAfter)));
    if (qEnvironmentVariableIsSet("HANDEYE_WRITE_SCREENSHOT")) QVERIFY(after.save(HANDEYE_SCREENSHOT_PATH));
  }

  void closingThePageFlushesPendingSaves() {
    LabelSession* s = m_page->session();
    const project::Id img = s->currentImageId();
    const project::Id cls = s->currentClassId();
    stroke({{10, 10}, {20, 20}});
    const cv::Mat painted = s->mask().clone();
    QVERIFY(s->hasUnsavedChanges());
    delete m_page;
    m_page = nullptr;
    QCOMPARE(storedRevisions(m_path, img, cls), 1);
    QVERIFY(equal(storedMask(m_path, img, cls), painted));
  }

  void switchingProjectsFlushesFirst() {
    LabelSession* s = m_page->session();
    const project::Id img = s->currentImageId();
    const project::Id cls = s->currentClassId();
    stroke({{10, 10}, {20, 20}});
    const std::string other = labtest::makeProject(m_dir, 2, {80, 60}, "other.handeye");
    m_host->path = QString::fromStdString(other);
    emit m_host->projectChanged(m_host->path);
    QCOMPARE(storedRevisions(m_path, img, cls), 1);
    QCOMPARE(s->images().size(), std::size_t(2));
    QCOMPARE(s->mask().cols, 80);
    QVERIFY(!m_page->undoGroup()->canUndo());
  }

  void badLabelmeImportShowsTheErrorAndSavesNothing() {
    LabelSession* s = m_page->session();
    const QString json = m_dir.filePath(QStringLiteral("bad.json"));
    QFile f(json);
    QVERIFY(f.open(QIODevice::WriteOnly));
    f.write(R"({"imagePath":"img_0.png","imageHeight":120,"imageWidth":160,
      "shapes":[{"label":"hand","shape_type":"polygon","points":[[10,10],[900,20],[30,40]]}]})");
    f.close();
    QVERIFY(!m_page->importFrom(2, json).ok());
    QTRY_VERIFY(m_page->errorBox()->isVisible());
    QVERIFY2(m_page->errorBox()->text().contains(QStringLiteral("outside")),
             qPrintable(m_page->errorBox()->text()));
    QCOMPARE(s->maskCountOfClass(s->currentClassId()).value(), 0);
    QCOMPARE(cv::countNonZero(s->mask()), 0);
  }


  // ---- issue 11 ----

  void listRoleBoxAndCanvasShowTheSameImage() {
    LabelSession* s = m_page->session();
    QVERIFY(s->setRole(2, project::Role::Validation).ok());
    activate();
    clickRow(0);
    QCOMPARE(s->currentIndex(), 0);
    // A click on the canvas margin (beside the image), then D twice.
    LabelCanvas* c = m_page->canvas();
    const QPointF topLeft = c->toWidgetPoint(QPointF(0, 0));
    const QPoint margin = topLeft.x() > 20 ? QPoint(int(topLeft.x()) / 2, c->height() / 2)
                                           : QPoint(c->width() / 2, int(topLeft.y()) / 2);
    QVERIFY(topLeft.x() > 20 || topLeft.y() > 20);
    c->setBrushRadius(1);
    QTest::mouseClick(c, Qt::LeftButton, {}, margin);
    QCOMPARE(cv::countNonZero(s->mask()), 0);
    key(Qt::Key_D);
    key(Qt::Key_D);
    QCOMPARE(s->currentIndex(), 2);
    QCOMPARE(m_page->strip()->currentRow(), 2);
    QCOMPARE(m_page->roleBox()->currentText(), QStringLiteral("validation"));
    QCOMPARE(m_page->canvas()->imageName(), QStringLiteral("img_2"));
    // The name is drawn on the canvas: white text on a dark box in the top-left corner.
    const QImage shot = grabLogical(m_page->canvas());
    int white = 0;
    for (int y = 6; y < 30; ++y)
      for (int x = 6; x < 60; ++x)
        if (qGray(shot.pixel(x, y)) > 200) ++white;
    QVERIFY2(white > 15, qPrintable(QString::number(white)));
    // Clicking img_0 now goes to img_0, and the next stroke lands there.
    clickRow(0);
    QCOMPARE(s->currentIndex(), 0);
    QCOMPARE(m_page->roleBox()->currentText(), QStringLiteral("train"));
    const project::Id img0 = s->currentImageId();
    stroke({{20, 20}, {30, 20}});
    QVERIFY(m_page->saveNow().ok());
    QCOMPARE(storedRevisions(m_path, img0, s->currentClassId()), 1);
    QCOMPARE(storedRevisions(m_path, s->images()[2].info.id, s->currentClassId()), 0);
  }

  void shortcutsWorkWhereverTheFocusIs() {
    // The host's layout: a mode bar and a stack with another page before the labeler.
    QWidget window;
    auto* layout = new QHBoxLayout(&window);
    auto* modes = new QListWidget(&window);
    modes->addItems({QStringLiteral("Evolution"), QStringLiteral("Labeler")});
    auto* stack = new QStackedWidget(&window);
    auto* other = new QLineEdit(stack);
    stack->addWidget(other);
    stack->addWidget(m_page);
    GiveBack giveBack{m_page};
    layout->addWidget(modes);
    layout->addWidget(stack, 1);
    window.resize(1200, 700);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    window.activateWindow();
    QVERIFY(QTest::qWaitForWindowActive(&window));
    other->setFocus();
    QTest::mouseClick(modes->viewport(), Qt::LeftButton, {}, modes->visualItemRect(modes->item(1)).center());
    stack->setCurrentIndex(1);
    clickRow(1);
    QCOMPARE(m_page->session()->currentIndex(), 1);
    key(Qt::Key_G);
    QCOMPARE(m_page->canvas()->tool(), Tool::FloodFill);
    key(Qt::Key_F1);
    QVERIFY(m_page->canvas()->helpVisible());
    key(Qt::Key_F1);
    key(Qt::Key_B);
    stroke({{20, 20}, {40, 20}});
    QVERIFY(cv::countNonZero(m_page->session()->mask()) > 0);
    modes->setFocus();
    key(Qt::Key_Z, Qt::ControlModifier);
    QCOMPARE(cv::countNonZero(m_page->session()->mask()), 0);
    // A hidden page's shortcuts do nothing.
    stack->setCurrentIndex(0);
    key(Qt::Key_E);
    QCOMPARE(m_page->canvas()->tool(), Tool::Brush);
  }

  void textFieldsKeepTheirKeysAndReturnAddsTheClass() {
    LabelSession* s = m_page->session();
    activate();
    stroke({{20, 20}, {40, 20}});
    QLineEdit* edit = m_page->newClassEdit();
    edit->setFocus();
    QTest::keyClicks(edit, QStringLiteral("cup"));
    QCOMPARE(edit->text(), QStringLiteral("cup"));
    QCOMPARE(m_page->canvas()->tool(), Tool::Brush);  // C (GrabCut) and P (polygon) were typed
    const int painted = cv::countNonZero(s->mask());
    QVERIFY(painted > 0);
    QTest::keyClick(edit, Qt::Key_Z, Qt::ControlModifier);  // the field's own undo, not the mask's
    QCOMPARE(cv::countNonZero(s->mask()), painted);
    QCOMPARE(m_page->undoGroup()->activeStack()->count(), 1);
    edit->setText(QStringLiteral("cup"));
    QTest::keyClick(edit, Qt::Key_Return);
    QCOMPARE(s->classes().size(), std::size_t(2));
    QCOMPARE(s->currentClass()->name, std::string("cup"));
    QVERIFY(edit->text().isEmpty());
  }

  void floodFillStaysOnTheClickedColourAndPreviews() {
    LabelSession* s = m_page->session();
    QCOMPARE(m_page->toleranceBox()->value(), kDefaultFloodTolerance);
    activate();
    key(Qt::Key_G);
    QCOMPARE(m_page->canvas()->tool(), Tool::FloodFill);
    LabelCanvas* c = m_page->canvas();
    // Hovering shows the region before any click; the mask is untouched.
    hover(at(60, 45));
    QCOMPARE(c->floodPreviewPixels(), 53 * 40);
    QCOMPARE(cv::countNonZero(s->mask()), 0);
    // On the noisy background (values 10..40) the default fill stays small; the region is
    // lightened on screen before any click.
    const int darkBefore = qGray(grabLogical(c).pixel(at(10, 100)));
    hover(at(10, 100));
    QVERIFY(c->floodPreviewPixels() > 0);
    const int lit = qGray(grabLogical(c).pixel(at(10, 100)));
    QVERIFY2(lit > darkBefore + 60, qPrintable(QStringLiteral("%1 -> %2").arg(darkBefore).arg(lit)));
    QVERIFY2(c->floodPreviewPixels() < 160 * 120 / 10, qPrintable(QString::number(c->floodPreviewPixels())));
    QTest::mouseClick(c, Qt::LeftButton, {}, at(10, 100));
    QVERIFY(cv::countNonZero(s->mask()) < 160 * 120 / 10);
    QCOMPARE(cv::countNonZero(s->mask()(cv::Rect(40, 30, 53, 40))), 0);
    m_page->undoGroup()->undo();
    QTest::mouseClick(c, Qt::LeftButton, {}, at(60, 45));
    QCOMPARE(cv::countNonZero(s->mask()), 53 * 40);
  }

  void restoreIsUndoable() {
    LabelSession* s = m_page->session();
    const project::Id img = s->currentImageId();
    const project::Id cls = s->currentClassId();
    stroke({{30, 30}, {40, 40}});
    QVERIFY(m_page->saveNow().ok());
    const cv::Mat first = s->mask().clone();
    stroke({{100, 80}, {120, 90}});
    QVERIFY(m_page->saveNow().ok());
    const cv::Mat second = s->mask().clone();
    QCOMPARE(m_page->undoGroup()->activeStack()->count(), 2);
    m_page->revisionList()->setCurrentRow(1);  // rev 1 (newest first)
    QPushButton* restore = nullptr;
    for (QPushButton* b : m_page->findChildren<QPushButton*>())
      if (b->text() == QStringLiteral("Restore selected revision")) restore = b;
    QVERIFY(restore);
    QTest::mouseClick(restore, Qt::LeftButton);
    QVERIFY(equal(s->mask(), first));
    QCOMPARE(storedRevisions(m_path, img, cls), 3);
    QCOMPARE(m_page->undoGroup()->activeStack()->count(), 3);
    activate();
    key(Qt::Key_Z, Qt::ControlModifier);
    QVERIFY(equal(s->mask(), second));  // the step before the restore is still there
    QVERIFY(m_page->saveNow().ok());
    QCOMPARE(storedRevisions(m_path, img, cls), 4);
    QVERIFY(equal(storedMask(m_path, img, cls), second));
    key(Qt::Key_Z, Qt::ControlModifier | Qt::ShiftModifier);
    QVERIFY(equal(s->mask(), first));
  }

  void undoRedoWithoutANetChangeWritesNoRevision() {
    LabelSession* s = m_page->session();
    const project::Id img = s->currentImageId();
    const project::Id cls = s->currentClassId();
    s->setAutosaveDelay(100);
    activate();
    stroke({{30, 30}, {60, 40}});
    QTRY_COMPARE_WITH_TIMEOUT(storedRevisions(m_path, img, cls), 1, 2000);
    for (int i = 0; i < 4; ++i) {
      key(Qt::Key_Z, Qt::ControlModifier);
      key(Qt::Key_Y, Qt::ControlModifier);
    }
    QTest::qWait(300);  // past the autosave delay
    QVERIFY(m_page->saveNow().ok());
    QCOMPARE(storedRevisions(m_path, img, cls), 1);
    key(Qt::Key_Z, Qt::ControlModifier);
    QTRY_COMPARE_WITH_TIMEOUT(storedRevisions(m_path, img, cls), 2, 2000);
  }

  void toolbarKeepsItsPlaceAndMarksTheTool() {
    QWidget window;
    auto* layout = new QHBoxLayout(&window);
    layout->setContentsMargins(120, 0, 0, 0);  // the host's mode bar
    layout->addWidget(m_page);
    GiveBack giveBack{m_page};
    window.resize(1280, 800);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QToolBar* bar = m_page->toolBar();
    QWidget* help = bar->widgetForAction(m_page->helpAction());
    QVERIFY(help && help->isVisible());  // not in the overflow menu
    QVERIFY(help->geometry().right() < bar->width());
    const QRect slider = m_page->opacitySlider()->geometry();
    QCOMPARE(slider.width(), 90);
    QVERIFY(m_page->toolAction(Tool::Brush)->toolTip().contains(QStringLiteral("(B)")));
    QVERIFY(m_page->toolAction(Tool::FloodFill)->toolTip().contains(QStringLiteral("(G)")));
    stroke({{20, 20}, {40, 20}});
    m_page->toolAction(Tool::Eraser)->trigger();
    stroke({{20, 20}, {30, 20}});
    QApplication::processEvents();
    QCOMPARE(m_page->opacitySlider()->geometry(), slider);
    QVERIFY(help->isVisible());
    // The active tool's button is filled; another one is not.
    QWidget* eraser = bar->widgetForAction(m_page->toolAction(Tool::Eraser));
    QWidget* brush = bar->widgetForAction(m_page->toolAction(Tool::Brush));
    const QImage on = grabLogical(eraser);
    const QImage off = grabLogical(brush);
    const QColor onCorner = on.pixelColor(3, on.height() / 2);
    const QColor offCorner = off.pixelColor(3, off.height() / 2);
    QVERIFY2(onCorner.blue() > onCorner.red() + 40, qPrintable(onCorner.name()));
    QVERIFY2(!(offCorner.blue() > offCorner.red() + 40), qPrintable(offCorner.name()));
    // Brush and eraser have different cursors.
    const QImage eraserCursor = m_page->canvas()->cursor().pixmap().toImage();
    m_page->toolAction(Tool::Brush)->trigger();
    const QImage brushCursor = m_page->canvas()->cursor().pixmap().toImage();
    QVERIFY(!eraserCursor.isNull() && !brushCursor.isNull());
    QVERIFY(eraserCursor != brushCursor);
  }

  void filterAndNextUnlabelled() {
    LabelSession* s = m_page->session();
    activate();
    stroke({{20, 20}, {30, 20}});  // img_0 labelled
    QVERIFY(m_page->saveNow().ok());
    key(Qt::Key_D);
    QCOMPARE(s->currentIndex(), 1);
    m_page->filterStateBox()->setCurrentIndex(1);  // labelled only: img_0 and the image shown
    QVERIFY(!m_page->strip()->isRowHidden(0));
    QVERIFY(!m_page->strip()->isRowHidden(1));
    QVERIFY(m_page->strip()->isRowHidden(2));
    m_page->filterStateBox()->setCurrentIndex(2);  // unlabelled
    QVERIFY(m_page->strip()->isRowHidden(0));
    QVERIFY(!m_page->strip()->isRowHidden(2));
    m_page->filterStateBox()->setCurrentIndex(0);
    QTest::keyClicks(m_page->filterNameEdit(), QStringLiteral("img_2"));
    QVERIFY(m_page->strip()->isRowHidden(0));
    QVERIFY(!m_page->strip()->isRowHidden(2));
    m_page->filterNameEdit()->clear();
    m_page->filterRoleBox()->setCurrentIndex(2);  // validation: none but the one shown
    QVERIFY(m_page->strip()->isRowHidden(0));
    QVERIFY(m_page->strip()->isRowHidden(2));
    m_page->filterRoleBox()->setCurrentIndex(0);
    // N: the next image without a mask, wrapping past img_0 (labelled).
    m_page->canvas()->setFocus();
    key(Qt::Key_N);
    QCOMPARE(s->currentIndex(), 2);
    QCOMPARE(m_page->strip()->currentRow(), 2);
    key(Qt::Key_N);
    QCOMPARE(s->currentIndex(), 1);
  }

  void allClassesShownInDistinctColours() {
    LabelSession* s = m_page->session();
    m_page->opacitySlider()->setValue(100);
    QVERIFY(m_page->addClassFromUi(QStringLiteral("cup")).ok());
    QVERIFY(m_page->addClassFromUi(QStringLiteral("ball")).ok());
    std::vector<int> hues;
    for (const auto& c : s->classes()) hues.push_back(QColor(QString::fromStdString(c.color)).hsvHue());
    QCOMPARE(hues.size(), std::size_t(3));
    for (std::size_t i = 0; i < hues.size(); ++i) {
      for (std::size_t j = i + 1; j < hues.size(); ++j) {
        const int d = std::min(std::abs(hues[i] - hues[j]), 360 - std::abs(hues[i] - hues[j]));
        QVERIFY2(d >= 60, qPrintable(QStringLiteral("%1 %2").arg(hues[i]).arg(hues[j])));
      }
      for (int highlight : {190, 60, 215}) {  // prediction, polygon, selection
        const int d = std::min(std::abs(hues[i] - highlight), 360 - std::abs(hues[i] - highlight));
        QVERIFY2(i == 0 || d >= 25, qPrintable(QStringLiteral("%1 near %2").arg(hues[i]).arg(highlight)));
      }  // the first class is the project's own red
    }
    // Paint "ball" at the left, then switch to "hand" and paint at the right.
    m_page->canvas()->setBrushRadius(8);
    stroke({{15, 100}, {35, 100}});
    QVERIFY(m_page->saveNow().ok());
    const QColor ball(QString::fromStdString(s->currentClass()->color));
    QVERIFY(s->selectClass(s->classes()[0].id).ok());
    stroke({{120, 100}, {140, 100}});
    QApplication::processEvents();
    const QImage shot = grabLogical(m_page->canvas());
    const QColor left = shot.pixelColor(at(25, 100));
    const QColor right = shot.pixelColor(at(130, 100));
    QVERIFY2(std::abs(left.hsvHue() - ball.hsvHue()) < 20, qPrintable(left.name() + " " + ball.name()));
    QVERIFY2(right.red() > 200 && right.green() < 80, qPrintable(right.name()));
    // Hidden on request.
    for (QCheckBox* box : m_page->findChildren<QCheckBox*>()) box->setChecked(false);
    const QColor hidden = grabLogical(m_page->canvas()).pixelColor(at(25, 100));
    QVERIFY(hidden != left);
  }

  void statusLineShowsZoomCoordinatesAndValue() {
    activate();
    hover(at(60, 45));
    const QString text = m_page->statusLine()->text();
    QVERIFY2(text.contains(QStringLiteral("x 60, y 45")), qPrintable(text));
    QVERIFY2(text.contains(QStringLiteral("RGB 240 230 220")), qPrintable(text));
    QVERIFY2(text.contains(QStringLiteral("mask 0")), qPrintable(text));
    QVERIFY2(text.contains(QStringLiteral("zoom %1%").arg(std::lround(m_page->canvas()->zoom() * 100))),
             qPrintable(text));
    // Painting under the cursor, and undoing it, change the value it shows without another move.
    m_page->canvas()->setBrushRadius(4);
    stroke({{40, 45}, {60, 45}});  // the last move reaches (60, 45) before it is painted
    QVERIFY2(m_page->statusLine()->text().contains(QStringLiteral("x 60, y 45")), qPrintable(m_page->statusLine()->text()));
    QVERIFY2(m_page->statusLine()->text().contains(QStringLiteral("mask 255")), qPrintable(m_page->statusLine()->text()));
    key(Qt::Key_Z, Qt::ControlModifier);
    QVERIFY2(m_page->statusLine()->text().contains(QStringLiteral("mask 0")), qPrintable(m_page->statusLine()->text()));
  }

  void panelsCollapseAndTheCanvasKeepsRoom() {
    QWidget window;
    auto* layout = new QHBoxLayout(&window);
    layout->setContentsMargins(120, 0, 0, 0);
    layout->addWidget(m_page);
    GiveBack giveBack{m_page};
    window.resize(1024, 700);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QApplication::processEvents();
    const int width = m_page->canvas()->width();
    QVERIFY2(width >= 450, qPrintable(QString::number(width)));
    QTest::mouseClick(m_page->imagesPanelButton(), Qt::LeftButton);
    QTest::mouseClick(m_page->classesPanelButton(), Qt::LeftButton);
    QApplication::processEvents();
    QVERIFY2(m_page->canvas()->width() > width + 250, qPrintable(QString::number(m_page->canvas()->width())));
    QVERIFY(!m_page->strip()->isVisible());
    QTest::mouseClick(m_page->imagesPanelButton(), Qt::LeftButton);
    QApplication::processEvents();
    QVERIFY(m_page->strip()->isVisible());
  }

  void hostImportIsShownWithoutReopening() {
    LabelSession* s = m_page->session();
    const project::Id img0 = s->currentImageId();
    stroke({{20, 20}, {30, 20}});  // pending, not yet saved
    {
      auto p = project::Project::open(m_path);
      QVERIFY(p);
      cv::Mat img(120, 160, CV_8UC3, cv::Scalar(90, 100, 110));
      QVERIFY((*p)->addImage("added", img));
    }
    emit m_host->projectContentChanged();
    QCOMPARE(s->images().size(), std::size_t(4));
    QCOMPARE(m_page->strip()->count(), 4);
    QVERIFY(m_page->strip()->item(3)->text().startsWith(QStringLiteral("added")));
    QCOMPARE(s->currentImageId(), img0);  // still on the image being edited, edit saved
    QCOMPARE(storedRevisions(m_path, img0, s->currentClassId()), 1);
    QCOMPARE(m_page->strip()->currentRow(), 0);
  }

  void badProjectShowsAnError() {
    QVERIFY(!m_page->openProject(m_dir.filePath(QStringLiteral("nope.handeye"))).ok());
    QTRY_VERIFY(m_page->errorBox()->isVisible());
    QVERIFY(!m_page->errorBox()->text().isEmpty());
    QVERIFY(!QFile::exists(m_dir.filePath(QStringLiteral("nope.handeye"))));
  }
};

QTEST_MAIN(TestLabelerPage)
#include "test_labeler_page.moc"
