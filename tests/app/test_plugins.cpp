// Plugin loading: the deliberately broken plugins are refused with the right reasons, good ones
// load and their commands run; metadata checks in-process.
#include "testutil.h"

#include "hostcontextimpl.h"
#include "pluginmanager.h"

#include <QFileInfo>
#include <QJsonArray>
#include <QTest>

using handeye::app::PluginManager;
using handeye::test::Run;
using handeye::test::runHandeye;

namespace {

/// The reason recorded for a failed plugin whose file name contains `fragment`.
QString reasonFor(const QJsonObject& plugins, const QString& fragment) {
  for (const QJsonValue& v : plugins.value("failed").toArray()) {
    const QJsonObject f = v.toObject();
    if (QFileInfo(f.value("file").toString()).fileName().contains(fragment)) return f.value("reason").toString();
  }
  return QStringLiteral("<not listed as failed>");
}

QJsonObject metaData(const QString& iid, const QJsonObject& meta) {
  return QJsonObject{{"IID", iid}, {"MetaData", meta}};
}

}  // namespace

class PluginsTest : public QObject {
  Q_OBJECT
 private slots:
  void brokenPluginsAreListedWithReasons() {
    Run r = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "plugins", "--json"});
    QVERIFY2(r.exitCode == 0, qPrintable(r.err));
    const QJsonObject j = r.json();
    QVERIFY2(j.contains("failed"), qPrintable(r.out));
    QCOMPARE(reasonFor(j, "handeye_test_wrongapi"), QString("built against plugin API 2, this host provides 1"));
    QCOMPARE(reasonFor(j, "handeye_test_badmeta"), QString("metadata has no 'id'"));
    QVERIFY2(reasonFor(j, "handeye_test_missingsymbol").contains("handeyeTestFunctionThatDoesNotExist"),
             qPrintable(reasonFor(j, "handeye_test_missingsymbol")));
    QCOMPARE(reasonFor(j, "handeye_test_throws"), QString("initialize threw: test plugin exploded on purpose"));
    QCOMPARE(reasonFor(j, "handeye_test_refuses"), QString("initialize refused: no camera connected"));
    QVERIFY2(reasonFor(j, "handeye_test_page_duplicate").startsWith("duplicate plugin id 'testpage'"),
             qPrintable(reasonFor(j, "handeye_test_page_duplicate")));
  }

  void userPluginFolderHoldsNoTestPlugin() {
    // Without --plugin-dir only the folder users load from is searched: the real plugins load and
    // nothing is refused (a new user's welcome page must not show a red refusal).
    Run r = runHandeye({"plugins", "--json"});
    QVERIFY2(r.exitCode == 0, qPrintable(r.err));
    QVERIFY2(r.json().value("failed").toArray().isEmpty(), qPrintable(r.out));
    QStringList ids;
    for (const QJsonValue& v : r.json().value("loaded").toArray()) ids << v.toObject().value("id").toString();
    QVERIFY2(!ids.contains("wrongapi") && !ids.contains("testpage"), qPrintable(ids.join(',')));
    QVERIFY(!QFileInfo::exists(QStringLiteral(HANDEYE_PLUGIN_OUTPUT_DIR "/libhandeye_test_wrongapi.so")));
    QVERIFY(QFileInfo::exists(QStringLiteral(HANDEYE_TEST_PLUGIN_DIR "/libhandeye_test_wrongapi.so")));
    Run text = runHandeye({"plugins"});
    QVERIFY2(text.out.contains("failed (0):"), qPrintable(text.out));
    // With the test folder named, the wrong-API plugin is refused with its reason.
    Run t = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "plugins"});
    QVERIFY(t.out.contains("built against plugin API 2, this host provides 1"));
  }

  void goodPluginLoadsWithCommandsAndPage() {
    Run r = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "plugins", "--json"});
    QJsonObject testpage;
    int copies = 0;
    for (const QJsonValue& v : r.json().value("loaded").toArray())
      if (v.toObject().value("id").toString() == "testpage") {
        testpage = v.toObject();
        ++copies;
      }
    QCOMPARE(copies, 1);
    QCOMPARE(testpage.value("version").toString(), QString("1.2.3"));
    QCOMPARE(testpage.value("page").toString(), QString("Test page"));
    QVERIFY(testpage.value("commands").toArray().contains(QJsonValue("testpage echo")));
    QVERIFY(QFileInfo(testpage.value("file").toString()).fileName().startsWith("libhandeye_test_page."));
  }

  void pluginCommandsRun() {
    Run echo = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "testpage", "echo", "a", "b"});
    QCOMPARE(echo.exitCode, 0);
    QCOMPARE(echo.out.trimmed(), QString("a b"));
    Run fail = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "testpage", "echo", "--fail"});
    QCOMPARE(fail.exitCode, 3);
    Run count = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "testpage", "count", "7"});
    QCOMPARE(count.exitCode, 0);
    QVERIFY(count.out.contains("counted 7"));
    QVERIFY2(count.err.contains("counting: 7/7"), qPrintable(count.err));  // plain lines: not a TTY
    Run none = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "testpage", "nosuch"});
    QCOMPARE(none.exitCode, 2);
    QVERIFY(none.err.contains("'testpage' has no subcommand 'nosuch'; it has: echo, count"));
    Run help = runHandeye({"--plugin-dir", HANDEYE_TEST_PLUGIN_DIR, "--help"});
    QVERIFY(help.out.contains("testpage echo"));
  }

  void pluginPathEnvironment() {
    QProcess p;
    QProcessEnvironment env = handeye::test::childEnvironment();
    env.insert("HANDEYE_PLUGIN_PATH", QStringLiteral("/nonexistent/dir:") + HANDEYE_TEST_PLUGIN_DIR);
    p.setProcessEnvironment(env);
    p.start(HANDEYE_BIN, {"testpage", "echo", "via-env"});
    QVERIFY(p.waitForFinished(30000));
    QCOMPARE(p.exitCode(), 0);
    QCOMPARE(QString::fromUtf8(p.readAllStandardOutput()).trimmed(), QString("via-env"));
  }

  void metaDataChecks() {
    const QJsonObject good{{"id", "x"}, {"name", "X"}, {"version", "1"}, {"api", 1}};
    QCOMPARE(PluginManager::checkMetaData(metaData(HANDEYE_PLUGIN_IID, good)), QString());
    QCOMPARE(PluginManager::checkMetaData(metaData("org.handeye.Plugin/7", good)),
             QString("built against plugin API 7, this host provides 1"));
    QCOMPARE(PluginManager::checkMetaData(metaData("org.other.Thing/1", good)),
             QString("not a handeye plugin (IID 'org.other.Thing/1')"));
    QJsonObject noName = good;
    noName.remove("name");
    QCOMPARE(PluginManager::checkMetaData(metaData(HANDEYE_PLUGIN_IID, noName)), QString("metadata has no 'name'"));
    QJsonObject api2 = good;
    api2["api"] = 2;
    QCOMPARE(PluginManager::checkMetaData(metaData(HANDEYE_PLUGIN_IID, api2)),
             QString("built against plugin API 2, this host provides 1"));
    QJsonObject apiString = good;
    apiString["api"] = "1";
    QCOMPARE(PluginManager::checkMetaData(metaData(HANDEYE_PLUGIN_IID, apiString)),
             QString("metadata 'api' must be a number"));
    QJsonObject badId = good;
    badId["id"] = "Has Spaces";
    QVERIFY(PluginManager::checkMetaData(metaData(HANDEYE_PLUGIN_IID, badId)).contains("Has Spaces"));
    QCOMPARE(PluginManager::checkMetaData(QJsonObject{{"IID", HANDEYE_PLUGIN_IID}}),
             QString("plugin has no metadata (no JSON file in Q_PLUGIN_METADATA)"));
  }

  void inProcessLoading() {
    handeye::app::HostContextImpl host;
    host.setEchoToStderr(false);
    PluginManager plugins;
    const int n = plugins.loadFrom({HANDEYE_TEST_PLUGIN_DIR, "/nonexistent"}, &host);
    QCOMPARE(n, 1);
    QVERIFY(plugins.find("testpage") != nullptr);
    QCOMPARE(plugins.withPages().size(), 1);
    QCOMPARE(plugins.failed().size(), 6);
    // Loading the same folder again refuses the already-loaded id instead of loading twice.
    plugins.loadFrom({HANDEYE_TEST_PLUGIN_DIR}, &host);
    QCOMPARE(plugins.loaded().size(), 1);
    QVERIFY(!plugins.loadFile("/nonexistent/libnothing.so", &host));
    QVERIFY(!plugins.failed().last().reason.isEmpty());
  }
};

QTEST_GUILESS_MAIN(PluginsTest)
#include "test_plugins.moc"
