#pragma once
// The labeler's headless state: one open project, the current image and class, the mask being
// edited and its autosave. The page is a thin view of it; tests drive it without widgets.
// QtCore only (QObject signals, a QTimer for the autosave debounce).

#include "labelio.h"
#include "maskedit.h"

#include <handeye/common/result.h>
#include <handeye/project/project.h>

#include <QObject>
#include <QRect>
#include <QString>
#include <QTimer>

#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace handeye::labeler {

/// Converts between OpenCV and Qt rectangles.
inline QRect toQRect(const cv::Rect& r) { return QRect(r.x, r.y, r.width, r.height); }
inline cv::Rect toCvRect(const QRect& r) { return cv::Rect(r.x(), r.y(), r.width(), r.height()); }

/// Parses "#rrggbb"; std::nullopt for anything else.
std::optional<cv::Scalar> parseColor(const std::string& hex);
/// Checks a class name: non-empty after trimming, not used by another class of `classes`.
Result<void> checkClassName(const std::string& name,
                            const std::vector<project::LabelClass>& classes,
                            project::Id except = 0);

/// What the page shows about one image in its strip.
struct ImageState {
  project::ImageInfo info;
  int revisions = 0;  ///< latest revision of the current class's mask, 0 = no mask
};

class LabelSession : public QObject {
  Q_OBJECT
 public:
  /// An empty session; open() a project next.
  explicit LabelSession(QObject* parent = nullptr);
  /// Saves pending changes (errors are reported through error()).
  ~LabelSession() override;

  /// Saves pending changes of the previous project, then opens `path` and selects its first
  /// image and class. On failure the previous project is closed and the session is empty.
  Result<void> open(const QString& path);
  /// Saves pending changes and closes the project.
  void close();
  /// Whether a project is open.
  bool isOpen() const { return m_project != nullptr; }
  /// The open project (nullptr when none).
  project::Project* project() { return m_project.get(); }
  /// Path of the open project, empty when none.
  QString projectPath() const;

  /// Re-reads images and classes (after an import, or another writer).
  Result<void> reload();
  /// Images with their label state for the current class, in project order.
  const std::vector<ImageState>& images() const { return m_images; }
  /// Label classes in project order.
  const std::vector<project::LabelClass>& classes() const { return m_classes; }
  /// Index into images() of the current image, -1 when none.
  int currentIndex() const { return m_index; }
  /// Id of the current image, 0 when none.
  project::Id currentImageId() const;
  /// Id of the current class, 0 when none.
  project::Id currentClassId() const { return m_classId; }
  /// The current class, std::nullopt when none.
  std::optional<project::LabelClass> currentClass() const;

  /// Saves pending changes, then loads image `index` and its latest mask of the current class.
  Result<void> selectImage(int index);
  /// Saves pending changes, then switches the class being edited.
  Result<void> selectClass(project::Id cls);

  /// The current image (8-bit grey or BGR); empty when none.
  const cv::Mat& image() const { return m_image; }
  /// The mask being edited (CV_8UC1, 0/255, image size); tools draw into it directly and then
  /// report the change with maskEdited(). Empty when no image or class is selected.
  cv::Mat& mask() { return m_mask; }
  const cv::Mat& mask() const { return m_mask; }

  /// The latest masks of the other classes on the current image (class, mask), in class order;
  /// the page shows them under the current class's mask.
  const std::vector<std::pair<project::LabelClass, cv::Mat>>& otherMasks() const { return m_others; }
  /// Index of the next image after the current one (wrapping) without a mask of the current
  /// class, -1 when every image has one.
  int nextUnlabelled() const;

  /// Whether an edit (a stroke) is in progress; autosave waits until it ends.
  void setEditing(bool editing);
  /// Reports a finished change of mask() inside `dirty`: marks it unsaved and (re)starts the
  /// autosave timer. Emits maskChanged.
  void maskEdited(cv::Rect dirty, const std::string& note);
  /// Applies an undo / redo patch to the mask of (image, cls) when it is the current one;
  /// returns false (nothing done) otherwise.
  bool applyPatch(project::Id image, project::Id cls, const MaskPatch& patch, bool undo);

  /// True while changes are not yet in the project.
  bool hasUnsavedChanges() const { return m_unsaved; }
  /// Saves pending changes now as a new revision (one transaction) when the mask differs from
  /// the last stored revision. Returns the revision saved, 0 when there was nothing to save.
  Result<int> flush();
  /// Debounce of the autosave after an edit ends (default 400 ms).
  void setAutosaveDelay(int ms) { m_autosave.setInterval(ms); }

  // ---- classes ----
  /// Adds a class (empty or duplicate names refused, nothing changed) and selects it.
  Result<project::Id> addClass(const std::string& name, const std::string& color);
  Result<void> renameClass(project::Id cls, const std::string& name);
  Result<void> recolorClass(project::Id cls, const std::string& color);
  /// Number of mask revisions deleting the class removes.
  Result<int> maskCountOfClass(project::Id cls);
  /// Deletes the class and its masks (pending edits of it are dropped).
  Result<void> deleteClass(project::Id cls);

  /// Sets the role of image `index`.
  Result<void> setRole(int index, project::Role role);

  // ---- revisions ----
  /// Revisions of the current (image, class), oldest first.
  Result<std::vector<project::MaskInfo>> revisions();
  /// Saves pending changes, appends a copy of `revision` as the newest and loads it.
  Result<project::MaskInfo> restoreRevision(int revision);

  // ---- filter prediction (read-only second layer) ----
  /// Loads a genome (handeye-cgp-genome JSON) and computes its prediction on the current image
  /// (and on every image selected later). Fails with the parser's message; keeps the old one.
  Result<void> loadGenome(const std::string& json, const QString& label);
  /// Loads the genome stored as project artefact `id` (kind "genome", data = genome JSON).
  /// Fails for a missing artefact, another kind, or JSON that does not parse.
  Result<void> loadGenomeArtefact(project::Id id);
  /// Drops the genome and its prediction.
  void clearGenome();
  /// Whether a genome is loaded.
  bool hasGenome() const { return m_genomeJson.has_value(); }
  /// Name of the loaded genome (artefact name or file), empty when none.
  QString genomeLabel() const { return m_genomeLabel; }
  /// The genome's prediction for the current image (CV_8UC1 0/255), empty when none.
  const cv::Mat& prediction() const { return m_prediction; }

  // ---- import / export (core/interchange) ----
  /// Imports a folder of PNG masks (matched to images by name) into the current class;
  /// `labels` as `project import-masks --values` reads them (empty: 0/non-zero masks).
  Result<ImportSummary> importMaskFolder(const QString& dir, const QString& labels = {});
  /// Imports a labelme JSON file (polygons) as a mask of the image it names, current class.
  Result<ImportSummary> importLabelme(const QString& file);
  /// Imports COCO JSON annotations of the current class.
  Result<ImportSummary> importCoco(const QString& file);
  /// Exports the latest masks of the current class as PNGs into `dir`.
  Result<int> exportMaskFolder(const QString& dir);
  /// Exports the latest masks of the current class as COCO JSON.
  Result<int> exportCoco(const QString& file);

 signals:
  /// The mask changed inside `rect` (image coordinates).
  void maskChanged(const QRect& rect);
  /// A different image, class or mask is shown (repaint everything).
  void currentChanged();
  /// Images (roles, label state) or classes changed.
  void listsChanged();
  /// A revision was stored.
  void saved(int revision);
  /// hasUnsavedChanges() changed.
  void unsavedChanged(bool unsaved);
  /// The prediction layer changed.
  void predictionChanged();
  /// An error the user should see (an autosave that failed).
  void error(const QString& message);

 private:
  Result<void> loadCurrent();
  Result<void> computePrediction();
  void setUnsaved(bool unsaved);
  void autosave();

  std::unique_ptr<project::Project> m_project;
  std::vector<ImageState> m_images;
  std::vector<project::LabelClass> m_classes;
  int m_index = -1;
  project::Id m_classId = 0;
  cv::Mat m_image;
  cv::Mat m_mask;
  cv::Mat m_stored;  ///< the mask as last stored (zeros when no revision exists)
  std::vector<std::pair<project::LabelClass, cv::Mat>> m_others;
  bool m_unsaved = false;
  bool m_editing = false;
  bool m_saveAfterEdit = false;
  std::string m_pendingNote;
  QTimer m_autosave;
  std::optional<std::string> m_genomeJson;
  QString m_genomeLabel;
  cv::Mat m_prediction;
};

}  // namespace handeye::labeler
