// A good plugin for the host's tests: a page that paints a gradient and shows the open project,
// a command that echoes its arguments and one that runs a job through the host's JobRunner.
#include <handeye/api/plugin.h>

#include <QCommandLineParser>
#include <QJsonDocument>
#include <QJsonObject>
#include <QLabel>
#include <QLinearGradient>
#include <QObject>
#include <QPainter>
#include <QThread>
#include <QVBoxLayout>
#include <QWidget>

namespace {

class GradientPage : public QWidget {
 public:
  GradientPage(handeye::api::HostContext* host, QWidget* parent) : QWidget(parent) {
    setObjectName("testpagePage");
    auto* v = new QVBoxLayout(this);
    m_label = new QLabel(this);
    m_label->setObjectName("projectLabel");
    v->addWidget(m_label);
    v->addStretch(1);
    auto update = [this](const QString& path) {
      m_label->setText(path.isEmpty() ? QStringLiteral("no project") : QStringLiteral("project: ") + path);
    };
    update(host->projectPath());
    connect(host, &handeye::api::HostContext::projectChanged, this, update);
  }

 protected:
  void paintEvent(QPaintEvent*) override {
    QPainter painter(this);
    QLinearGradient g(rect().topLeft(), rect().bottomRight());
    g.setColorAt(0, QColor(30, 60, 120));
    g.setColorAt(1, QColor(220, 160, 40));
    painter.fillRect(rect(), g);
  }

 private:
  QLabel* m_label;
};

}  // namespace

class TestPagePlugin : public QObject, public handeye::api::IPlugin {
  Q_OBJECT
  Q_PLUGIN_METADATA(IID HANDEYE_PLUGIN_IID FILE "testpage.json")
  Q_INTERFACES(handeye::api::IPlugin)
 public:
  QString initialize(handeye::api::HostContext* host) override {
    m_host = host;
    return {};
  }
  QList<handeye::api::Command> commands() override {
    handeye::api::Command echo{"testpage", "echo", "print the arguments (test)",
                               [](const QStringList& args, handeye::api::CommandIO& io) {
                                 if (args.contains("--help") || args.contains("-h")) {
                                   io.out << "Usage: handeye testpage echo [ARGS...]\n";
                                   return 0;
                                 }
                                 if (args.contains("--fail")) {
                                   io.err << "error: asked to fail\n";
                                   return 3;
                                 }
                                 io.out << args.join(' ') << '\n';
                                 return 0;
                               }};
    handeye::api::Command job{"testpage", "count", "count to N on a job with progress (test)",
                              [this](const QStringList& args, handeye::api::CommandIO& io) {
                                if (args.contains("--help") || args.contains("-h")) {
                                  io.out << "Usage: handeye testpage count [N]\n";
                                  return 0;
                                }
                                const int n = args.isEmpty() ? 5 : args.first().toInt();
                                handeye::api::ProgressPrinter progress(io, "counting");
                                auto* j = m_host->jobs()->start("count", [n, &progress](handeye::api::Job& job) {
                                  for (int i = 1; i <= n; ++i) job.setProgress(i, n);
                                  progress.update(n, n);
                                  return QString();
                                });
                                m_host->jobs()->waitForAll();
                                (void)j;
                                progress.finish();
                                io.out << "counted " << n << '\n';
                                return 0;
                              }};
    return {echo, job};
  }
  QString pageTitle() const override { return QStringLiteral("Test page"); }
  QWidget* createPage(handeye::api::HostContext* host, QWidget* parent) override {
    return new GradientPage(host, parent);
  }

 private:
  handeye::api::HostContext* m_host = nullptr;
};

#include "testpage.moc"
