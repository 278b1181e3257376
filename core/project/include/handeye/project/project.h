#pragma once
// The handeye project database: one SQLite file (*.handeye) per project, WAL mode, forward-only
// migrations, content-addressed lossless images, append-only mask revisions. All SQL of handeye
// lives behind this header (DESIGN.md). No Qt.

#include <handeye/common/result.h>
#include <handeye/project/meshstore.h>
#include <handeye/project/locstore.h>
#include <handeye/project/runstore.h>

#include <opencv2/core.hpp>

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

struct sqlite3;

namespace handeye::project {

/// The role an image plays in training: CGP-IP selects on train, scores validation (paper III.D).
enum class Role { Train, Validation, Unused };
/// "train", "validation" or "unused".
const char* roleName(Role role);
/// Parses a role name; std::nullopt for anything else.
std::optional<Role> parseRole(const std::string& name);

struct ImageInfo {
  Id id = 0;
  std::string name;     ///< file stem or user-given name, unique within the project
  std::string hash;     ///< SHA-256 hex of the decoded pixels (with size and type)
  int width = 0;
  int height = 0;
  int channels = 0;     ///< 1 (grey) or 3 (BGR)
  Role role = Role::Train;
  std::string created;  ///< ISO 8601 UTC
};

struct LabelClass {
  Id id = 0;
  std::string name;
  std::string color;  ///< "#rrggbb"
};

struct MaskInfo {
  Id id = 0;
  Id imageId = 0;
  Id classId = 0;
  int revision = 0;     ///< 1, 2, 3 ... per (image, class); never rewritten
  std::string created;
  std::string note;     ///< e.g. "brush", "import", "restore of revision 3"
  int foreground = 0;   ///< number of non-zero pixels
};

struct Artefact {
  Id id = 0;
  std::string kind;      ///< e.g. "cgp-export", "genome"
  std::string name;
  std::string metaJson;  ///< free-form JSON describing the artefact
  std::vector<std::uint8_t> data;
  std::string created;
};

/// What Project::backup wrote.
struct BackupInfo {
  std::filesystem::path file;   ///< the copy (OUT)
  std::int64_t bytes = 0;       ///< its size
  int pages = 0;                ///< database pages copied
};

/// An open project file. Not thread-safe: use one Project per thread (SQLite WAL lets several
/// connections, in this or other processes, read while one writes).
class Project {
 public:
  /// Schema version this build writes; files with a larger user_version are refused untouched.
  static constexpr int kSchemaVersion = 5;

  /// Creates a new project file; fails if the file exists or the folder is not writable.
  static Result<std::unique_ptr<Project>> create(const std::filesystem::path& file);
  /// Opens an existing project, migrating an older schema forward (one transaction per step).
  /// Refuses (and leaves byte-identical) a missing file, a non-SQLite file, a file failing
  /// `PRAGMA quick_check`, and a file from a newer schema ("... schema 7, this build reads up to 2").
  /// The file is inspected through a read-only connection before anything is written.
  /// readOnly = true opens with SQLITE_OPEN_READONLY and never migrates (an older file then
  /// reads, but the run API reports the missing tables). It works on a read-only file; SQLite
  /// still needs the -shm index beside a WAL project, so a read-only folder without one fails
  /// with "... its folder is read-only and it has no -shm file ...". A read-only connection
  /// leaves the (empty) -wal / -shm side files behind when it closes; they are harmless.
  static Result<std::unique_ptr<Project>> open(const std::filesystem::path& file,
                                               bool readOnly = false);
  /// Closes the connection. A writable connection first checkpoints the WAL into the main file
  /// and truncates it (`PRAGMA wal_checkpoint(TRUNCATE)`, waiting at most 200 ms for readers),
  /// so the `.handeye` file alone holds every commit once the last writer has closed; a busy
  /// checkpoint is skipped, never an error. The last connection also removes the -wal / -shm.
  ~Project();
  Project(const Project&) = delete;
  Project& operator=(const Project&) = delete;

  /// The file this project was opened from.
  const std::filesystem::path& path() const;
  /// True when opened with readOnly = true: every write API then fails with a message.
  bool readOnly() const;
  /// PRAGMA user_version of the file.
  int schemaVersion() const;
  /// Runs PRAGMA integrity_check; "ok" or the first problems found.
  Result<std::string> integrityCheck();
  /// PRAGMA journal_mode ("wal").
  Result<std::string> journalMode();

  /// Writes a consistent copy of the project to `out` with SQLite's online backup API: one read
  /// transaction copies every committed page (other connections, in this or other processes,
  /// keep writing meanwhile), into a temporary file beside `out` that is checked
  /// (`quick_check`), switched to journal mode DELETE (a single self-contained file: no -wal
  /// needed, opens read-only even on read-only media), synced and renamed to `out`.
  /// Refuses an existing `out` unless `replace` is true, `out` being the project itself, a
  /// missing or read-only folder; on any failure nothing is left at `out` or beside it.
  Result<BackupInfo> backup(const std::filesystem::path& out, bool replace = false);

  /// Runs fn inside one transaction (nested calls join the outer one); rolls back when fn
  /// returns an error or throws. The outer level is BEGIN IMMEDIATE (waits up to 5 s for another
  /// writer); a nested level is a SAVEPOINT, so a failed nested call undoes only its own part.
  Result<void> transaction(const std::function<Result<void>()>& fn);

  // ---- images ----
  /// Stores an 8-bit grey or BGR image losslessly (PNG). The same pixels stored twice give the
  /// same id (content hash) and update nothing. A name already used by other pixels is an error.
  /// Refuses empty images and images larger than 8192x8192.
  Result<Id> addImage(const std::string& name, const cv::Mat& image, Role role = Role::Train);
  /// All images, in insertion order.
  Result<std::vector<ImageInfo>> images();
  /// One image's metadata; "image 42 does not exist" for an unknown id.
  Result<ImageInfo> image(Id id);
  /// The image with this name, std::nullopt when there is none.
  Result<std::optional<ImageInfo>> imageByName(const std::string& name);
  /// Decodes the stored image (8-bit, 1 or 3 channels, BGR).
  Result<cv::Mat> loadImage(Id id);
  /// Changes an image's train / validation / unused role (metadata, updated in place).
  Result<void> setRole(Id image, Role role);

  // ---- label classes ----
  /// Adds a class; empty or duplicate names are refused ("class name 'hand' is already used").
  Result<Id> addClass(const std::string& name, const std::string& color = "#ff0000");
  /// Renames a class; empty, duplicate names and unknown ids are refused.
  Result<void> renameClass(Id id, const std::string& name);
  /// Changes a class's colour ("#rrggbb", stored lower-case).
  Result<void> recolorClass(Id id, const std::string& color);
  /// Number of mask revisions (all images) that deleting the class would remove.
  Result<int> maskCountOfClass(Id id);
  /// Deletes the class and all its mask revisions in one transaction.
  Result<void> deleteClass(Id id);
  /// All classes, in insertion order.
  Result<std::vector<LabelClass>> classes();
  /// The class with this name, std::nullopt when there is none.
  Result<std::optional<LabelClass>> classByName(const std::string& name);

  // ---- masks ----
  /// Appends a new revision of the mask of (image, class); non-zero pixels are foreground and
  /// are stored as 255. The mask must be 8-bit single-channel and the size of its image.
  /// (Stored as a 1-bit PNG; loadMask decodes it to CV_8UC1 0/255. Revisions are never updated.)
  Result<MaskInfo> saveMask(Id image, Id cls, const cv::Mat& mask, const std::string& note = {});
  /// The latest revision (revision <= 0) or the given one; std::nullopt when none exists.
  Result<std::optional<cv::Mat>> loadMask(Id image, Id cls, int revision = 0);
  /// All revisions of (image, class), oldest first.
  Result<std::vector<MaskInfo>> maskRevisions(Id image, Id cls);
  /// The latest revision of every image that has a mask of the class.
  Result<std::vector<MaskInfo>> latestMasks(Id cls);
  /// Appends a copy of an older revision as the newest one (nothing is overwritten).
  Result<MaskInfo> restoreMaskRevision(Id image, Id cls, int revision);

  // ---- artefacts ----
  /// Stores an artefact; kind and name must be non-empty and metaJson valid JSON ("" = "{}").
  Result<Id> addArtefact(const std::string& kind, const std::string& name,
                         const std::vector<std::uint8_t>& data, const std::string& metaJson = "{}");
  /// Artefacts (without data) of one kind, or all when kind is empty, newest first.
  Result<std::vector<Artefact>> artefacts(const std::string& kind = {});
  /// One artefact with its data; "artefact 42 does not exist" for an unknown id.
  Result<Artefact> artefact(Id id);

  // ---- evolution runs ----
  // These forward to RunStore (runstore.h), which owns the run tables; new code can use
  // runStore() directly.
  /// The store of this project's evolution runs.
  RunStore runStore() { return RunStore(*this); }
  /// The store of this project's mesh recordings, meshes and evaluations.
  MeshStore meshStore() { return MeshStore(*this); }
  /// The store of this project's localization datasets, models and evaluations.
  LocalizationStore locStore() { return LocalizationStore(*this); }
  /// Inserts a run (id, created, updated are set here; an empty status means "running").
  Result<Id> createRun(const RunRecord& run);
  /// Sets status (one of RunRecord::status's values) and `updated`; an empty resultJson keeps the
  /// stored result. The run row is the only run row ever updated; stats, bests and checkpoints
  /// are insert-only. Unknown run: "run 42 does not exist".
  Result<void> setRunStatus(Id run, const std::string& status, const std::string& resultJson = {});
  /// All runs, oldest first.
  Result<std::vector<RunRecord>> runs();
  /// One run; "run 42 does not exist" for an unknown id.
  Result<RunRecord> run(Id id);
  /// Stores one epoch (stats, new bests, checkpoint) in one transaction.
  Result<void> writeEpoch(Id run, const EpochWrite& epoch);
  /// Stats with rowId > afterRowId, in insertion order (for incremental polling).
  Result<std::vector<GenerationStat>> generationStats(Id run, std::int64_t afterRowId = 0);
  /// New bests with rowId > afterRowId, oldest first.
  Result<std::vector<BestRecord>> bests(Id run, std::int64_t afterRowId = 0);
  Result<std::optional<Checkpoint>> latestCheckpoint(Id run);

  /// The raw connection, for core/project's own tests only.
  sqlite3* handle();

 private:
  struct Impl;
  explicit Project(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> m;
};

/// SHA-256 of bytes as 64 lower-case hex digits.
std::string sha256Hex(const void* data, std::size_t size);

}  // namespace handeye::project
