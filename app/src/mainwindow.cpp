#include "mainwindow.h"
#include "projectsummaryview.h"

#include "hostcontextimpl.h"
#include "pluginmanager.h"

#include <handeye/imaging/imaging.h>
#include <handeye/project/project.h>
#ifdef HANDEYE_HAVE_INTERCHANGE
#include <handeye/interchange/interchange.h>
#endif

#include <QAction>
#include <QApplication>
#include <QDialog>
#include <QDialogButtonBox>
#include <QFileDialog>
#include <QFileInfo>
#include <QDragEnterEvent>
#include <QDropEvent>
#include <QFile>
#include <QHBoxLayout>
#include <QInputDialog>
#include <QJsonDocument>
#include <QJsonObject>
#include <QMimeData>
#include <QTemporaryDir>
#include <QHeaderView>
#include <QLabel>
#include <QListWidget>
#include <QMenuBar>
#include <QMessageBox>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QStackedWidget>
#include <QStatusBar>
#include <QTableWidget>
#include <QToolButton>
#include <QVBoxLayout>

#include <exception>
#include <filesystem>
#include <memory>

namespace handeye::app {

namespace {
constexpr int kMaxRecent = 8;
const char* kRecentKey = "recentProjects";
const QString kWelcomeId = QStringLiteral("welcome");
}  // namespace

MainWindow::MainWindow(PluginManager& plugins, HostContextImpl& host, QWidget* parent)
    : QMainWindow(parent), m_plugins(plugins), m_host(host) {
  auto* central = new QWidget(this);
  auto* layout = new QHBoxLayout(central);
  layout->setContentsMargins(0, 0, 0, 0);
  layout->setSpacing(0);
  m_modes = new QListWidget(central);
  m_modes->setObjectName("modeBar");
  m_modes->setFixedWidth(120);
  m_modes->setSpacing(2);
  m_modes->setStyleSheet(
      // outline: 0 drops the focus frame the style draws inside the current item, which is
      // always the selected (highlighted) one here.
      "QListWidget#modeBar { background: #2b2f36; color: #e6e6e6; border: none; font-weight: bold; outline: 0; }"
      "QListWidget#modeBar::item { padding: 14px 8px; }"
      "QListWidget#modeBar::item:selected { background: #4a6fa5; color: white; }");
  m_stack = new QStackedWidget(central);
  layout->addWidget(m_modes);
  layout->addWidget(m_stack, 1);
  setCentralWidget(central);

  buildWelcome();
  for (const LoadedPlugin* p : m_plugins.withPages()) {
    m_ids << p->id;
    m_modes->addItem(p->pageTitle);
    auto* placeholder = new QWidget(m_stack);
    m_stack->addWidget(placeholder);
  }
  connect(m_modes, &QListWidget::currentRowChanged, this, &MainWindow::onModeChanged);
  // The welcome page reads the project when it is shown; while it is shown, when it changes.
  const auto refreshShownSummary = [this] {
    if (currentPageId() == kWelcomeId) m_summary->refresh(m_host.projectPath());
  };
  connect(&m_host, &api::HostContext::projectChanged, m_summary, refreshShownSummary);
  connect(&m_host, &api::HostContext::projectContentChanged, m_summary, refreshShownSummary);

  auto* jobsBox = new QWidget(this);
  m_jobsLayout = new QHBoxLayout(jobsBox);
  m_jobsLayout->setContentsMargins(0, 0, 0, 0);
  statusBar()->addPermanentWidget(jobsBox);
  connect(m_host.jobs(), &api::JobRunner::jobStarted, this, &MainWindow::onJobStarted);
  connect(&m_host, &HostContextImpl::statusRequested, this,
          [this](const QString& m) { statusBar()->showMessage(m, 5000); });

  buildMenus();
  setAcceptDrops(true);
  m_modes->setCurrentRow(0);
  resize(1280, 800);
  updateTitle();
  if (!m_plugins.failed().isEmpty())
    statusBar()->showMessage(tr("%n plugin(s) failed to load (Help > Plugins)", nullptr,
                                int(m_plugins.failed().size())),
                             10000);
}

MainWindow::~MainWindow() = default;

void MainWindow::buildWelcome() {
  m_welcome = new QWidget(m_stack);
  m_welcome->setObjectName("welcomePage");
  auto* v = new QVBoxLayout(m_welcome);
  v->setContentsMargins(48, 40, 48, 40);
  auto* title = new QLabel("<h1>handeye</h1>", m_welcome);
  auto* text = new QLabel(
      tr("Label masks by hand, evolve CGP-IP image filters that find a robot's hands, learn where "
         "an object is from both cameras and the joints, estimate the mesh of what the hand holds, "
         "and export each as a small artefact a robot runs. Every action here is also a headless command "
         "(<tt>handeye --help</tt>).<br><br>A new project starts empty: bring images in with "
         "<b>File &gt; Import</b> (images, masks, COCO, labelme) or drop folders and files on this "
         "window."),
      m_welcome);
  text->setWordWrap(true);
  auto* buttons = new QHBoxLayout;
  auto* newButton = new QPushButton(tr("New Project..."), m_welcome);
  auto* openButton = new QPushButton(tr("Open Project..."), m_welcome);
  connect(newButton, &QPushButton::clicked, this, &MainWindow::newProjectDialog);
  connect(openButton, &QPushButton::clicked, this, &MainWindow::openProjectDialog);
  buttons->addWidget(newButton);
  buttons->addWidget(openButton);
  buttons->addStretch(1);
  m_welcomeRecent = new QLabel(m_welcome);
  m_welcomeRecent->setTextFormat(Qt::RichText);
  connect(m_welcomeRecent, &QLabel::linkActivated, this, [this](const QString& path) {
    QString error;
    if (!openProject(path, &error)) QMessageBox::warning(this, tr("Open project"), error);
  });
  QMap<QString, QString> pages;
  for (const LoadedPlugin* p : m_plugins.withPages()) pages.insert(p->id, p->pageTitle);
  m_summary = new ProjectSummaryView(pages, m_welcome);
  connect(m_summary, &ProjectSummaryView::pageRequested, this, [this](const QString& id) { showPage(id); });
  QStringList pluginLines;
  for (const LoadedPlugin& p : m_plugins.loaded())
    pluginLines << QStringLiteral("<li><b>%1</b> %2 &mdash; %3</li>")
                       .arg(p.name.toHtmlEscaped(), p.version.toHtmlEscaped(), p.description.toHtmlEscaped());
  for (const FailedPlugin& f : m_plugins.failed())
    pluginLines << QStringLiteral("<li><span style='color:#b03030'>%1: %2</span></li>")
                       .arg(QFileInfo(f.file).fileName().toHtmlEscaped(), f.reason.toHtmlEscaped());
  auto* pluginsLabel = new QLabel(QStringLiteral("<h3>Plugins</h3><ul>%1</ul>").arg(pluginLines.join("")), m_welcome);
  pluginsLabel->setWordWrap(true);
  v->addWidget(title);
  v->addWidget(text);
  v->addSpacing(12);
  v->addLayout(buttons);
  v->addSpacing(12);
  v->addWidget(m_summary);
  v->addSpacing(12);
  v->addWidget(m_welcomeRecent);
  v->addWidget(pluginsLabel);
  v->addStretch(1);
  m_ids << kWelcomeId;
  m_modes->addItem(tr("Welcome"));
  m_stack->addWidget(m_welcome);
  m_pages.insert(kWelcomeId, m_welcome);
}

void MainWindow::buildMenus() {
  QMenu* file = menuBar()->addMenu(tr("&File"));
  QAction* newAction = file->addAction(tr("&New Project..."), this, &MainWindow::newProjectDialog);
  newAction->setShortcut(QKeySequence::New);
  QAction* openAction = file->addAction(tr("&Open Project..."), this, &MainWindow::openProjectDialog);
  openAction->setShortcut(QKeySequence::Open);
  m_recentMenu = file->addMenu(tr("Open &Recent"));
  connect(file, &QMenu::aboutToShow, this, &MainWindow::rebuildRecentMenu);  // files gone since
  file->addSeparator();
  QMenu* import = file->addMenu(tr("&Import"));
  m_importActions << import->addAction(tr("&Images (folder)..."), this, [this] { importDialog(ImportKind::Images); });
  m_importActions << import->addAction(tr("&Masks (folder of PNGs)..."), this, [this] { importDialog(ImportKind::Masks); });
  m_importActions << import->addAction(tr("&COCO JSON..."), this, [this] { importDialog(ImportKind::Coco); });
  m_importActions << import->addAction(tr("&labelme JSON..."), this, [this] { importDialog(ImportKind::Labelme); });
  for (QAction* a : m_importActions) a->setEnabled(!m_host.projectPath().isEmpty());
  connect(&m_host, &api::HostContext::projectChanged, this, [this](const QString& path) {
    for (QAction* a : m_importActions) a->setEnabled(!path.isEmpty());
  });
  import->setToolTipsVisible(true);
  import->setToolTip(tr("or drop folders and files on the window"));
  file->addSeparator();
  QAction* quit = file->addAction(tr("&Quit"), this, &QWidget::close);
  quit->setShortcut(QKeySequence::Quit);
  // One action per page, Ctrl+1 for the first (as Qt Creator's modes): window-wide shortcuts,
  // so they work on any page wherever the focus is.
  QMenu* view = menuBar()->addMenu(tr("&View"));
  for (int row = 0; row < m_modes->count(); ++row) {
    const QString id = m_ids.value(row);
    QAction* a = view->addAction(m_modes->item(row)->text(), this, [this, id] { showPage(id); });
    if (row < 9) {
      a->setShortcut(QKeySequence(Qt::CTRL | Qt::Key(Qt::Key_1 + row)));
      a->setShortcutContext(Qt::WindowShortcut);
      m_modes->item(row)->setToolTip(a->shortcut().toString(QKeySequence::NativeText));
    }
  }
  QMenu* help = menuBar()->addMenu(tr("&Help"));
  help->addAction(tr("&Plugins..."), this, &MainWindow::showPluginsDialog);
  help->addAction(tr("&About handeye"), this, [this] {
    QMessageBox::about(this, tr("About handeye"),
                       tr("handeye %1\nPlugin API %2").arg(QCoreApplication::applicationVersion()).arg(api::kApiVersion));
  });
  rebuildRecentMenu();
}

QStringList MainWindow::recentProjects() const {
  return QSettings().value(kRecentKey).toStringList();
}

void MainWindow::addRecent(const QString& path) {
  QSettings settings;
  QStringList list = settings.value(kRecentKey).toStringList();
  list.removeAll(path);
  list.prepend(path);
  while (list.size() > kMaxRecent) list.removeLast();
  settings.setValue(kRecentKey, list);
  rebuildRecentMenu();
}

void MainWindow::rebuildRecentMenu() {
  const QStringList list = recentProjects();
  m_recentMenu->clear();
  QStringList links;
  for (const QString& path : list) {
    // A project moved or deleted since stays listed (it may be on a drive not mounted now),
    // marked and not offered for opening.
    const bool exists = QFileInfo::exists(path);
    QAction* a = m_recentMenu->addAction(exists ? path : tr("%1 (missing)").arg(path), this, [this, path] {
      QString error;
      if (!openProject(path, &error)) QMessageBox::warning(this, tr("Open project"), error);
    });
    a->setEnabled(exists);
    links << (exists ? QStringLiteral("<a href=\"%1\">%2</a>").arg(path.toHtmlEscaped(), path.toHtmlEscaped())
                     : QStringLiteral("<span style='color:#888'>%1 (missing)</span>").arg(path.toHtmlEscaped()));
  }
  m_recentMenu->setEnabled(!list.isEmpty());
  m_welcomeRecent->setText(list.isEmpty() ? tr("<h3>Recent projects</h3>none yet")
                                          : tr("<h3>Recent projects</h3>") + links.join("<br>"));
}

bool MainWindow::openProject(const QString& path, QString* error) {
  // Validate with core/project (read-only: opening to look must never change the file).
  auto opened = project::Project::open(path.toStdString(), true);
  if (!opened) {
    if (error) *error = QString::fromStdString(opened.message());
    statusBar()->showMessage(QString::fromStdString(opened.message()), 8000);
    return false;
  }
  const QString absolute = QFileInfo(path).absoluteFilePath();
  opened.value().reset();
  m_host.setProjectPath(absolute);
  if (m_rememberRecent) addRecent(absolute);
  setWindowModified(false);
  updateTitle();
  statusBar()->showMessage(tr("opened %1").arg(absolute), 4000);
  return true;
}

bool MainWindow::createProject(const QString& path, QString* error) {
  auto created = project::Project::create(path.toStdString());
  if (!created) {
    if (error) *error = QString::fromStdString(created.message());
    return false;
  }
  created.value().reset();
  return openProject(path, error);
}

void MainWindow::newProjectDialog() {
  const QString path = QFileDialog::getSaveFileName(this, tr("New project"), {}, tr("handeye projects (*.handeye)"));
  if (path.isEmpty()) return;
  QString file = path.endsWith(QLatin1String(".handeye")) ? path : path + QStringLiteral(".handeye");
  QString error;
  if (!createProject(file, &error)) QMessageBox::warning(this, tr("New project"), error);
}

void MainWindow::openProjectDialog() {
  const QString path = QFileDialog::getOpenFileName(this, tr("Open project"), {}, tr("handeye projects (*.handeye)"));
  if (path.isEmpty()) return;
  QString error;
  if (!openProject(path, &error)) QMessageBox::warning(this, tr("Open project"), error);
}

void MainWindow::updateTitle() {
  const QString path = m_host.projectPath();
  const QString name = path.isEmpty() ? tr("no project") : QFileInfo(path).fileName();
  setWindowTitle(QStringLiteral("handeye \u2014 %1 [*]").arg(name));
}

QStringList MainWindow::pageIds() const { return m_ids; }

QString MainWindow::currentPageId() const {
  const int row = m_modes->currentRow();
  return row >= 0 && row < m_ids.size() ? m_ids[row] : QString();
}

QWidget* MainWindow::page(const QString& id) {
  if (auto it = m_pages.find(id); it != m_pages.end()) return it.value();
  const int row = int(m_ids.indexOf(id));
  const LoadedPlugin* plugin = m_plugins.find(id);
  if (row < 0 || !plugin) return nullptr;
  QWidget* created = nullptr;
  QString problem;
  try {
    created = plugin->plugin->createPage(&m_host, m_stack);
    if (!created) problem = tr("plugin '%1' created no page").arg(id);
  } catch (const std::exception& e) {
    problem = tr("plugin '%1' failed to create its page: %2").arg(id, QString::fromUtf8(e.what()));
  } catch (...) {
    problem = tr("plugin '%1' failed to create its page").arg(id);
  }
  if (!created) {
    auto* label = new QLabel(problem, m_stack);
    label->setAlignment(Qt::AlignCenter);
    created = label;
    m_host.log(problem);
  }
  QWidget* placeholder = m_stack->widget(row);
  m_stack->insertWidget(row, created);
  m_stack->removeWidget(placeholder);
  placeholder->deleteLater();
  m_pages.insert(id, created);
  return created;
}

bool MainWindow::showPage(const QString& id) {
  const int row = int(m_ids.indexOf(id));
  if (row < 0) return false;
  // A new row shows its page through currentRowChanged; the current one is shown again here
  // (once: the welcome page reads the project each time it is shown).
  if (m_modes->currentRow() == row) onModeChanged(row);
  else m_modes->setCurrentRow(row);
  return true;
}

void MainWindow::onModeChanged(int row) {
  if (row < 0 || row >= m_ids.size()) return;
  // The pages change the project (runs, datasets, meshes): the welcome page reads it again,
  // and sees which recent projects are gone.
  if (m_ids[row] == kWelcomeId) {
    m_summary->refresh(m_host.projectPath());
    rebuildRecentMenu();
  }
  QWidget* w = page(m_ids[row]);
  if (w) m_stack->setCurrentWidget(w);
}

void MainWindow::onJobStarted(api::Job* job) {
  auto* box = new QWidget(this);
  auto* h = new QHBoxLayout(box);
  h->setContentsMargins(4, 0, 4, 0);
  auto* label = new QLabel(job->title(), box);
  auto* bar = new QProgressBar(box);
  bar->setMaximumWidth(160);
  bar->setRange(0, 0);
  auto* cancel = new QToolButton(box);
  cancel->setText(QStringLiteral("\u2715"));
  cancel->setToolTip(tr("cancel %1").arg(job->title()));
  h->addWidget(label);
  h->addWidget(bar);
  h->addWidget(cancel);
  m_jobsLayout->addWidget(box);
  connect(cancel, &QToolButton::clicked, job, [job, cancel] {
    job->requestCancel();
    cancel->setEnabled(false);
  });
  connect(job, &api::Job::progressChanged, bar, [bar](qint64 done, qint64 total) {
    if (total <= 0) {
      bar->setRange(0, 0);
      return;
    }
    bar->setRange(0, 1000);
    bar->setValue(int(1000.0 * double(done) / double(total)));
  });
  connect(job, &api::Job::finished, this, [this, box, title = job->title()](bool ok, const QString& message) {
    statusBar()->showMessage(ok ? tr("%1 finished").arg(title) : message, 6000);
    box->deleteLater();
  });
}

void MainWindow::importDialog(ImportKind kind) {
  if (m_host.projectPath().isEmpty()) return;
  QString path;
  QString className;
  QString labels;
  switch (kind) {
    case ImportKind::Images:
      path = QFileDialog::getExistingDirectory(this, tr("Import the images of a folder"));
      break;
    case ImportKind::Masks: {
      path = QFileDialog::getExistingDirectory(this, tr("Import a folder of masks named like their images"));
      if (path.isEmpty()) return;
      QStringList classes;
      if (auto p = project::Project::open(m_host.projectPath().toStdString(), true))
        if (auto list = (*p)->classes())
          for (const auto& c : *list) classes << QString::fromStdString(c.name);
      if (classes.isEmpty()) classes << QStringLiteral("hand");
      bool ok = false;
      className = QInputDialog::getItem(this, tr("Import masks"), tr("Class (a new name creates it)"), classes, 0,
                                        true, &ok);
      if (!ok || className.trimmed().isEmpty()) return;
      labels = QInputDialog::getText(
          this, tr("Import masks"),
          tr("Which pixels are '%1'?\nEmpty for 0/non-zero masks. For label images (ilastik, CVAT, "
             "Pascal VOC):\n%2")
              .arg(className.trimmed(), QString::fromLatin1(imaging::maskValuesHelp())),
          QLineEdit::Normal, {}, &ok);
      if (!ok) return;
      break;
    }
    case ImportKind::Coco:
      path = QFileDialog::getOpenFileName(this, tr("Import COCO JSON"), {}, tr("JSON (*.json)"));
      break;
    case ImportKind::Labelme:
      path = QFileDialog::getOpenFileName(this, tr("Import labelme JSON"), {}, tr("JSON (*.json)"));
      break;
  }
  if (path.isEmpty()) return;
  QString error;
  if (!startImport(kind, path, className.trimmed(), labels, &error)) QMessageBox::warning(this, tr("Import"), error);
}

api::Job* MainWindow::startImport(ImportKind kind, const QString& path, const QString& className,
                                  const QString& labels, QString* error) {
  const QString project = m_host.projectPath();
  if (project.isEmpty()) {
    if (error) *error = tr("open or create a project first (File menu), then import into it");
    statusBar()->showMessage(tr("open or create a project first, then import"), 8000);
    return nullptr;
  }
#ifdef HANDEYE_HAVE_INTERCHANGE
  const QString titles[] = {tr("Import images"), tr("Import masks"), tr("Import COCO"), tr("Import labelme")};
  const QString title = titles[static_cast<int>(kind)];
  auto summary = std::make_shared<QString>();
  auto warnings = std::make_shared<QStringList>();  // logged on the GUI thread afterwards
  const std::filesystem::path source = path.toStdString();
  const std::string cls = className.toStdString();
  auto values = imaging::parseMaskValues(labels.toStdString());
  if (!values) {
    if (error) *error = QString::fromStdString(values.message());
    statusBar()->showMessage(QString::fromStdString(values.message()), 8000);
    return nullptr;
  }
  api::Job* job = m_host.jobs()->start(title, [kind, project, source, cls, values = values.value(), summary,
                                               warnings](api::Job& job) -> QString {
    auto opened = project::Project::open(project.toStdString());
    if (!opened) return QString::fromStdString(opened.error().message);
    project::Project& p = **opened;
    const interchange::Progress progress = [&job](const std::string&, int done, int total) {
      job.setProgress(done, total);
    };
    if (kind == ImportKind::Images) {
      std::vector<interchange::SamePixels> same;
      auto n = interchange::importImages(p, source, project::Role::Train, progress, &same);
      if (!n) return QString::fromStdString(n.error().message);
      *summary = tr("imported %n image(s) as train", nullptr, n.value());
      if (!same.empty()) *summary += tr("; %n not imported (same pixels as an image already in the project)", nullptr,
                                        int(same.size()));
      return {};
    }
    Result<interchange::MaskImport> done = kind == ImportKind::Masks ? interchange::importMasks(p, source, cls, progress, values)
                                           : kind == ImportKind::Coco ? interchange::importCoco(p, source, cls, progress)
                                                                      : interchange::importLabelme(p, source, cls, progress);
    if (!done) return QString::fromStdString(done.error().message);
    *summary = tr("imported %n mask(s)", nullptr, done->imported);
    if (!done->skipped.empty()) *summary += tr(", %n skipped (no image of that name)", nullptr, int(done->skipped.size()));
    if (!done->warnings.empty()) *summary += tr(", %n warning(s) (see the log)", nullptr, int(done->warnings.size()));
    for (const auto& w : done->warnings) *warnings << QString::fromStdString(w);
    return {};
  });
  connect(job, &api::Job::finished, this, [this, summary, warnings, title](bool ok, const QString& message) {
    for (const QString& w : *warnings) m_host.log(QStringLiteral("import: ") + w);
    // After the host's "<job> finished": the figures, and every page re-reads the project.
    statusBar()->showMessage(ok ? *summary : tr("%1: %2").arg(title, message), 10000);
    if (ok) emit m_host.projectContentChanged();
  });
  return job;
#else
  (void)kind;
  (void)path;
  (void)className;
  if (error) *error = tr("this build has no import (core/interchange was not built)");
  return nullptr;
#endif
}

QString MainWindow::dropPaths(const QStringList& paths) {
  QStringList images, folders, jsons, projects, other;
  for (const QString& path : paths) {
    const QFileInfo info(path);
    const QString suffix = info.suffix().toLower();
    if (info.isDir()) folders << info.absoluteFilePath();
    else if (suffix == QLatin1String("handeye")) projects << info.absoluteFilePath();
    else if (suffix == QLatin1String("json")) jsons << info.absoluteFilePath();
    else if (imaging::isImageExtension(suffix.toStdString())) images << info.absoluteFilePath();
    else other << info.fileName();
  }
  QString message;
  const auto say = [&message, this](const QString& m) {
    message = m;
    statusBar()->showMessage(m, 10000);
  };
  if (!other.isEmpty()) {
    say(tr("cannot import '%1': not a folder, an image, a JSON file or a project").arg(other.join("', '")));
    return message;
  }
  if (!projects.isEmpty()) {
    QString error;
    if (!openProject(projects.first(), &error)) say(error);
    else message = tr("opened %1").arg(projects.first());
    return message;
  }
  if (m_host.projectPath().isEmpty()) {
    say(tr("open or create a project first, then drop images on it"));
    return message;
  }
  int started = 0;
  for (const QString& dir : folders)
    if (startImport(ImportKind::Images, dir)) ++started;
  if (!images.isEmpty()) {
    // Loose image files: imported as the folder of links to them (names kept).
    auto staging = std::make_shared<QTemporaryDir>();
    if (!staging->isValid()) {
      say(tr("cannot stage the dropped images: %1").arg(staging->errorString()));
      return message;
    }
    for (const QString& f : images) {
      std::error_code ec;
      std::filesystem::create_symlink(f.toStdString(),
                                      (staging->path() + '/' + QFileInfo(f).fileName()).toStdString(), ec);
      if (ec) {
        say(tr("cannot stage '%1': %2").arg(f, QString::fromStdString(ec.message())));
        return message;
      }
    }
    if (api::Job* job = startImport(ImportKind::Images, staging->path())) {
      ++started;
      connect(job, &api::Job::finished, this, [staging] {});  // keeps the links until the job ends
    }
  }
  for (const QString& file : jsons) {
    QFile f(file);
    QJsonParseError parseError{};
    const QJsonDocument doc = f.open(QIODevice::ReadOnly) ? QJsonDocument::fromJson(f.readAll(), &parseError)
                                                           : QJsonDocument();
    const QJsonObject o = doc.object();
    if (o.contains(QStringLiteral("annotations")) && o.contains(QStringLiteral("images"))) {
      if (startImport(ImportKind::Coco, file)) ++started;
    } else if (o.contains(QStringLiteral("shapes"))) {
      if (startImport(ImportKind::Labelme, file)) ++started;
    } else {
      say(tr("'%1' is neither COCO (images, annotations) nor labelme (shapes) JSON").arg(QFileInfo(file).fileName()));
      return message;
    }
  }
  if (message.isEmpty()) message = tr("importing %n item(s)...", nullptr, started);
  return message;
}

void MainWindow::dragEnterEvent(QDragEnterEvent* event) {
  if (!event->mimeData()->hasUrls()) return;
  for (const QUrl& url : event->mimeData()->urls())
    if (!url.isLocalFile()) return;
  event->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* event) {
  QStringList paths;
  for (const QUrl& url : event->mimeData()->urls())
    if (url.isLocalFile()) paths << url.toLocalFile();
  if (paths.isEmpty()) return;
  event->acceptProposedAction();
  dropPaths(paths);
}

void MainWindow::showPluginsDialog() {
  QDialog* dialog = createPluginsDialog();
  dialog->exec();
  delete dialog;
}

QDialog* MainWindow::createPluginsDialog() {
  auto* dialog = new QDialog(this);
  dialog->setWindowTitle(tr("Plugins"));
  auto* v = new QVBoxLayout(dialog);
  auto* table = new QTableWidget(0, 4, dialog);
  table->setObjectName("pluginTable");
  table->setHorizontalHeaderLabels({tr("Plugin"), tr("Version"), tr("Status"), tr("File")});
  table->horizontalHeader()->setStretchLastSection(true);
  table->setEditTriggers(QAbstractItemView::NoEditTriggers);
  for (const LoadedPlugin& p : m_plugins.loaded()) {
    const int r = table->rowCount();
    table->insertRow(r);
    table->setItem(r, 0, new QTableWidgetItem(p.name + " (" + p.id + ")"));
    table->setItem(r, 1, new QTableWidgetItem(p.version));
    table->setItem(r, 2, new QTableWidgetItem(tr("loaded")));
    table->setItem(r, 3, new QTableWidgetItem(p.file));
  }
  for (const FailedPlugin& f : m_plugins.failed()) {
    const int r = table->rowCount();
    table->insertRow(r);
    table->setItem(r, 0, new QTableWidgetItem(QFileInfo(f.file).fileName()));
    table->setItem(r, 1, new QTableWidgetItem(QString()));
    auto* status = new QTableWidgetItem(tr("failed: %1").arg(f.reason));
    status->setForeground(QColor(176, 48, 48));
    table->setItem(r, 2, status);
    table->setItem(r, 3, new QTableWidgetItem(f.file));
  }
  table->resizeColumnsToContents();
  v->addWidget(table);
  auto* buttons = new QDialogButtonBox(QDialogButtonBox::Close, dialog);
  connect(buttons, &QDialogButtonBox::rejected, dialog, &QDialog::reject);
  v->addWidget(buttons);
  dialog->resize(900, 360);
  return dialog;
}

}  // namespace handeye::app
