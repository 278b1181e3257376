#pragma once
// The welcome page's "This project" block: what the open project holds (project::summarize, as
// `project info` prints it), one line per part of the workbench, each with a button to its page.

#include <QMap>
#include <QString>
#include <QWidget>

class QGridLayout;
class QLabel;

namespace handeye::app {

class ProjectSummaryView : public QWidget {
  Q_OBJECT
 public:
  /// `pages`: the page titles by page id of the plugins that have a page ("labeler", ...);
  /// only those get a button.
  explicit ProjectSummaryView(QMap<QString, QString> pages, QWidget* parent = nullptr);

  /// Reads the project at `path` again (read-only) and shows what it holds; hidden when the path
  /// is empty. A project that cannot be read shows its error. Each part's line is a QLabel named
  /// "summary-<part>" (images, evolution, localization, mesh), its button "goto-<page id>".
  void refresh(const QString& path);

 signals:
  /// A line's button was clicked: show this page.
  void pageRequested(const QString& id);

 private:
  void clearLines();
  void addLine(const QString& part, const QString& text, const QString& pageId);

  QMap<QString, QString> m_pages;
  QLabel* m_path = nullptr;
  QGridLayout* m_grid = nullptr;
};

}  // namespace handeye::app
