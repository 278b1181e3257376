#include "labelsession.h"

#include <handeye/cgp/apply.h>
#include <handeye/cgp/genome.h>
#include <handeye/imaging/imaging.h>

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cctype>

namespace handeye::labeler {

using project::Id;

std::optional<cv::Scalar> parseColor(const std::string& hex) {
  if (hex.size() != 7 || hex[0] != '#') return std::nullopt;
  int v[3];
  for (int i = 0; i < 3; ++i) {
    const std::string part = hex.substr(1 + 2 * i, 2);
    if (!std::isxdigit(static_cast<unsigned char>(part[0])) ||
        !std::isxdigit(static_cast<unsigned char>(part[1])))
      return std::nullopt;
    v[i] = std::stoi(part, nullptr, 16);
  }
  return cv::Scalar(v[2], v[1], v[0]);  // BGR
}

Result<void> checkClassName(const std::string& name,
                            const std::vector<project::LabelClass>& classes, Id except) {
  const auto notSpace = [](unsigned char c) { return !std::isspace(c); };
  if (std::find_if(name.begin(), name.end(), notSpace) == name.end())
    return fail("class name is empty");
  for (const auto& c : classes)
    if (c.name == name && c.id != except) return fail("class name '" + name + "' is already used");
  return success();
}

LabelSession::LabelSession(QObject* parent) : QObject(parent) {
  m_autosave.setSingleShot(true);
  m_autosave.setInterval(400);
  connect(&m_autosave, &QTimer::timeout, this, &LabelSession::autosave);
}

LabelSession::~LabelSession() {
  if (m_unsaved) {
    // Nobody can show the error any more; it still goes to whoever listens.
    const auto r = flush();
    if (!r) emit error(QString::fromStdString(r.message()));
  }
}

QString LabelSession::projectPath() const {
  return m_project ? QString::fromStdString(m_project->path().string()) : QString();
}

Result<void> LabelSession::open(const QString& path) {
  close();
  auto opened = project::Project::open(path.toStdString());
  if (!opened) return opened.error();
  m_project = std::move(opened.value());
  auto r = reload();
  if (!r) {
    m_project.reset();
    return r;
  }
  m_classId = m_classes.empty() ? 0 : m_classes.front().id;
  m_index = m_images.empty() ? -1 : 0;
  auto loaded = loadCurrent();
  emit listsChanged();
  emit currentChanged();
  if (!loaded) return loaded;
  return success();
}

void LabelSession::close() {
  if (!m_project) return;
  if (m_unsaved) {
    const auto r = flush();
    if (!r) emit error(QString::fromStdString(r.message()));
  }
  m_autosave.stop();
  m_project.reset();
  m_images.clear();
  m_classes.clear();
  m_index = -1;
  m_classId = 0;
  m_image.release();
  m_mask.release();
  m_prediction.release();
  setUnsaved(false);
  emit listsChanged();
  emit currentChanged();
}

Result<void> LabelSession::reload() {
  if (!m_project) return fail("no project is open");
  HANDEYE_TRY(images, m_project->images());
  HANDEYE_TRY(classes, m_project->classes());
  m_classes = std::move(classes.value());
  if (m_classId == 0 || std::none_of(m_classes.begin(), m_classes.end(),
                                     [&](const auto& c) { return c.id == m_classId; }))
    m_classId = m_classes.empty() ? 0 : m_classes.front().id;
  std::map<Id, int> latest;
  if (m_classId != 0) {
    HANDEYE_TRY(masks, m_project->latestMasks(m_classId));
    for (const auto& m : masks.value()) latest[m.imageId] = m.revision;
  }
  const Id current = currentImageId();
  m_images.clear();
  for (auto& info : images.value()) {
    ImageState s;
    s.revisions = latest.count(info.id) ? latest[info.id] : 0;
    s.info = std::move(info);
    m_images.push_back(std::move(s));
  }
  if (current != 0) {
    m_index = -1;
    for (std::size_t i = 0; i < m_images.size(); ++i)
      if (m_images[i].info.id == current) m_index = static_cast<int>(i);
  }
  emit listsChanged();
  return success();
}

Id LabelSession::currentImageId() const {
  return m_index >= 0 && m_index < static_cast<int>(m_images.size()) ? m_images[m_index].info.id
                                                                     : 0;
}

std::optional<project::LabelClass> LabelSession::currentClass() const {
  for (const auto& c : m_classes)
    if (c.id == m_classId) return c;
  return std::nullopt;
}

Result<void> LabelSession::loadCurrent() {
  m_image.release();
  m_mask.release();
  m_stored.release();
  m_others.clear();
  m_prediction.release();
  if (!m_project || m_index < 0) return success();
  const ImageState& s = m_images[m_index];
  HANDEYE_TRY(image, m_project->loadImage(s.info.id));
  HANDEYE_TRY(checked, checkImage(image.value(), s.info.name));
  m_image = image.value();
  if (m_classId != 0) {
    HANDEYE_TRY(mask, m_project->loadMask(s.info.id, m_classId));
    if (mask.value()) {
      HANDEYE_TRY(sized, checkMaskSize(*mask.value(), m_image.size(), s.info.name));
      m_mask = *mask.value();
    } else {
      m_mask = cv::Mat::zeros(m_image.size(), CV_8UC1);
    }
    m_stored = m_mask.clone();
  }
  // The other classes' latest masks of this image, for the all-classes overlay.
  for (const auto& c : m_classes) {
    if (c.id == m_classId) continue;
    HANDEYE_TRY(other, m_project->loadMask(s.info.id, c.id));
    if (other.value() && other.value()->size() == m_image.size()) m_others.push_back({c, *other.value()});
  }
  if (m_genomeJson) {
    auto r = computePrediction();
    if (!r) emit error(QString::fromStdString(r.message()));
  }
  return success();
}

Result<void> LabelSession::selectImage(int index) {
  if (!m_project) return fail("no project is open");
  if (index < 0 || index >= static_cast<int>(m_images.size()))
    return fail("image index " + std::to_string(index) + " is out of range");
  HANDEYE_TRY(flushed, flush());
  m_index = index;
  auto r = loadCurrent();
  emit currentChanged();
  emit predictionChanged();
  return r;
}

Result<void> LabelSession::selectClass(Id cls) {
  if (!m_project) return fail("no project is open");
  if (std::none_of(m_classes.begin(), m_classes.end(), [&](const auto& c) { return c.id == cls; }))
    return fail("class id " + std::to_string(cls) + " does not exist");
  HANDEYE_TRY(flushed, flush());
  m_classId = cls;
  HANDEYE_TRY(reloaded, reload());
  auto r = loadCurrent();
  emit currentChanged();
  return r;
}

int LabelSession::nextUnlabelled() const {
  const int n = static_cast<int>(m_images.size());
  for (int k = 1; k <= n; ++k) {
    const int i = ((m_index < 0 ? -1 : m_index) + k) % n;
    if (m_images[i].revisions == 0 && i != m_index) return i;
  }
  return -1;
}

void LabelSession::setEditing(bool editing) {
  m_editing = editing;
  if (!editing && m_saveAfterEdit) {
    m_saveAfterEdit = false;
    m_autosave.start();
  }
}

void LabelSession::maskEdited(cv::Rect dirty, const std::string& note) {
  if (m_mask.empty()) return;
  m_pendingNote = note;
  setUnsaved(true);
  m_autosave.start();
  emit maskChanged(toQRect(dirty & cv::Rect(0, 0, m_mask.cols, m_mask.rows)));
}

bool LabelSession::applyPatch(Id image, Id cls, const MaskPatch& patch, bool undo) {
  if (image != currentImageId() || cls != m_classId || m_mask.empty()) return false;
  if (!patch.empty() && (patch.rect & cv::Rect(0, 0, m_mask.cols, m_mask.rows)) != patch.rect)
    return false;
  const cv::Rect r = labeler::applyPatch(m_mask, patch, undo);
  maskEdited(r, undo ? "undo" : "redo");
  return true;
}

void LabelSession::setUnsaved(bool unsaved) {
  if (m_unsaved == unsaved) return;
  m_unsaved = unsaved;
  emit unsavedChanged(unsaved);
}

void LabelSession::autosave() {
  if (m_editing) {
    m_saveAfterEdit = true;
    return;
  }
  auto r = flush();
  if (!r) emit error(QString::fromStdString(r.message()));
}

Result<int> LabelSession::flush() {
  m_autosave.stop();
  if (!m_unsaved) return 0;
  if (!m_project || m_mask.empty() || m_classId == 0) {
    setUnsaved(false);
    return 0;
  }
  const Id image = currentImageId();
  // Only a mask that differs from the last stored revision becomes a revision (an undo
  // followed by a redo, or an edit painted back, stores nothing).
  if (!m_stored.empty() && m_stored.size() == m_mask.size() && cv::countNonZero(m_stored != m_mask) == 0) {
    setUnsaved(false);
    return 0;
  }
  // saveMask runs in one transaction of its own (project.h): a crash keeps the last whole save.
  auto info = m_project->saveMask(image, m_classId, m_mask, m_pendingNote.empty() ? "edit" : m_pendingNote);
  if (!info) return fail("saving the mask of '" + m_images[m_index].info.name + "' failed: " + info.message());
  setUnsaved(false);
  m_stored = m_mask.clone();
  m_images[m_index].revisions = info->revision;
  emit saved(info->revision);
  emit listsChanged();
  return info->revision;
}

Result<Id> LabelSession::addClass(const std::string& name, const std::string& color) {
  if (!m_project) return fail("no project is open");
  HANDEYE_TRY(valid, checkClassName(name, m_classes));
  if (!parseColor(color)) return fail("colour '" + color + "' is not #rrggbb");
  HANDEYE_TRY(flushed, flush());
  HANDEYE_TRY(id, m_project->addClass(name, color));
  HANDEYE_TRY(reloaded, reload());
  HANDEYE_TRY(selected, selectClass(id.value()));
  return id.value();
}

Result<void> LabelSession::renameClass(Id cls, const std::string& name) {
  if (!m_project) return fail("no project is open");
  HANDEYE_TRY(valid, checkClassName(name, m_classes, cls));
  HANDEYE_TRY(renamed, m_project->renameClass(cls, name));
  return reload();
}

Result<void> LabelSession::recolorClass(Id cls, const std::string& color) {
  if (!m_project) return fail("no project is open");
  if (!parseColor(color)) return fail("colour '" + color + "' is not #rrggbb");
  HANDEYE_TRY(recoloured, m_project->recolorClass(cls, color));
  HANDEYE_TRY(reloaded, reload());
  emit currentChanged();
  return success();
}

Result<int> LabelSession::maskCountOfClass(Id cls) {
  if (!m_project) return fail("no project is open");
  return m_project->maskCountOfClass(cls);
}

Result<void> LabelSession::deleteClass(Id cls) {
  if (!m_project) return fail("no project is open");
  if (cls == m_classId) {
    // The class's masks go away with it; a pending edit of it has nowhere to go.
    m_autosave.stop();
    setUnsaved(false);
  } else {
    HANDEYE_TRY(flushed, flush());
  }
  HANDEYE_TRY(deleted, m_project->deleteClass(cls));
  // reload() moves a current class that no longer exists to the first one left.
  HANDEYE_TRY(reloaded, reload());
  auto r = loadCurrent();
  emit currentChanged();
  return r;
}

Result<void> LabelSession::setRole(int index, project::Role role) {
  if (!m_project) return fail("no project is open");
  if (index < 0 || index >= static_cast<int>(m_images.size()))
    return fail("image index " + std::to_string(index) + " is out of range");
  HANDEYE_TRY(set, m_project->setRole(m_images[index].info.id, role));
  m_images[index].info.role = role;
  emit listsChanged();
  return success();
}

Result<std::vector<project::MaskInfo>> LabelSession::revisions() {
  if (!m_project || currentImageId() == 0 || m_classId == 0)
    return std::vector<project::MaskInfo>{};
  return m_project->maskRevisions(currentImageId(), m_classId);
}

Result<project::MaskInfo> LabelSession::restoreRevision(int revision) {
  if (!m_project || currentImageId() == 0 || m_classId == 0)
    return fail("no image and class are selected");
  HANDEYE_TRY(flushed, flush());
  HANDEYE_TRY(info, m_project->restoreMaskRevision(currentImageId(), m_classId, revision));
  m_images[m_index].revisions = info->revision;
  HANDEYE_TRY(loaded, loadCurrent());
  emit saved(info->revision);
  emit listsChanged();
  emit currentChanged();
  return info.value();
}

Result<void> LabelSession::loadGenome(const std::string& json, const QString& label) {
  HANDEYE_TRY(genome, cgp::fromJson(json));
  const auto previous = m_genomeJson;
  const auto previousLabel = m_genomeLabel;
  m_genomeJson = json;
  m_genomeLabel = label;
  auto r = computePrediction();
  if (!r) {
    m_genomeJson = previous;
    m_genomeLabel = previousLabel;
    auto again = computePrediction();
    (void)again;
    return r;
  }
  emit predictionChanged();
  return success();
}

Result<void> LabelSession::loadGenomeArtefact(project::Id id) {
  if (!m_project) return fail("no project is open");
  HANDEYE_TRY(artefact, m_project->artefact(id));
  if (artefact->kind != "genome")
    return fail("artefact '" + artefact->name + "' is a '" + artefact->kind + "', not a genome");
  const std::string json(artefact->data.begin(), artefact->data.end());
  auto r = loadGenome(json, QString::fromStdString(artefact->name));
  if (!r) return fail("genome '" + artefact->name + "': " + r.message());
  return success();
}

void LabelSession::clearGenome() {
  m_genomeJson.reset();
  m_genomeLabel.clear();
  m_prediction.release();
  emit predictionChanged();
}

Result<void> LabelSession::computePrediction() {
  m_prediction.release();
  if (!m_genomeJson || m_image.empty()) return success();
  HANDEYE_TRY(genome, cgp::fromJson(*m_genomeJson));
  // Same path as an exported filter (core/cgp apply.h), at the image's own size.
  auto applied = cgp::applyFilter(genome.value(), m_image, cv::Size());
  if (!applied)
    return fail("the filter failed on image '" + m_images[m_index].info.name + "': " + applied.message());
  m_prediction = applied->mask;
  return success();
}

}  // namespace handeye::labeler

// ---- import / export: everything goes through labelio.h (core/interchange) ----------------

#include "labelio.h"

namespace handeye::labeler {

namespace {
Result<int> withClass(project::Project* p, project::Id cls) {
  if (!p) return fail("no project is open");
  if (cls == 0) return fail("no label class is selected; add one first");
  return 0;
}
}  // namespace

Result<ImportSummary> LabelSession::importMaskFolder(const QString& dir, const QString& labels) {
  HANDEYE_TRY(ok, withClass(m_project.get(), m_classId));
  HANDEYE_TRY(flushed, flush());
  HANDEYE_TRY(n, labeler::importMaskFolder(*m_project, m_classId, dir.toStdString(), labels.toStdString()));
  HANDEYE_TRY(reloaded, reload());
  HANDEYE_TRY(loaded, loadCurrent());
  emit currentChanged();
  return std::move(n.value());
}

Result<ImportSummary> LabelSession::importLabelme(const QString& file) {
  HANDEYE_TRY(ok, withClass(m_project.get(), m_classId));
  HANDEYE_TRY(flushed, flush());
  HANDEYE_TRY(n, importLabelmeFile(*m_project, m_classId, file.toStdString()));
  HANDEYE_TRY(reloaded, reload());
  HANDEYE_TRY(loaded, loadCurrent());
  emit currentChanged();
  return std::move(n.value());
}

Result<ImportSummary> LabelSession::importCoco(const QString& file) {
  HANDEYE_TRY(ok, withClass(m_project.get(), m_classId));
  HANDEYE_TRY(flushed, flush());
  HANDEYE_TRY(n, importCocoFile(*m_project, m_classId, file.toStdString()));
  HANDEYE_TRY(reloaded, reload());
  HANDEYE_TRY(loaded, loadCurrent());
  emit currentChanged();
  return std::move(n.value());
}

Result<int> LabelSession::exportMaskFolder(const QString& dir) {
  HANDEYE_TRY(ok, withClass(m_project.get(), m_classId));
  HANDEYE_TRY(flushed, flush());
  return labeler::exportMaskFolder(*m_project, m_classId, dir.toStdString());
}

Result<int> LabelSession::exportCoco(const QString& file) {
  HANDEYE_TRY(ok, withClass(m_project.get(), m_classId));
  HANDEYE_TRY(flushed, flush());
  return exportCocoFile(*m_project, m_classId, file.toStdString());
}

}  // namespace handeye::labeler
