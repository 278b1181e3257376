// ProjectSummaryView (projectsummaryview.h).

#include "projectsummaryview.h"

#include <handeye/project/project.h>
#include <handeye/project/summary.h>

#include <QFileInfo>
#include <QGridLayout>
#include <QLabel>
#include <QPushButton>
#include <QStringList>
#include <QVBoxLayout>

#include <map>

namespace handeye::app {

namespace {
QString q(const std::string& s) { return QString::fromStdString(s).toHtmlEscaped(); }

/// "1 image", "22 images".
QString count(int n, const char* one, const char* many) {
  return QStringLiteral("%1 %2").arg(n).arg(QLatin1String(n == 1 ? one : many));
}
}  // namespace

ProjectSummaryView::ProjectSummaryView(QMap<QString, QString> pages, QWidget* parent)
    : QWidget(parent), m_pages(std::move(pages)) {
  setObjectName("projectSummary");
  setMaximumWidth(960);  // the page buttons stay near their lines on a wide window
  auto* v = new QVBoxLayout(this);
  v->setContentsMargins(0, 0, 0, 0);
  auto* title = new QLabel(tr("<h3>This project</h3>"), this);
  m_path = new QLabel(this);
  m_path->setTextInteractionFlags(Qt::TextSelectableByMouse);
  m_grid = new QGridLayout;
  m_grid->setColumnStretch(1, 1);
  m_grid->setHorizontalSpacing(12);
  v->addWidget(title);
  v->addWidget(m_path);
  v->addLayout(m_grid);
  hide();
}

void ProjectSummaryView::clearLines() {
  while (QLayoutItem* item = m_grid->takeAt(0)) {
    delete item->widget();
    delete item;
  }
}

void ProjectSummaryView::addLine(const QString& part, const QString& text, const QString& pageId) {
  const int row = m_grid->rowCount();
  auto* name = new QLabel(QStringLiteral("<b>%1</b>").arg(part.toHtmlEscaped()), this);
  auto* line = new QLabel(text, this);
  line->setObjectName(QStringLiteral("summary-%1").arg(part));
  line->setWordWrap(true);
  m_grid->addWidget(name, row, 0, Qt::AlignTop);
  m_grid->addWidget(line, row, 1, Qt::AlignTop);
  if (m_pages.contains(pageId)) {
    auto* go = new QPushButton(tr("%1 \u203a").arg(m_pages.value(pageId)), this);
    go->setObjectName(QStringLiteral("goto-%1").arg(pageId));
    go->setToolTip(tr("show the %1 page").arg(m_pages.value(pageId)));
    connect(go, &QPushButton::clicked, this, [this, pageId] { emit pageRequested(pageId); });
    m_grid->addWidget(go, row, 2, Qt::AlignTop);
  }
}

void ProjectSummaryView::refresh(const QString& path) {
  clearLines();
  if (path.isEmpty()) {
    hide();
    return;
  }
  show();
  m_path->setText(QFileInfo(path).absoluteFilePath().toHtmlEscaped());
  auto opened = project::Project::open(path.toStdString(), true);
  auto summary = opened ? project::summarize(*opened.value()) : Result<project::ProjectSummary>(fail(opened.message()));
  if (!summary) {
    addLine(tr("error"), QStringLiteral("<span style='color:#b03030'>%1</span>").arg(q(summary.message())), {});
    return;
  }
  const project::ProjectSummary& s = summary.value();

  QStringList classes;
  for (const auto& c : s.classes)
    classes << tr("%1 (%2 masked)").arg(q(c.name), count(c.maskedImages, "image", "images"));
  QString images = count(s.images, "image", "images");
  if (s.images > 0)
    images += tr(": %1 train, %2 validation, %3 unused").arg(s.train).arg(s.validation).arg(s.unused);
  images += classes.isEmpty() ? tr("; no class yet") : tr("; classes %1").arg(classes.join(", "));
  addLine(tr("images"), images, QStringLiteral("labeler"));

  std::map<std::string, int> byStatus;
  for (const auto& r : s.runs) ++byStatus[r.status];
  QStringList statuses;
  for (const auto& [status, n] : byStatus) statuses << QStringLiteral("%1 %2").arg(n).arg(q(status));
  QString runs = count(int(s.runs.size()), "run", "runs");
  if (!statuses.isEmpty()) runs += QStringLiteral(" (%1)").arg(statuses.join(", "));
  runs += ", " + count(s.artefacts, "exported artefact", "exported artefacts");
  addLine(tr("evolution"), runs, QStringLiteral("evolution"));

  QStringList sets;
  for (const auto& d : s.datasets)
    sets << QStringLiteral("%1 (%2, %3, %4)")
                .arg(q(d.name), q(d.kind), count(d.rows, "row", "rows"), count(d.models, "model", "models"));
  addLine(tr("localization"), sets.isEmpty() ? tr("no dataset yet") : sets.join(", "),
          QStringLiteral("localization"));

  int views = 0;
  for (const auto& r : s.recordings) views += r.views;
  addLine(tr("mesh"),
          QStringLiteral("%1 (%2), %3")
              .arg(count(int(s.recordings.size()), "recording", "recordings"), count(views, "view", "views"),
                   count(s.meshes, "mesh", "meshes")),
          QStringLiteral("mesh"));
}

}  // namespace handeye::app
