// The Mesh page on a real project: the list shows the stored meshes, selecting one renders it with
// VTK (pixels checked), dragging rotates, the wheel zooms, a click picks, and "Fuse all" stores
// new meshes (rows checked); "Import recordings..." stores recording folders all or nothing.

#include "meshlogic.h"
#include "meshpage.h"
#include "meshview.h"

#include <handeye/mesh/recording.h>
#include <handeye/mesh/simulator.h>
#include <handeye/project/project.h>

#include <QCheckBox>
#include <QComboBox>
#include <QFile>
#include <QLabel>
#include <QListWidget>
#include <QPushButton>
#include <QTemporaryDir>
#include <QTest>
#include <QWheelEvent>

using namespace handeye;
using namespace handeye::meshplugin;

namespace {

class TestHost : public api::HostContext {
 public:
  QString path;
  QStringList statuses;
  api::JobRunner runner;
  QString projectPath() const override { return path; }
  api::JobRunner* jobs() override { return &runner; }
  void log(const QString&) override {}
  void showStatus(const QString& message) override { statuses << message; }
};

int meshRows(const QString& path) {
  auto p = project::Project::open(path.toStdString(), true);
  auto m = (*p)->meshStore().meshes();
  return m ? int(m->size()) : -1;
}

int recordingRows(const QString& path) {
  auto p = project::Project::open(path.toStdString(), true);
  auto r = (*p)->meshStore().recordings();
  return r ? int(r->size()) : -1;
}

int differentPixels(const QImage& a, const QImage& b) {
  if (a.size() != b.size()) return a.width() * a.height();
  int n = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) {
      const QColor c = a.pixelColor(x, y), d = b.pixelColor(x, y);
      if (std::abs(c.red() - d.red()) + std::abs(c.green() - d.green()) + std::abs(c.blue() - d.blue()) > 40) ++n;
    }
  return n;
}

int darkPixels(const QImage& a) {
  int n = 0;
  for (int y = 0; y < a.height(); ++y)
    for (int x = 0; x < a.width(); ++x) n += qGray(a.pixel(x, y)) < 140;
  return n;
}

}  // namespace

class TestMeshPage : public QObject {
  Q_OBJECT
  QTemporaryDir m_dir;
  TestHost m_host;

 private slots:
  void initTestCase() {
    qunsetenv("DISPLAY");  // VTK must find its own display (Xvfb)
    QVERIFY(m_dir.isValid());
    m_host.path = m_dir.filePath("page.handeye");
    auto p = project::Project::create(m_host.path.toStdString());
    QVERIFY(p.ok());
    for (const char* object : {"spam", "bowl"}) {
      mesh::SimParams sp;
      sp.object = object;
      sp.width = 88, sp.height = 72;
      sp.groundTruthPoints = 800;
      auto rec = mesh::simulate(sp, std::string(object) + "-01");
      QVERIFY(rec.ok());
      auto id = storeRecording(**p, *rec, "simulated");
      QVERIFY2(id.ok(), id.message().c_str());
      auto f = fuseRecording(**p, *id, mesh::Method::Hull);
      QVERIFY2(f.ok(), f.message().c_str());
    }
  }

  void showsRotatesZoomsPicksAndFuses() {
    MeshPage page(&m_host);
    page.resize(1100, 700);
    page.show();
    QVERIFY(QTest::qWaitForWindowExposed(&page));
    QCOMPARE(page.meshList()->count(), 2);
    QVERIFY(page.selectMesh(1));
    MeshView* view = page.view();
    QTRY_VERIFY(!view->picture().isNull());
    const QImage first = view->picture();
    QCOMPARE(first.size(), view->size());
    QVERIFY2(darkPixels(first) > 300, "the mesh and points are drawn");
    QVERIFY(page.info()->text().contains("e_mean"));

    // Drag to rotate.
    const QPoint c = view->rect().center();
    QTest::mousePress(view, Qt::LeftButton, {}, c);
    QTest::mouseMove(view, c + QPoint(40, 0));
    QTest::mouseMove(view, c + QPoint(120, 20));
    QTest::mouseRelease(view, Qt::LeftButton, {}, c + QPoint(120, 20));
    QVERIFY(view->state().azimuthDeg < 35 - 30);
    const QImage turned = view->picture();
    QVERIFY(differentPixels(first, turned) > 1000);

    // Wheel to zoom in: the object covers more pixels.
    QWheelEvent wheel(QPointF(c), view->mapToGlobal(QPointF(c)), QPoint(), QPoint(0, 3 * 120), Qt::NoButton,
                      Qt::NoModifier, Qt::NoScrollPhase, false);
    QApplication::sendEvent(view, &wheel);
    QVERIFY(view->state().zoom > 1.4);
    QVERIFY(darkPixels(view->picture()) > darkPixels(turned));

    // Click (no drag) picks: some point of the view hits the scene.
    bool hit = false;
    for (int dx = -200; dx <= 200 && !hit; dx += 20) {
      QTest::mouseClick(view, Qt::LeftButton, {}, c + QPoint(dx, 0));
      hit = !page.pickLabel()->text().contains("nothing") && page.pickLabel()->text().startsWith("Picked:");
    }
    QVERIFY2(hit, qPrintable(page.pickLabel()->text()));
    QVERIFY(page.pickLabel()->text().contains(" mm"));

    // Camera poses on: the picture changes.
    const QImage before = view->picture();
    page.findChild<QCheckBox*>()->setChecked(true);
    QVERIFY(differentPixels(before, view->picture()) > 200);

    // Fuse all with the paper heuristic: two more stored meshes, listed.
    page.methodBox()->setCurrentIndex(0);
    QTest::mouseClick(page.fuseButton(), Qt::LeftButton);
    QCOMPARE(meshRows(m_host.path), 4);
    QCOMPARE(page.meshList()->count(), 4);
    QVERIFY(page.meshList()->item(0)->text().contains("paper"));
    QVERIFY(!m_host.statuses.isEmpty());
    QVERIFY(m_host.statuses.last().contains("fused 2 of 2"));

    // An evaluated mesh shows its stored e_mean in the list; the others show none.
    double eMean = 0;
    {
      auto p = project::Project::open(m_host.path.toStdString());
      QVERIFY(p.ok());
      auto ev = evaluateMesh(**p, 1);
      QVERIFY2(ev.ok(), ev.message().c_str());
      eMean = ev->error.eMean;
    }
    page.reload();
    int evaluated = 0;
    for (int i = 0; i < page.meshList()->count(); ++i) {
      const QListWidgetItem* item = page.meshList()->item(i);
      if (item->data(Qt::UserRole).toLongLong() == 1) {
        QVERIFY2(item->text().contains(QStringLiteral("hull  e_mean %1 mm  (").arg(eMean, 0, 'f', 1)), qPrintable(item->text()));
        QCOMPARE(item->toolTip(), item->text());
        ++evaluated;
      } else {
        QVERIFY2(!item->text().contains("e_mean"), qPrintable(item->text()));
      }
    }
    QCOMPARE(evaluated, 1);
  }

  // "Import recordings...": a folder of recording folders is stored in one go, a folder with a
  // broken recording stores nothing and says which, and the imported recordings fuse.
  void importsRecordingFoldersAllOrNothing() {
    MeshPage page(&m_host);
    page.show();
    QVERIFY(page.importButton()->isEnabled());
    const QString good = m_dir.filePath("recs"), broken = m_dir.filePath("broken");
    for (const char* object : {"bowl", "spam"}) {
      mesh::SimParams sp;
      sp.object = object;
      sp.width = 88, sp.height = 72;
      sp.groundTruthPoints = 400;
      auto rec = mesh::simulate(sp, "sim");
      QVERIFY(rec.ok());
      const std::string name = std::string(object) + "-imported";
      QVERIFY(mesh::writeRecording(*rec, (good + "/" + QString::fromStdString(name)).toStdString()).ok());
      QVERIFY(mesh::writeRecording(*rec, (broken + "/" + QString::fromStdString(name)).toStdString()).ok());
    }
    {  // the second recording of `broken` has a views.csv that is not one
      QFile f(broken + "/spam-imported/views.csv");
      QVERIFY(f.open(QIODevice::WriteOnly | QIODevice::Truncate));
      f.write("this is not a views table\n1,2\n");
    }
    const int before = recordingRows(m_host.path);
    QVERIFY(!page.importFrom(broken));
    QVERIFY2(page.info()->text().startsWith("Nothing imported:"), qPrintable(page.info()->text()));
    QVERIFY2(page.info()->text().contains("spam-imported"), qPrintable(page.info()->text()));
    QCOMPARE(recordingRows(m_host.path), before);
    QVERIFY(!page.importFrom(m_dir.filePath("missing")));
    QVERIFY(page.info()->text().contains("does not exist"));
    QCOMPARE(recordingRows(m_host.path), before);

    QVERIFY(page.importFrom(good));
    QCOMPARE(recordingRows(m_host.path), before + 2);
    QVERIFY2(page.info()->text().startsWith("imported 2 recordings: bowl-imported, spam-imported"),
             qPrintable(page.info()->text()));
    const int meshesBefore = meshRows(m_host.path);
    QTest::mouseClick(page.fuseButton(), Qt::LeftButton);
    QCOMPARE(meshRows(m_host.path), meshesBefore + before + 2);
    QVERIFY(m_host.statuses.last().contains(QStringLiteral("fused %1 of %1").arg(before + 2)));
  }
};

QTEST_MAIN(TestMeshPage)
#include "test_mesh_page.moc"
