// The GUI entry and `handeye screenshot`: both build the same MainWindow.
#include "cli.h"
#include "hostcontextimpl.h"
#include "mainwindow.h"
#include "pluginmanager.h"

#include <QApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QFileInfo>
#include <QImage>
#include <QJsonArray>
#include <QPixmap>
#include <QRegularExpression>
#include <QThread>

namespace handeye::app {

int runGui(PluginManager& plugins, HostContextImpl& host, const QString& projectToOpen) {
  MainWindow window(plugins, host);
  window.show();
  if (!projectToOpen.isEmpty()) {
    QString error;
    if (!window.openProject(projectToOpen, &error)) host.log(QStringLiteral("error: %1").arg(error));
  }
  const int rc = QApplication::exec();
  host.jobs()->waitForAll();
  return rc;
}

int runScreenshotCommand(const QStringList& args, api::CommandIO& io, PluginManager& plugins,
                         HostContextImpl& host) {
  QCommandLineParser p;
  p.setApplicationDescription("Render one page of the main window to a PNG. Needs no display: "
                              "QT_QPA_PLATFORM=offscreen is set when unset.");
  const QCommandLineOption pageOpt("page", "page to show: welcome or a plugin id", "NAME", "welcome");
  const QCommandLineOption outOpt("out", "PNG file to write", "FILE");
  const QCommandLineOption projectOpt("project", "project to open first", "P");
  const QCommandLineOption sizeOpt("size", "window size (default 1280x800)", "WxH", "1280x800");
  const QCommandLineOption settleOpt("settle-ms", "let the page work this long before the grab (default 300)", "MS", "300");
  const QCommandLineOption listOpt("list-pages", "print the page names, one a line, and exit");
  p.addOptions({pageOpt, outOpt, projectOpt, sizeOpt, settleOpt, listOpt});
  if (int rc = parseCommandLine(p, "screenshot --page NAME --out FILE.png [--project P] [--size WxH]", args,
                                io, 0, 0);
      rc >= 0)
    return rc;
  if (p.isSet(listOpt)) {
    QStringList pages{QStringLiteral("welcome")};
    for (const LoadedPlugin* plugin : plugins.withPages()) pages << plugin->id;
    if (io.json)
      printJson(io, QJsonObject{{"pages", QJsonArray::fromStringList(pages)}});
    else
      io.out << pages.join('\n') << '\n';
    return kExitOk;
  }
  if (!p.isSet(outOpt)) return reportError(io, "screenshot needs --out FILE.png", kExitUsage);
  const QString out = p.value(outOpt);
  static const QRegularExpression sizePattern(QStringLiteral("^(\\d{2,5})x(\\d{2,5})$"));
  const auto m = sizePattern.match(p.value(sizeOpt));
  if (!m.hasMatch())
    return reportError(io, QStringLiteral("--size '%1' is not WIDTHxHEIGHT (e.g. 1280x800)").arg(p.value(sizeOpt)),
                       kExitUsage);
  const QSize size(m.captured(1).toInt(), m.captured(2).toInt());
  bool settleOk = false;
  const int settleMs = p.value(settleOpt).toInt(&settleOk);
  if (!settleOk || settleMs < 0)
    return reportError(io, QStringLiteral("--settle-ms '%1' is not a non-negative integer").arg(p.value(settleOpt)),
                       kExitUsage);
  const QFileInfo outInfo(out);
  if (!outInfo.absoluteDir().exists())
    return reportError(io, QStringLiteral("cannot write '%1': folder '%2' does not exist")
                               .arg(out, outInfo.absoluteDir().path()));

  MainWindow window(plugins, host);
  window.setRememberRecent(false);
  window.resize(size);
  if (p.isSet(projectOpt)) {
    QString error;
    if (!window.openProject(p.value(projectOpt), &error)) return reportError(io, error);
  }
  const QString pageName = p.value(pageOpt);
  if (!window.showPage(pageName))
    return reportError(io, QStringLiteral("no page named '%1'; pages: %2").arg(pageName, window.pageIds().join(", ")));
  window.show();
  QElapsedTimer timer;
  timer.start();
  while (timer.elapsed() < settleMs) {
    QApplication::processEvents(QEventLoop::AllEvents, 20);
    QThread::msleep(5);
  }
  QApplication::processEvents();
  const QImage image = window.grab().toImage();
  if (image.isNull()) return reportError(io, QStringLiteral("grabbing page '%1' gave no image").arg(pageName));
  if (!image.save(out, "PNG")) return reportError(io, QStringLiteral("cannot write '%1'").arg(out));
  host.jobs()->waitForAll();
  if (io.json)
    printJson(io, QJsonObject{{"ok", true}, {"page", pageName}, {"file", QFileInfo(out).absoluteFilePath()},
                              {"width", image.width()}, {"height", image.height()}});
  else
    io.out << "wrote " << out << " (" << image.width() << 'x' << image.height() << ", page " << pageName << ")\n";
  return kExitOk;
}

}  // namespace handeye::app
