// The main window offscreen: modes and pages, project open / refuse, title, jobs in the status
// bar, and `handeye screenshot` writing a real picture.
#include "testutil.h"

#include "hostcontextimpl.h"
#include "mainwindow.h"
#include "pluginmanager.h"

#include <handeye/api/hostcontext.h>
#include <handeye/project/project.h>
#include <handeye/testsupport/grab.h>

#include <QApplication>
#include <QDir>
#include <QFile>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QImage>
#include <QMimeData>
#include <QKeySequence>
#include <QMenu>
#include <QMenuBar>
#include <QLabel>
#include <QListWidget>
#include <QProgressBar>
#include <QPushButton>
#include <QStandardPaths>
#include <QStatusBar>
#include <QSignalSpy>
#include <QToolButton>
#include <QTableWidget>
#include <QDialog>
#include <QTest>

#include <atomic>
#include <cstdlib>
#include <memory>
#include <thread>

using handeye::app::HostContextImpl;
using handeye::app::MainWindow;
using handeye::app::PluginManager;
using handeye::test::Run;
using handeye::test::runHandeye;

namespace {

/// Variance of the grey values of an image (0 for a uniform picture).
double greyVariance(const QImage& image) {
  const QImage g = image.convertToFormat(QImage::Format_Grayscale8);
  double sum = 0, sum2 = 0;
  const double n = double(g.width()) * g.height();
  for (int y = 0; y < g.height(); ++y) {
    const uchar* row = g.constScanLine(y);
    for (int x = 0; x < g.width(); ++x) {
      sum += row[x];
      sum2 += double(row[x]) * row[x];
    }
  }
  const double mean = sum / n;
  return sum2 / n - mean * mean;
}

}  // namespace

class GuiTest : public QObject {
  Q_OBJECT
 private:
  QTemporaryDir m_tmp;
  HostContextImpl* m_host = nullptr;
  PluginManager* m_plugins = nullptr;

  /// A shown and active main window with no project open (the host is shared by the tests);
  /// nullptr when the window system does not show or activate it.
  std::unique_ptr<MainWindow> activeWindowWithoutProject() {
    m_host->setProjectPath(QString());
    auto window = std::make_unique<MainWindow>(*m_plugins, *m_host);
    window->setRememberRecent(false);
    window->show();
    if (!QTest::qWaitForWindowExposed(window.get())) return nullptr;
    window->activateWindow();
    if (!QTest::qWaitForWindowActive(window.get())) return nullptr;
    return window;
  }

 private slots:
  void initTestCase() {
    QStandardPaths::setTestModeEnabled(true);
    QVERIFY(m_tmp.isValid());
    m_host = new HostContextImpl(this);
    m_host->setEchoToStderr(false);
    m_plugins = new PluginManager;
    m_plugins->loadFrom({HANDEYE_PLUGIN_OUTPUT_DIR, HANDEYE_TEST_PLUGIN_DIR}, m_host);
    QVERIFY(m_plugins->find("testpage"));
  }
  void cleanupTestCase() { delete m_plugins; }

  void windowShowsPluginPages() {
    MainWindow window(*m_plugins, *m_host);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    QCOMPARE(window.pageIds().first(), QString("welcome"));
    QVERIFY(window.pageIds().contains("testpage"));
    QCOMPARE(window.currentPageId(), QString("welcome"));
    QVERIFY(window.windowTitle().startsWith(QString::fromUtf8("handeye \u2014 no project")));
    QVERIFY(!window.showPage("nosuch"));
    QVERIFY(window.showPage("testpage"));
    QCOMPARE(window.currentPageId(), QString("testpage"));
    QWidget* page = window.page("testpage");
    QVERIFY(page);
    QCOMPARE(page->objectName(), QString("testpagePage"));
    QVERIFY(page->isVisible());
    QCOMPARE(window.page("testpage"), page);  // created once
    const QImage shot = page->grab().toImage();
    QVERIFY(greyVariance(shot) > 10.0);
  }

  // The mode bar shows its current page as one block of the selection colour: no focus frame
  // drawn inside it when the bar has the keyboard focus (the right quarter of the item, where
  // no title text reaches, is the selection colour alone).
  void modeBarShowsTheCurrentPageAsOneBlock() {
    MainWindow window(*m_plugins, *m_host);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    auto* bar = window.findChild<QListWidget*>("modeBar");
    QVERIFY(bar);
    QVERIFY(window.showPage("testpage"));
    bar->setFocus();
    QTRY_VERIFY(bar->hasFocus());
    QListWidgetItem* item = bar->currentItem();
    QVERIFY(item);
    QVERIFY(item->isSelected());
    const QRect r = bar->visualItemRect(item);
    const QImage shot = handeye::testsupport::grabLogical(bar->viewport());
    const QColor selection(0x4a, 0x6f, 0xa5);
    int other = 0, total = 0;
    for (int y = r.top() + 2; y <= r.bottom() - 2; ++y)
      for (int x = r.left() + r.width() * 3 / 4; x <= r.right() - 2; ++x, ++total) {
        const QColor c = shot.pixelColor(x, y);
        if (std::abs(c.red() - selection.red()) + std::abs(c.green() - selection.green()) +
                std::abs(c.blue() - selection.blue()) > 12)
          ++other;
      }
    QVERIFY(total > 100);
    QCOMPARE(other, 0);
  }

  // Ctrl+1 ... Ctrl+9 show the pages in mode-bar order (the View menu lists them), wherever the
  // keyboard focus is; the mode bar's items name their keys.
  void ctrlDigitShowsThePages() {
    auto shown = activeWindowWithoutProject();
    QVERIFY(shown);
    MainWindow& window = *shown;
    const int row = int(window.pageIds().indexOf("testpage"));
    QVERIFY(row > 0);
    if (row >= 9) QSKIP("the test page is beyond Ctrl+9");
    auto* bar = window.findChild<QListWidget*>("modeBar");
    QVERIFY(bar);
    QCOMPARE(bar->item(row)->toolTip(), QKeySequence(Qt::CTRL | Qt::Key(Qt::Key_1 + row)).toString(QKeySequence::NativeText));
    QWidget* focus = QApplication::focusWidget() ? QApplication::focusWidget() : &window;
    QTest::keyClick(focus, Qt::Key(Qt::Key_1 + row), Qt::ControlModifier);
    QCOMPARE(window.currentPageId(), QString("testpage"));
    QCOMPARE(bar->currentRow(), row);
    QVERIFY(window.page("testpage")->isVisible());
    focus = QApplication::focusWidget() ? QApplication::focusWidget() : &window;
    QTest::keyClick(focus, Qt::Key_1, Qt::ControlModifier);
    QCOMPARE(window.currentPageId(), QString("welcome"));
    QStringList viewMenu;
    for (QAction* a : window.menuBar()->actions())
      if (a->text() == "&View")
        for (QAction* page : a->menu()->actions()) viewMenu << page->text();
    QCOMPARE(viewMenu.size(), window.pageIds().size());
    QCOMPARE(viewMenu.value(row), bar->item(row)->text());
  }

  void pluginsDialogListsLoadedAndFailed() {
    MainWindow window(*m_plugins, *m_host);
    std::unique_ptr<QDialog> dialog(window.createPluginsDialog());
    auto* table = dialog->findChild<QTableWidget*>("pluginTable");
    QVERIFY(table);
    QCOMPARE(table->rowCount(), int(m_plugins->loaded().size() + m_plugins->failed().size()));
    QStringList statuses;
    for (int r = 0; r < table->rowCount(); ++r) statuses << table->item(r, 2)->text();
    QVERIFY(statuses.contains("loaded"));
    QVERIFY2(statuses.contains("failed: built against plugin API 2, this host provides 1"), qPrintable(statuses.join('|')));
    QVERIFY(statuses.contains("failed: initialize threw: test plugin exploded on purpose"));
  }

  void openProjectUpdatesTitleAndPages() {
    const QString file = m_tmp.filePath("gui.handeye");
    {
      auto created = handeye::project::Project::create(file.toStdString());
      QVERIFY2(created.ok(), created.message().c_str());
    }
    MainWindow window(*m_plugins, *m_host);
    window.show();
    QVERIFY(window.showPage("testpage"));
    auto* label = window.page("testpage")->findChild<QLabel*>("projectLabel");
    QVERIFY(label);
    QString error;
    QVERIFY2(window.openProject(file, &error), qPrintable(error));
    QVERIFY(window.windowTitle().contains("gui.handeye"));
    QVERIFY(label->text().contains("gui.handeye"));
    QCOMPARE(m_host->projectPath(), QFileInfo(file).absoluteFilePath());
    QCOMPARE(window.recentProjects().value(0), QFileInfo(file).absoluteFilePath());
    window.setWindowModified(true);
    QVERIFY(window.isWindowModified());

    // A file that is not a project is refused and the open project stays.
    const QString bad = m_tmp.filePath("bad.handeye");
    QVERIFY(handeye::test::writeBytes(bad, "not sqlite"));
    QVERIFY(!window.openProject(bad, &error));
    QVERIFY2(error.contains("bad.handeye"), qPrintable(error));
    QVERIFY(window.windowTitle().contains("gui.handeye"));
    QCOMPARE(handeye::test::fileBytes(bad), QByteArray("not sqlite"));

    // New project through the same path the dialog uses; an existing file is refused.
    QVERIFY(!window.createProject(file, &error));
    QVERIFY(window.createProject(m_tmp.filePath("second.handeye"), &error));
    QVERIFY(window.windowTitle().contains("second.handeye"));

    // A recent project deleted since is marked on the welcome page and in File > Open Recent,
    // and cannot be chosen there; the others stay links.
    const QString gone = QFileInfo(m_tmp.filePath("second.handeye")).absoluteFilePath();
    QVERIFY(window.openProject(file, &error));
    QVERIFY(QFile::remove(gone));
    QFile::remove(gone + "-wal");
    QFile::remove(gone + "-shm");
    QVERIFY(window.showPage("testpage"));
    QVERIFY(window.showPage("welcome"));
    QLabel* recent = nullptr;
    for (QLabel* l : window.page("welcome")->findChildren<QLabel*>())
      if (l->text().startsWith("<h3>Recent projects</h3>")) recent = l;
    QVERIFY(recent);
    QVERIFY2(recent->text().contains(gone.toHtmlEscaped() + " (missing)"), qPrintable(recent->text()));
    QVERIFY(!recent->text().contains("href=\"" + gone.toHtmlEscaped() + "\""));
    QVERIFY(recent->text().contains("href=\"" + QFileInfo(file).absoluteFilePath().toHtmlEscaped() + "\""));
    QMenu* recentMenu = nullptr;
    for (QMenu* m : window.findChildren<QMenu*>())
      if (m->title() == "Open &Recent") recentMenu = m;
    QVERIFY(recentMenu);
    bool sawGone = false;
    for (QAction* a : recentMenu->actions())
      if (a->text().startsWith(gone)) {
        sawGone = true;
        QCOMPARE(a->text(), gone + " (missing)");
        QVERIFY(!a->isEnabled());
      }
    QVERIFY(sawGone);
  }

  // The welcome page says what the open project holds, reads it again when it is shown, and
  // its buttons show the pages.
  void welcomePageSummarisesTheProject() {
    const QString file = m_tmp.filePath("summary.handeye");
    {
      auto created = handeye::project::Project::create(file.toStdString());
      QVERIFY2(created.ok(), created.message().c_str());
      auto& p = **created;
      QVERIFY(p.addImage("a", cv::Mat(16, 16, CV_8UC3, cv::Scalar(1, 2, 3))).ok());
      auto cls = p.addClass("hand");
      QVERIFY(cls.ok());
    }
    m_host->setProjectPath(QString());  // the host shared with the other tests: no project open
    MainWindow window(*m_plugins, *m_host);
    window.setRememberRecent(false);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    auto* summary = window.page("welcome")->findChild<QWidget*>("projectSummary");
    QVERIFY(summary);
    QVERIFY(!summary->isVisible());
    QString error;
    QVERIFY2(window.openProject(file, &error), qPrintable(error));
    QVERIFY(summary->isVisible());
    auto line = [&](const char* part) {
      auto* l = summary->findChild<QLabel*>(QStringLiteral("summary-%1").arg(part));
      return l ? l->text() : QStringLiteral("(no line)");
    };
    QVERIFY2(line("images").startsWith("1 image: 1 train, 0 validation, 0 unused; classes hand (0 images masked)"),
             qPrintable(line("images")));
    QVERIFY2(line("evolution").startsWith("0 runs, 0 exported artefacts"), qPrintable(line("evolution")));
    QCOMPARE(line("localization"), QString("no dataset yet"));
    QCOMPARE(line("mesh"), QString("0 recordings (0 views), 0 meshes"));

    // Another writer adds an image and a mask; going back to the welcome page shows them.
    {
      auto p = handeye::project::Project::open(file.toStdString());
      QVERIFY2(p.ok(), p.message().c_str());
      auto b = (*p)->addImage("b", cv::Mat(16, 16, CV_8UC3, cv::Scalar(9, 9, 9)), handeye::project::Role::Validation);
      QVERIFY(b.ok());
      auto classes = (*p)->classes();
      QVERIFY(classes.ok());
      QVERIFY((*p)->saveMask(*b, classes->at(0).id, cv::Mat(16, 16, CV_8UC1, cv::Scalar(255))).ok());
    }
    QVERIFY(window.showPage("testpage"));
    auto* bar = window.findChild<QListWidget*>("modeBar");
    QVERIFY(bar);
    QTest::mouseClick(bar->viewport(), Qt::LeftButton, {}, bar->visualItemRect(bar->item(0)).center());
    QCOMPARE(window.currentPageId(), QString("welcome"));
    QVERIFY2(line("images").startsWith("2 images: 1 train, 1 validation, 0 unused; classes hand (1 image masked)"),
             qPrintable(line("images")));

    // A line's button shows its page.
    auto* go = summary->findChild<QPushButton*>("goto-labeler");
    QVERIFY(go);
    QTRY_VERIFY(go->isVisible() && go->height() > 0);  // laid out, as a user sees it
    QTest::mouseClick(go, Qt::LeftButton);
    QCOMPARE(window.currentPageId(), QString("labeler"));
    QCOMPARE(bar->currentRow(), int(window.pageIds().indexOf("labeler")));
  }

  void importByDropAndMenu() {
    const QString file = m_tmp.filePath("import.handeye");
    {
      auto created = handeye::project::Project::create(file.toStdString());
      QVERIFY2(created.ok(), created.message().c_str());
    }
    // Three images in a folder, one loose image, a mask folder for two of them.
    QDir tmp(m_tmp.path());
    QVERIFY(tmp.mkpath("drop/images") && tmp.mkpath("drop/masks") && tmp.mkpath("drop/loose"));
    for (int i = 0; i < 4; ++i) {
      QImage img(64, 48, QImage::Format_RGB32);
      img.fill(QColor(40 * i, 200 - 30 * i, 90));
      for (int x = 0; x < 10 + i; ++x) img.setPixelColor(x, i, Qt::white);
      const QString dir = i < 3 ? "drop/images" : "drop/loose";
      QVERIFY(img.save(tmp.filePath(QStringLiteral("%1/img_%2.png").arg(dir).arg(i))));
    }
    for (int i = 0; i < 2; ++i) {
      QImage mask(64, 48, QImage::Format_Grayscale8);
      mask.fill(0);
      for (int y = 10; y < 20; ++y)
        for (int x = 5; x < 25 + i; ++x) mask.setPixel(x, y, 255);
      QVERIFY(mask.save(tmp.filePath(QStringLiteral("drop/masks/img_%1.png").arg(i))));
    }
    QVERIFY(handeye::test::writeBytes(tmp.filePath("drop/other.json"), "{\"hello\": 1}"));

    m_host->setProjectPath(QString());  // an earlier case left a project open
    MainWindow window(*m_plugins, *m_host);
    window.show();
    QVERIFY(QTest::qWaitForWindowExposed(&window));
    const auto drop = [&window](const QStringList& paths) {
      QMimeData mime;
      QList<QUrl> urls;
      for (const QString& p : paths) urls << QUrl::fromLocalFile(p);
      mime.setUrls(urls);
      const QPointF at(window.width() / 2.0, window.height() / 2.0);
      QDragEnterEvent enter(at.toPoint(), Qt::CopyAction, &mime, Qt::LeftButton, Qt::NoModifier);
      QApplication::sendEvent(&window, &enter);
      if (!enter.isAccepted()) return false;
      QDropEvent dropped(at, Qt::CopyAction, &mime, Qt::LeftButton, Qt::NoModifier);
      QApplication::sendEvent(&window, &dropped);
      return dropped.isAccepted();
    };
    QAction* importImages = nullptr;
    for (QAction* a : window.findChildren<QAction*>())
      if (a->text() == QStringLiteral("&Images (folder)...")) importImages = a;
    QVERIFY(importImages);
    QVERIFY(!importImages->isEnabled());
    // Without a project a drop says what to do and changes nothing.
    QVERIFY(drop({tmp.filePath("drop/images")}));
    QVERIFY2(window.statusBar()->currentMessage().contains("open or create a project first"),
             qPrintable(window.statusBar()->currentMessage()));
    QString error;
    QVERIFY2(window.openProject(file, &error), qPrintable(error));
    QVERIFY(importImages->isEnabled());

    QSignalSpy started(m_host->jobs(), &handeye::api::JobRunner::jobStarted);
    QSignalSpy changed(m_host, &handeye::api::HostContext::projectContentChanged);
    QVERIFY(drop({tmp.filePath("drop/images")}));
    QTRY_COMPARE(changed.size(), 1);
    QCOMPARE(started.size(), 1);
    QCOMPARE(started[0][0].value<handeye::api::Job*>() ? QString("job") : QString(), QString("job"));
    QVERIFY2(window.statusBar()->currentMessage().contains("imported 3 image(s)"),
             qPrintable(window.statusBar()->currentMessage()));
    const auto imageCount = [&file] {
      auto p = handeye::project::Project::open(file.toStdString(), true);
      return p ? int((*p)->images()->size()) : -1;
    };
    QCOMPARE(imageCount(), 3);
    // A loose image file.
    QVERIFY(drop({tmp.filePath("drop/loose/img_3.png")}));
    QTRY_COMPARE(changed.size(), 2);
    QCOMPARE(imageCount(), 4);
    // JSON that is neither COCO nor labelme: one clear line, nothing imported.
    QVERIFY(drop({tmp.filePath("drop/other.json")}));
    QVERIFY2(window.statusBar()->currentMessage().contains("neither COCO"), qPrintable(window.statusBar()->currentMessage()));
    QCOMPARE(changed.size(), 2);
    // Masks of class "hand" (created), as File > Import > Masks does after its dialogs.
    QVERIFY(window.startImport(MainWindow::ImportKind::Masks, tmp.filePath("drop/masks"), "hand"));
    QTRY_COMPARE(changed.size(), 3);
    QVERIFY2(window.statusBar()->currentMessage().contains("imported 2 mask(s)"),
             qPrintable(window.statusBar()->currentMessage()));
    auto p = handeye::project::Project::open(file.toStdString(), true);
    QVERIFY(p);
    auto hand = (*p)->classByName("hand");
    QVERIFY(hand && hand->has_value());
    QCOMPARE(int((*p)->latestMasks((*hand)->id)->size()), 2);
    // A bad mask folder (a mask of another size) fails with the importer's message.
    QImage wrong(10, 10, QImage::Format_Grayscale8);
    wrong.fill(255);
    QVERIFY(tmp.mkpath("drop/badmasks"));
    QVERIFY(wrong.save(tmp.filePath("drop/badmasks/img_2.png")));
    QVERIFY(window.startImport(MainWindow::ImportKind::Masks, tmp.filePath("drop/badmasks"), "hand"));
    m_host->jobs()->waitForAll();
    QTRY_VERIFY(window.statusBar()->currentMessage().contains("10x10"));
    QCOMPARE(int((*p)->latestMasks((*hand)->id)->size()), 2);
    // A label image (ilastik's export: 1 on the left half, 2 on the right, no zeros) is refused
    // until the dialog's labels name the class's own; then exactly those pixels are stored.
    QImage labels(64, 48, QImage::Format_Grayscale8);
    for (int y = 0; y < 48; ++y)
      for (int x = 0; x < 64; ++x) labels.scanLine(y)[x] = x < 40 ? 1 : 2;  // setPixel takes RGB
    QVERIFY(tmp.mkpath("drop/labels"));
    QVERIFY(labels.save(tmp.filePath("drop/labels/img_2.png")));
    QVERIFY(window.startImport(MainWindow::ImportKind::Masks, tmp.filePath("drop/labels"), "hand"));
    m_host->jobs()->waitForAll();
    QTRY_VERIFY2(window.statusBar()->currentMessage().contains("holds several labels: 1 (1920 px), 2 (1152 px)"),
                 qPrintable(window.statusBar()->currentMessage()));
    QCOMPARE(int((*p)->latestMasks((*hand)->id)->size()), 2);
    QString labelError;
    QVERIFY(!window.startImport(MainWindow::ImportKind::Masks, tmp.filePath("drop/labels"), "hand", "#12", &labelError));
    QVERIFY2(labelError.contains("not a colour"), qPrintable(labelError));
    QVERIFY(window.startImport(MainWindow::ImportKind::Masks, tmp.filePath("drop/labels"), "hand", "2"));
    QTRY_COMPARE(changed.size(), 4);
    QCOMPARE(int((*p)->latestMasks((*hand)->id)->size()), 3);
    auto image = (*p)->imageByName("img_2");
    QVERIFY(image && image->has_value());
    auto stored = (*p)->loadMask((*image)->id, (*hand)->id);
    QVERIFY(stored && stored->has_value());
    QCOMPARE(cv::countNonZero(**stored), 24 * 48);
    QCOMPARE(cv::countNonZero((**stored)(cv::Rect(40, 0, 24, 48))), 24 * 48);
  }

  // Issue 11: Evolution -> Labeler -> click an image -> G must pick the flood fill, with the
  // real plugins in the real window (the page's shortcuts work wherever the focus is).
  void labelerShortcutsAfterSwitchingPages() {
    if (!m_plugins->find("labeler") || !m_plugins->find("evolution")) QSKIP("labeler or evolution plugin not built");
    const QString file = m_tmp.filePath("keys.handeye");
    {
      auto created = handeye::project::Project::create(file.toStdString());
      QVERIFY2(created.ok(), created.message().c_str());
    }
    QDir tmp(m_tmp.path());
    QVERIFY(tmp.mkpath("keys"));
    for (int i = 0; i < 3; ++i) {
      QImage img(64, 48, QImage::Format_RGB32);
      img.fill(QColor(30 + 60 * i, 90, 200 - 50 * i));
      QVERIFY(img.save(tmp.filePath(QStringLiteral("keys/k_%1.png").arg(i))));
    }
    auto shown = activeWindowWithoutProject();
    QVERIFY(shown);
    MainWindow& window = *shown;
    QString error;
    QVERIFY2(window.openProject(file, &error), qPrintable(error));
    QVERIFY(window.startImport(MainWindow::ImportKind::Images, tmp.filePath("keys")));
    m_host->jobs()->waitForAll();
    QTRY_VERIFY(window.statusBar()->currentMessage().contains("imported 3"));
    QVERIFY(window.showPage("evolution"));
    if (auto* spin = window.page("evolution")->findChild<QWidget*>("islands")) {
      spin->setFocus();
      QTRY_COMPARE(QApplication::focusWidget(), spin);
    }
    QVERIFY(window.showPage("labeler"));
    QWidget* page = window.page("labeler");
    auto* strip = page->findChild<QListWidget*>("imageStrip");
    QVERIFY(strip);
    QTRY_COMPARE(strip->count(), 3);
    QTest::mouseClick(strip->viewport(), Qt::LeftButton, {}, strip->visualItemRect(strip->item(1)).center());
    QCOMPARE(strip->currentRow(), 1);
    QAction* flood = nullptr;
    for (QAction* a : page->findChildren<QAction*>())
      if (a->text() == QStringLiteral("Flood fill")) flood = a;
    QVERIFY(flood);
    QVERIFY(!flood->isChecked());
    QWidget* focus = QApplication::focusWidget() ? QApplication::focusWidget() : &window;
    QTest::keyClick(focus, Qt::Key_G);
    QVERIFY(flood->isChecked());
    focus = QApplication::focusWidget() ? QApplication::focusWidget() : &window;
    QTest::keyClick(focus, Qt::Key_D);
    QCOMPARE(strip->currentRow(), 2);
  }

  void runningJobsShowInStatusBar() {
    MainWindow window(*m_plugins, *m_host);
    window.show();
    std::atomic<bool> release{false};
    m_host->jobs()->start("test job", [&release](handeye::api::Job& job) {
      job.setProgress(1, 4);
      while (!release.load() && !job.isCancelRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      return QString();
    });
    QTRY_COMPARE(window.statusBar()->findChildren<QProgressBar*>().size(), 1);
    QProgressBar* bar = window.statusBar()->findChildren<QProgressBar*>().first();
    QTRY_COMPARE(bar->value(), 250);
    release = true;
    m_host->jobs()->waitForAll();
    QTRY_COMPARE(window.statusBar()->findChildren<QProgressBar*>().size(), 0);
  }

  void cancelButtonCancelsTheJob() {
    MainWindow window(*m_plugins, *m_host);
    window.show();
    handeye::api::Job* job = m_host->jobs()->start("cancellable", [](handeye::api::Job& j) {
      while (!j.isCancelRequested()) std::this_thread::sleep_for(std::chrono::milliseconds(2));
      return QString();
    });
    QSignalSpy finished(job, &handeye::api::Job::finished);
    QToolButton* cancel = nullptr;
    QTRY_VERIFY((cancel = window.statusBar()->findChild<QToolButton*>()) != nullptr);
    QTest::mouseClick(cancel, Qt::LeftButton);
    m_host->jobs()->waitForAll();
    QCOMPARE(finished.size(), 1);
    QCOMPARE(finished[0][0].toBool(), false);
    QCOMPARE(window.statusBar()->currentMessage(), QString("job 'cancellable' was cancelled"));
  }

  void screenshotCommandWritesAPicture() {
    const QString out = m_tmp.filePath("shot.png");
    Run r = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "screenshot", "--page", "testpage", "--out", out,
                        "--size", "800x600", "--json"},
                       m_tmp.filePath("config"));
    QVERIFY2(r.exitCode == 0, qPrintable(r.err));
    // The window's size, in the screen's pixels (twice as many each way under QT_SCALE_FACTOR=2).
    const qreal ratio = qApp->devicePixelRatio();
    QCOMPARE(r.json().value("width").toInt(), qRound(800 * ratio));
    QImage image(out);
    QVERIFY(!image.isNull());
    QCOMPARE(image.size(), QSize(qRound(800 * ratio), qRound(600 * ratio)));
    QVERIFY(greyVariance(image) > 10.0);

    Run welcome = runHandeye({"screenshot", "--out", m_tmp.filePath("welcome.png")}, m_tmp.filePath("config"));
    QVERIFY2(welcome.exitCode == 0, qPrintable(welcome.err));
    QVERIFY(greyVariance(QImage(m_tmp.filePath("welcome.png"))) > 1.0);

    Run none = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "screenshot", "--page", "x", "--out",
                           m_tmp.filePath("x.png")},
                          m_tmp.filePath("config"));
    QVERIFY(none.exitCode != 0);
    QCOMPARE(none.errLines().size(), 1);
    QVERIFY2(none.err.contains("no page named 'x'; pages: welcome"), qPrintable(none.err));
    QVERIFY(none.err.contains("testpage"));
    QVERIFY(!QFileInfo::exists(m_tmp.filePath("x.png")));
    Run list = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "screenshot", "--list-pages"});
    QCOMPARE(list.exitCode, 0);
    QVERIFY(list.out.split('\n', Qt::SkipEmptyParts).contains("testpage"));
    QCOMPARE(list.out.split('\n', Qt::SkipEmptyParts).first(), QString("welcome"));
    Run badSize = runHandeye({"screenshot", "--out", m_tmp.filePath("y.png"), "--size", "big"});
    QVERIFY(badSize.err.contains("--size 'big'"));
  }
};

QTEST_MAIN(GuiTest)
#include "test_gui.moc"
