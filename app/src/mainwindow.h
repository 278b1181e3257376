#pragma once
// The main window: a left mode bar with one page per plugin (created on demand, like Qt Creator
// modes), project New / Open / Recent, a Plugins dialog and a status bar with running jobs.

#include <QMainWindow>
#include <QMap>
#include <QString>

class QListWidget;
class QStackedWidget;
class QMenu;
class QHBoxLayout;
class QLabel;
class QDialog;
class QDragEnterEvent;
class QDropEvent;

namespace handeye::api {
class Job;
}

namespace handeye::app {

class PluginManager;
class HostContextImpl;
class ProjectSummaryView;

/// The handeye main window.
class MainWindow : public QMainWindow {
  Q_OBJECT
 public:
  /// Builds the window over loaded plugins; pages are created when first shown.
  MainWindow(PluginManager& plugins, HostContextImpl& host, QWidget* parent = nullptr);
  ~MainWindow() override;

  /// Opens an existing project (checked with core/project); false with `error` set on failure.
  bool openProject(const QString& path, QString* error = nullptr);
  /// Creates a new project file and opens it; false with `error` set on failure.
  bool createProject(const QString& path, QString* error = nullptr);
  /// Shows the page of the plugin with this id ("welcome" for the start page); false when none.
  bool showPage(const QString& id);
  /// Ids of the pages in mode-bar order, "welcome" first.
  QStringList pageIds() const;
  /// The id of the page being shown.
  QString currentPageId() const;
  /// The page widget of a plugin, created on demand; nullptr when the plugin has none.
  QWidget* page(const QString& id);
  /// Recent projects (most recent first), from QSettings.
  QStringList recentProjects() const;
  /// Whether opening a project adds it to the recent list in QSettings (off for screenshots).
  void setRememberRecent(bool on) { m_rememberRecent = on; }
  /// What File > Import (or a drop) brings into the open project.
  enum class ImportKind { Images, Masks, Coco, Labelme };
  /// Imports `path` (a folder of images or masks, a COCO or labelme JSON file or folder) into
  /// the open project as a job (progress in the status bar) through core/interchange, as the
  /// CLI's `project import-*` does. `className`: masks' class (Masks), only this category /
  /// label (Coco, Labelme; empty = all). `labels` (Masks): which pixels are the class, as
  /// `project import-masks --values` reads it (empty: 0/non-zero masks). Returns the job,
  /// nullptr with `error` set when nothing was started (no project open, labels that do not
  /// parse).
  api::Job* startImport(ImportKind kind, const QString& path, const QString& className = {},
                        const QString& labels = {}, QString* error = nullptr);
  /// What a drop of these local paths does: a .handeye file opens, a folder or image files
  /// import as images, a COCO or labelme JSON imports masks. Returns the status line shown.
  QString dropPaths(const QStringList& paths);
  /// Opens the Plugins dialog (modal).
  void showPluginsDialog();
  /// Builds the Plugins dialog: a table of loaded plugins and refused ones with the reason
  /// (object name "pluginTable"); the caller owns it through `this`.
  QDialog* createPluginsDialog();

 private:
  void buildMenus();
  void buildWelcome();
  void addRecent(const QString& path);
  void rebuildRecentMenu();
  void updateTitle();
  void onJobStarted(api::Job* job);
  void onModeChanged(int row);
  void newProjectDialog();
  void openProjectDialog();
  void importDialog(ImportKind kind);
  void dragEnterEvent(QDragEnterEvent* event) override;
  void dropEvent(QDropEvent* event) override;

  PluginManager& m_plugins;
  HostContextImpl& m_host;
  QListWidget* m_modes = nullptr;
  QStackedWidget* m_stack = nullptr;
  QMenu* m_recentMenu = nullptr;
  QWidget* m_welcome = nullptr;
  QLabel* m_welcomeRecent = nullptr;
  ProjectSummaryView* m_summary = nullptr;  // the welcome page's "This project"
  QHBoxLayout* m_jobsLayout = nullptr;
  bool m_rememberRecent = true;
  QStringList m_ids;                 // page ids by mode-bar row
  QMap<QString, QWidget*> m_pages;   // created pages (placeholder until then)
  QList<QAction*> m_importActions;   // enabled while a project is open
};

}  // namespace handeye::app
