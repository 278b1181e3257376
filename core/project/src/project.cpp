#include <handeye/project/project.h>

#include "schema.h"
#include "sha256.h"
#include "statement.h"

#include <opencv2/imgcodecs.hpp>

#include <sqlite3.h>
#include <unistd.h>

#include <cctype>
#include <cstring>
#include <fstream>
#include <string_view>

namespace fs = std::filesystem;

namespace handeye::project {

using detail::exec;
using detail::Statement;

const char* roleName(Role role) {
  switch (role) {
    case Role::Train: return "train";
    case Role::Validation: return "validation";
    case Role::Unused: return "unused";
  }
  return "unused";
}

std::optional<Role> parseRole(const std::string& name) {
  if (name == "train") return Role::Train;
  if (name == "validation") return Role::Validation;
  if (name == "unused") return Role::Unused;
  return std::nullopt;
}

namespace {

// Masks are saved on every brush stroke: favour speed. They are stored as 1-bit (bilevel)
// greyscale PNGs at compression level 1, which decode to 0/255 8-bit masks: measured on a
// 1280x960 hand mask, 1.4 ms to encode and 3.5 KB, against 10 ms and 9.9 KB as 8-bit PNGs.
constexpr int kMaskPngCompression = 1;
// Images: level 1 as well. Measured on a 640x480 camera-like image: level 1 encodes in 26 ms to
// 337 KB, level 3 in 39 ms to 315 KB, level 6 in 134 ms to 295 KB; imports stay interactive.
constexpr int kImagePngCompression = 1;
constexpr int kMaxSide = 8192;
constexpr int kBusyTimeoutMs = 5000;

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using DbPtr = std::unique_ptr<sqlite3, DbCloser>;

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

std::string typeText(const cv::Mat& m) {
  const char* depth = "unknown-depth";
  switch (m.depth()) {
    case CV_8U: depth = "8-bit unsigned"; break;
    case CV_8S: depth = "8-bit signed"; break;
    case CV_16U: depth = "16-bit unsigned"; break;
    case CV_16S: depth = "16-bit signed"; break;
    case CV_32S: depth = "32-bit integer"; break;
    case CV_32F: depth = "32-bit float"; break;
    case CV_64F: depth = "64-bit float"; break;
    case CV_16F: depth = "16-bit float"; break;
  }
  return std::string(depth) + " with " + std::to_string(m.channels()) + " channel" +
         (m.channels() == 1 ? "" : "s");
}

// The content hash covers size and type as well as the pixels, so that a 2x8 and a 4x4 image
// of the same bytes differ.
std::string imageHash(const cv::Mat& image) {
  detail::Sha256 h;
  const std::string header = "handeye-image " + std::to_string(image.cols) + "x" +
                             std::to_string(image.rows) + "x" + std::to_string(image.channels()) +
                             " 8u\n";
  h.update(header.data(), header.size());
  const std::size_t rowBytes = std::size_t(image.cols) * image.elemSize();
  for (int y = 0; y < image.rows; ++y) h.update(image.ptr(y), rowBytes);
  return h.hex();
}

Result<std::vector<std::uint8_t>> encodePng(const cv::Mat& m, int level, const std::string& what,
                                            bool bilevel = false) {
  std::vector<std::uint8_t> png;
  std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, level};
  if (bilevel) params.insert(params.end(), {cv::IMWRITE_PNG_BILEVEL, 1});
  try {
    if (!cv::imencode(".png", m, png, params))
      return fail("cannot encode " + what + " as PNG");
  } catch (const cv::Exception& e) {
    return fail("cannot encode " + what + " as PNG: " + e.what());
  }
  return png;
}

Result<cv::Mat> decodePng(const std::vector<std::uint8_t>& png, const std::string& what) {
  cv::Mat m;
  try {
    m = cv::imdecode(png, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return fail(what + " does not decode: " + e.what());
  }
  if (m.empty()) return fail(what + " does not decode");
  return m;
}

bool validColor(const std::string& c) {
  if (c.size() != 7 || c[0] != '#') return false;
  for (std::size_t i = 1; i < c.size(); ++i)
    if (!std::isxdigit(static_cast<unsigned char>(c[i]))) return false;
  return true;
}

std::string lower(std::string s) {
  for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

std::string trimmed(const std::string& s) {
  const auto first = s.find_first_not_of(" \t\r\n");
  if (first == std::string::npos) return {};
  const auto last = s.find_last_not_of(" \t\r\n");
  return s.substr(first, last - first + 1);
}

Result<std::string> pragmaText(sqlite3* db, const char* pragma, const std::string& context) {
  HANDEYE_TRY(stmt, Statement::prepare(db, pragma, context));
  HANDEYE_TRY(row, stmt->step());
  if (!*row) return fail(context + ": no result");
  return stmt->text(0);
}

// ---- row readers ------------------------------------------------------------------------------

constexpr const char* kImageColumns =
    "SELECT id, name, hash, width, height, channels, role, created FROM images ";

ImageInfo readImage(const Statement& s) {
  ImageInfo i;
  i.id = s.int64(0);
  i.name = s.text(1);
  i.hash = s.text(2);
  i.width = s.int32(3);
  i.height = s.int32(4);
  i.channels = s.int32(5);
  i.role = parseRole(s.text(6)).value_or(Role::Unused);
  i.created = s.text(7);
  return i;
}

constexpr const char* kMaskColumns =
    "SELECT id, image_id, class_id, revision, created, note, foreground FROM masks ";

MaskInfo readMask(const Statement& s) {
  MaskInfo m;
  m.id = s.int64(0);
  m.imageId = s.int64(1);
  m.classId = s.int64(2);
  m.revision = s.int32(3);
  m.created = s.text(4);
  m.note = s.text(5);
  m.foreground = s.int32(6);
  return m;
}

Result<ImageInfo> imageById(sqlite3* db, Id id) {
  HANDEYE_TRY(s, Statement::prepare(db, std::string(kImageColumns) + "WHERE id = ?1",
                                     "cannot read image " + std::to_string(id)));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("image " + std::to_string(id) + " does not exist");
  return readImage(*s);
}

Result<LabelClass> classById(sqlite3* db, Id id) {
  HANDEYE_TRY(s, Statement::prepare(db, "SELECT id, name, color FROM label_classes WHERE id = ?1",
                                     "cannot read class " + std::to_string(id)));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("class " + std::to_string(id) + " does not exist");
  return LabelClass{s->int64(0), s->text(1), s->text(2)};
}

Result<int> nextRevision(sqlite3* db, Id image, Id cls) {
  HANDEYE_TRY(s, Statement::prepare(
                     db,
                     "SELECT coalesce(max(revision), 0) + 1 FROM masks "
                     "WHERE image_id = ?1 AND class_id = ?2",
                     "cannot read mask revisions"));
  s->bind(1, image).bind(2, cls);
  HANDEYE_TRY(row, s->step());
  return s->int32(0);
}

Result<MaskInfo> insertMask(sqlite3* db, Id image, Id cls, int revision,
                            const std::vector<std::uint8_t>& png, int foreground,
                            const std::string& note) {
  HANDEYE_TRY(s, Statement::prepare(
                     db,
                     "INSERT INTO masks (image_id, class_id, revision, png, foreground, note) "
                     "VALUES (?1, ?2, ?3, ?4, ?5, ?6) RETURNING id, created",
                     "cannot save mask"));
  s->bind(1, image).bind(2, cls).bind(3, revision).bindBlob(4, png.data(), png.size());
  s->bind(5, foreground).bind(6, note);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("cannot save mask: no row inserted");
  MaskInfo info;
  info.id = s->int64(0);
  info.created = s->text(1);
  info.imageId = image;
  info.classId = cls;
  info.revision = revision;
  info.note = note;
  info.foreground = foreground;
  HANDEYE_TRY(done, s->run());
  return info;
}

// Sets the per-connection pragmas of a writable connection. WAL lets readers (the GUI, other
// processes) read while one writer writes; synchronous=NORMAL in WAL mode loses no committed
// transaction when the process dies, only (possibly) the last ones on power loss.
Result<void> configureWritable(sqlite3* db, const fs::path& file) {
  sqlite3_busy_timeout(db, kBusyTimeoutMs);
  sqlite3_extended_result_codes(db, 1);
  const std::string context = "cannot configure project " + quoted(file);
  HANDEYE_TRY(fk, exec(db, "PRAGMA foreign_keys = ON", context));
  HANDEYE_TRY(mode, pragmaText(db, "PRAGMA journal_mode = WAL", context));
  if (lower(*mode) != "wal")
    return fail("project " + quoted(file) + " cannot use WAL mode (journal mode stays '" + *mode +
                "')");
  HANDEYE_TRY(sync, exec(db, "PRAGMA synchronous = NORMAL", context));
  return success();
}

// Inspects an existing file without writing to it: a read-only connection never changes the
// main file (SQLite may create the -shm / -wal side files of a WAL database; see inspect()).
Result<DbPtr> inspectFile(const fs::path& file, int& version) {
  const std::string name = quoted(file);
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  if (!fs::exists(st)) return fail("project " + name + " does not exist");
  if (fs::is_directory(st)) return fail(name + " is not a handeye project (it is a folder)");

  // A zero-byte file is a valid empty database to SQLite; sniff the header ourselves.
  {
    std::ifstream in(file, std::ios::binary);
    if (!in) return fail("cannot read project " + name + ": " + std::strerror(errno));
    char header[16] = {};
    in.read(header, sizeof header);
    if (in.gcount() == 0) return fail(name + " is not a handeye project (the file is empty)");
    if (in.gcount() < 16 || std::memcmp(header, "SQLite format 3", 16) != 0)
      return fail(name + " is not a handeye project (it is not an SQLite database)");
  }

  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(file.c_str(), &raw, SQLITE_OPEN_READONLY | SQLITE_OPEN_NOMUTEX,
                                 nullptr);
  DbPtr db(raw);
  if (rc != SQLITE_OK)
    return fail("cannot open project " + name + ": " +
                (raw ? sqlite3_errmsg(raw) : "out of memory"));
  sqlite3_busy_timeout(db.get(), kBusyTimeoutMs);
  sqlite3_extended_result_codes(db.get(), 1);

  // Classifies a failure of the first reads: corruption vs. a foreign file vs. an environment
  // problem such as a WAL file in a read-only folder.
  auto failure = [&](const std::string& what) -> Error {
    const int code = sqlite3_errcode(db.get()) & 0xff;
    const std::string msg = sqlite3_errmsg(db.get());
    if (code == SQLITE_NOTADB) return fail(name + " is not a handeye project (" + msg + ")");
    if (code == SQLITE_CORRUPT) return fail("project " + name + " is corrupt: " + msg);
    // SQLite reads a WAL database only through its -shm index, which it must create when it is
    // missing: impossible in a read-only folder (immutable=1 would skip locking, unsafe while
    // another process writes, so it is not used).
    if (code == SQLITE_CANTOPEN || code == SQLITE_READONLY)
      return fail("cannot read project " + name +
                  ": its folder is read-only and it has no -shm file, which SQLite needs to read "
                  "a WAL database; copy the project to a writable folder (" + msg + ")");
    if (code == SQLITE_BUSY) return fail("project " + name + " is locked by another process");
    return fail("cannot read project " + name + " (" + what + "): " + msg);
  };

  std::int64_t appId = 0;
  {
    auto s = Statement::prepare(db.get(), "PRAGMA application_id", "");
    if (!s.ok()) return failure("application id");
    auto row = s->step();
    if (!row.ok() || !*row) return failure("application id");
    appId = s->int64(0);
  }
  if (appId != detail::kApplicationId) {
    char hex[16];
    std::snprintf(hex, sizeof hex, "0x%08x", static_cast<unsigned>(appId));
    char ours[16];
    std::snprintf(ours, sizeof ours, "0x%08x", static_cast<unsigned>(detail::kApplicationId));
    return fail(name + " is not a handeye project (an SQLite database with application id " +
                hex + ", not " + ours + ")");
  }
  {
    auto s = Statement::prepare(db.get(), "PRAGMA quick_check(1)", "");
    if (!s.ok()) return failure("quick check");
    auto row = s->step();
    if (!row.ok()) {
      const int code = sqlite3_errcode(db.get()) & 0xff;
      if (code == SQLITE_CORRUPT || code == SQLITE_NOTADB)
        return fail("project " + name + " is corrupt: " + sqlite3_errmsg(db.get()));
      return failure("quick check");
    }
    const std::string first = *row ? s->text(0) : "no result";
    if (first != "ok") {
      const std::string line = first.substr(0, first.find('\n'));
      return fail("project " + name + " is corrupt: " + line);
    }
  }
  {
    auto s = Statement::prepare(db.get(), "PRAGMA user_version", "");
    if (!s.ok()) return failure("schema version");
    auto row = s->step();
    if (!row.ok() || !*row) return failure("schema version");
    version = s->int32(0);
  }
  if (version > Project::kSchemaVersion)
    return fail("project " + name + " has schema version " + std::to_string(version) +
                "; this build reads up to " + std::to_string(Project::kSchemaVersion));
  if (version < 1)
    return fail("project " + name + " is corrupt: schema version " + std::to_string(version));
  return db;
}

fs::path sidecar(const fs::path& file, const char* suffix) {
  return fs::path(file.string() + suffix);
}

// A read-only connection to a WAL database creates an empty -wal and a -shm file and, unlike a
// writable one, does not remove them when it closes. When the file is refused, remove the side
// files this inspection created: only when they did not exist before and the -wal is empty, so
// nothing another connection uses or needs is touched. (A process that opens the same refused
// file within the same few milliseconds could lose its -shm; it would refuse the file as well.)
Result<DbPtr> inspect(const fs::path& file, int& version) {
  std::error_code ec;
  const fs::path wal = sidecar(file, "-wal");
  const fs::path shm = sidecar(file, "-shm");
  const bool hadWal = fs::exists(fs::symlink_status(wal, ec));
  const bool hadShm = fs::exists(fs::symlink_status(shm, ec));
  Result<DbPtr> db = inspectFile(file, version);
  if (!db.ok() && !hadWal && !hadShm && fs::is_regular_file(wal, ec) && fs::file_size(wal, ec) == 0 &&
      !ec) {
    fs::remove(wal, ec);
    fs::remove(shm, ec);
  }
  return db;
}

}  // namespace

// ---- Project ----------------------------------------------------------------------------------

struct Project::Impl {
  DbPtr db;
  fs::path path;
  bool readOnly = false;
  int depth = 0;  // transaction nesting: 0 = none, 1 = BEGIN, >1 = SAVEPOINTs

  sqlite3* h() const { return db.get(); }
  std::string name() const { return quoted(path); }

  Result<void> requireWritable(const std::string& action) const {
    if (readOnly) return fail(action + ": project " + name() + " is open read-only");
    return success();
  }
};

Project::Project(std::unique_ptr<Impl> impl) : m(std::move(impl)) {}

// SQLite checkpoints and removes the -wal by itself only when the closing connection is the
// last one of the file; while a reader (the GUI, another command) keeps the project open, the
// latest commits would stay in the -wal, and a copy of the .handeye file alone would lose them.
// So a writable connection moves the WAL into the main file and truncates it before closing.
// A reader in the middle of a read transaction makes TRUNCATE wait: at most 200 ms, then the
// close goes on (the commits are safe in the -wal; the next checkpoint moves them).
Project::~Project() {
  if (!m || !m->db || m->readOnly) return;
  sqlite3* db = m->h();
  if (!sqlite3_get_autocommit(db)) return;  // never checkpoint under an open transaction
  sqlite3_busy_timeout(db, 200);
  sqlite3_wal_checkpoint_v2(db, nullptr, SQLITE_CHECKPOINT_TRUNCATE, nullptr, nullptr);
}

Result<std::unique_ptr<Project>> Project::create(const fs::path& file) {
  const std::string name = quoted(file);
  const std::string action = "cannot create project " + name;
  std::error_code ec;
  if (fs::exists(fs::symlink_status(file, ec)))
    return fail(action + ": the file already exists");
  fs::path folder = file.parent_path();
  if (folder.empty()) folder = ".";
  const fs::file_status st = fs::status(folder, ec);
  if (!fs::exists(st)) return fail(action + ": folder " + quoted(folder) + " does not exist");
  if (!fs::is_directory(st)) return fail(action + ": " + quoted(folder) + " is not a folder");
  // access() says yes to root for any folder; SQLite's own open below catches the rest.
  if (::access(folder.c_str(), W_OK) != 0)
    return fail(action + ": folder " + quoted(folder) + " is not writable");

  sqlite3* raw = nullptr;
  const int rc = sqlite3_open_v2(
      file.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE | SQLITE_OPEN_NOMUTEX, nullptr);
  DbPtr db(raw);
  auto removeFiles = [&] {
    db.reset();
    std::error_code ignored;
    fs::remove(file, ignored);
    fs::remove(sidecar(file, "-wal"), ignored);
    fs::remove(sidecar(file, "-shm"), ignored);
  };
  if (rc != SQLITE_OK) {
    const std::string msg = raw ? sqlite3_errmsg(raw) : "out of memory";
    removeFiles();
    return fail(action + ": " + msg);
  }
  Result<void> ready = configureWritable(db.get(), file);
  if (ready.ok()) ready = detail::migrate(db.get(), kSchemaVersion);
  if (!ready.ok()) {
    removeFiles();
    return fail(action + ": " + ready.message());
  }
  auto impl = std::make_unique<Impl>();
  impl->db = std::move(db);
  impl->path = file;
  return std::unique_ptr<Project>(new Project(std::move(impl)));
}

Result<std::unique_ptr<Project>> Project::open(const fs::path& file, bool readOnly) {
  int version = 0;
  HANDEYE_TRY(inspected, inspect(file, version));
  auto impl = std::make_unique<Impl>();
  impl->path = file;
  impl->readOnly = readOnly;
  if (readOnly) {
    impl->db = std::move(*inspected);
    HANDEYE_TRY(q, exec(impl->h(), "PRAGMA query_only = ON", "cannot open " + quoted(file)));
    return std::unique_ptr<Project>(new Project(std::move(impl)));
  }
  inspected->reset();  // done reading; the writable connection below does the rest

  sqlite3* raw = nullptr;
  const int rc =
      sqlite3_open_v2(file.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX, nullptr);
  DbPtr db(raw);
  if (rc != SQLITE_OK) {
    const std::string msg = raw ? sqlite3_errmsg(raw) : "out of memory";
    return fail("cannot open project " + quoted(file) + " for writing: " + msg);
  }
  if ((sqlite3_db_readonly(db.get(), "main")) == 1)
    return fail("cannot open project " + quoted(file) +
                " for writing: the file is read-only (open it read-only instead)");
  HANDEYE_TRY(configured, configureWritable(db.get(), file));
  if (version < kSchemaVersion) {
    auto migrated = detail::migrate(db.get(), kSchemaVersion);
    if (!migrated.ok())
      return fail("cannot upgrade project " + quoted(file) + ": " + migrated.message());
  }
  impl->db = std::move(db);
  return std::unique_ptr<Project>(new Project(std::move(impl)));
}

const fs::path& Project::path() const { return m->path; }
bool Project::readOnly() const { return m->readOnly; }
sqlite3* Project::handle() { return m->h(); }

int Project::schemaVersion() const {
  auto s = Statement::prepare(m->h(), "PRAGMA user_version", "cannot read the schema version");
  if (!s.ok()) return -1;
  auto row = s->step();
  if (!row.ok() || !*row) return -1;
  return s->int32(0);
}

Result<std::string> Project::integrityCheck() {
  HANDEYE_TRY(s, Statement::prepare(m->h(), "PRAGMA integrity_check",
                                     "cannot check project " + m->name()));
  std::string out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    if (!out.empty()) out += '\n';
    out += s->text(0);
  }
  return out;
}

Result<std::string> Project::journalMode() {
  return pragmaText(m->h(), "PRAGMA journal_mode", "cannot read the journal mode");
}

Result<void> Project::transaction(const std::function<Result<void>()>& fn) {
  sqlite3* db = m->h();
  const bool outer = m->depth == 0;
  const std::string savepoint = "handeye_" + std::to_string(m->depth);
  if (outer) {
    // IMMEDIATE takes the write lock up front (waiting up to busy_timeout), so a transaction
    // never fails half-way because another connection wrote first.
    HANDEYE_TRY(begun, exec(db, m->readOnly ? "BEGIN" : "BEGIN IMMEDIATE",
                            "cannot start a transaction on " + m->name()));
  } else {
    HANDEYE_TRY(begun, exec(db, ("SAVEPOINT " + savepoint).c_str(), "cannot start a savepoint"));
  }
  ++m->depth;
  Result<void> result = success();
  try {
    result = fn();
  } catch (const std::exception& e) {
    result = fail(std::string("transaction aborted by an exception: ") + e.what());
  } catch (...) {
    result = fail("transaction aborted by an unknown exception");
  }
  --m->depth;
  if (result.ok()) {
    result = outer ? exec(db, "COMMIT", "cannot commit to " + m->name())
                   : exec(db, ("RELEASE " + savepoint).c_str(), "cannot release a savepoint");
    if (result.ok()) return result;
  }
  // SQLite may already have rolled back by itself (e.g. on a full disk): ignore errors here.
  if (outer) {
    if (!sqlite3_get_autocommit(db)) sqlite3_exec(db, "ROLLBACK", nullptr, nullptr, nullptr);
  } else {
    const std::string undo = "ROLLBACK TO " + savepoint + "; RELEASE " + savepoint;
    sqlite3_exec(db, undo.c_str(), nullptr, nullptr, nullptr);
  }
  return result;
}

// ---- images -----------------------------------------------------------------------------------

Result<Id> Project::addImage(const std::string& name, const cv::Mat& image, Role role) {
  const std::string action = "cannot add image '" + name + "'";
  HANDEYE_TRY(writable, m->requireWritable(action));
  if (name.empty()) return fail("cannot add an image with an empty name");
  if (image.empty()) return fail("image '" + name + "' is empty");
  if (image.depth() != CV_8U || (image.channels() != 1 && image.channels() != 3))
    return fail("image '" + name + "' is " + typeText(image) +
                "; only 8-bit grey or BGR images are stored");
  if (image.cols > kMaxSide || image.rows > kMaxSide)
    return fail("image '" + name + "' is " + sizeText(image.cols, image.rows) +
                "; the largest supported is " + sizeText(kMaxSide, kMaxSide));
  const std::string hash = imageHash(image);

  auto findByHash = [&]() -> Result<std::optional<Id>> {
    HANDEYE_TRY(s, Statement::prepare(m->h(), "SELECT id FROM images WHERE hash = ?1", action));
    s->bind(1, hash);
    HANDEYE_TRY(row, s->step());
    if (!*row) return std::optional<Id>();
    return std::optional<Id>(s->int64(0));
  };
  // Same pixels already stored: nothing to encode or write.
  HANDEYE_TRY(existing, findByHash());
  if (existing->has_value()) return **existing;

  HANDEYE_TRY(png, encodePng(image, kImagePngCompression, "image '" + name + "'"));
  Id id = 0;
  HANDEYE_TRY(written, transaction([&]() -> Result<void> {
    HANDEYE_TRY(again, findByHash());  // another connection may have stored it meanwhile
    if (again->has_value()) {
      id = **again;
      return success();
    }
    HANDEYE_TRY(clash, Statement::prepare(m->h(), "SELECT 1 FROM images WHERE name = ?1", action));
    clash->bind(1, name);
    HANDEYE_TRY(used, clash->step());
    if (*used) return fail("image name '" + name + "' is already used by different pixels");
    HANDEYE_TRY(s, Statement::prepare(m->h(),
                                      "INSERT INTO images (name, hash, width, height, channels, "
                                      "role, png) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7) RETURNING id",
                                      action));
    s->bind(1, name).bind(2, hash).bind(3, image.cols).bind(4, image.rows);
    s->bind(5, image.channels()).bind(6, roleName(role)).bindBlob(7, png->data(), png->size());
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<std::vector<ImageInfo>> Project::images() {
  HANDEYE_TRY(s, Statement::prepare(m->h(), std::string(kImageColumns) + "ORDER BY id",
                                     "cannot list images"));
  std::vector<ImageInfo> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readImage(*s));
  }
  return out;
}

Result<ImageInfo> Project::image(Id id) { return imageById(m->h(), id); }

Result<std::optional<ImageInfo>> Project::imageByName(const std::string& name) {
  HANDEYE_TRY(s, Statement::prepare(m->h(), std::string(kImageColumns) + "WHERE name = ?1",
                                     "cannot read image '" + name + "'"));
  s->bind(1, name);
  HANDEYE_TRY(row, s->step());
  if (!*row) return std::optional<ImageInfo>();
  return std::optional<ImageInfo>(readImage(*s));
}

Result<cv::Mat> Project::loadImage(Id id) {
  HANDEYE_TRY(s, Statement::prepare(
                     m->h(), "SELECT png, name, width, height, channels FROM images WHERE id = ?1",
                     "cannot load image " + std::to_string(id)));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("image " + std::to_string(id) + " does not exist");
  const std::string what = "stored image '" + s->text(1) + "'";
  HANDEYE_TRY(decoded, decodePng(s->blob(0), what));
  cv::Mat img = std::move(*decoded);
  if (img.cols != s->int32(2) || img.rows != s->int32(3) || img.channels() != s->int32(4) ||
      img.depth() != CV_8U)
    return fail(what + " decodes to " + sizeText(img.cols, img.rows) + " " + typeText(img) +
                " instead of " + sizeText(s->int32(2), s->int32(3)) + " with " +
                std::to_string(s->int32(4)) + " channels");
  return img;
}

Result<void> Project::setRole(Id image, Role role) {
  const std::string action = "cannot set the role of image " + std::to_string(image);
  HANDEYE_TRY(writable, m->requireWritable(action));
  return transaction([&]() -> Result<void> {
    HANDEYE_TRY(s, Statement::prepare(m->h(), "UPDATE images SET role = ?1 WHERE id = ?2", action));
    s->bind(1, roleName(role)).bind(2, image);
    HANDEYE_TRY(done, s->run());
    if (sqlite3_changes(m->h()) == 0) return fail("image " + std::to_string(image) + " does not exist");
    return success();
  });
}

// ---- label classes ----------------------------------------------------------------------------

namespace {

Result<std::optional<Id>> classIdByName(sqlite3* db, const std::string& name) {
  HANDEYE_TRY(s, Statement::prepare(db, "SELECT id FROM label_classes WHERE name = ?1",
                                     "cannot read class '" + name + "'"));
  s->bind(1, name);
  HANDEYE_TRY(row, s->step());
  if (!*row) return std::optional<Id>();
  return std::optional<Id>(s->int64(0));
}

}  // namespace

Result<Id> Project::addClass(const std::string& name, const std::string& color) {
  const std::string clean = trimmed(name);
  const std::string action = "cannot add class '" + clean + "'";
  HANDEYE_TRY(writable, m->requireWritable(action));
  if (clean.empty()) return fail("class name is empty");
  if (!validColor(color)) return fail("colour '" + color + "' is not of the form #rrggbb");
  Id id = 0;
  HANDEYE_TRY(written, transaction([&]() -> Result<void> {
    HANDEYE_TRY(used, classIdByName(m->h(), clean));
    if (used->has_value()) return fail("class name '" + clean + "' is already used");
    HANDEYE_TRY(s, Statement::prepare(
                       m->h(), "INSERT INTO label_classes (name, color) VALUES (?1, ?2) RETURNING id",
                       action));
    s->bind(1, clean).bind(2, lower(color));
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<void> Project::renameClass(Id id, const std::string& name) {
  const std::string clean = trimmed(name);
  const std::string action = "cannot rename class " + std::to_string(id);
  HANDEYE_TRY(writable, m->requireWritable(action));
  if (clean.empty()) return fail("class name is empty");
  return transaction([&]() -> Result<void> {
    HANDEYE_TRY(cls, classById(m->h(), id));
    if (cls->name == clean) return success();
    HANDEYE_TRY(used, classIdByName(m->h(), clean));
    if (used->has_value()) return fail("class name '" + clean + "' is already used");
    HANDEYE_TRY(s, Statement::prepare(m->h(), "UPDATE label_classes SET name = ?1 WHERE id = ?2",
                                      action));
    s->bind(1, clean).bind(2, id);
    return s->run();
  });
}

Result<void> Project::recolorClass(Id id, const std::string& color) {
  const std::string action = "cannot recolour class " + std::to_string(id);
  HANDEYE_TRY(writable, m->requireWritable(action));
  if (!validColor(color)) return fail("colour '" + color + "' is not of the form #rrggbb");
  return transaction([&]() -> Result<void> {
    HANDEYE_TRY(cls, classById(m->h(), id));
    HANDEYE_TRY(s, Statement::prepare(m->h(), "UPDATE label_classes SET color = ?1 WHERE id = ?2",
                                      action));
    s->bind(1, lower(color)).bind(2, id);
    return s->run();
  });
}

Result<int> Project::maskCountOfClass(Id id) {
  HANDEYE_TRY(cls, classById(m->h(), id));
  HANDEYE_TRY(s, Statement::prepare(m->h(), "SELECT count(*) FROM masks WHERE class_id = ?1",
                                     "cannot count masks of class '" + cls->name + "'"));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  return s->int32(0);
}

Result<void> Project::deleteClass(Id id) {
  const std::string action = "cannot delete class " + std::to_string(id);
  HANDEYE_TRY(writable, m->requireWritable(action));
  return transaction([&]() -> Result<void> {
    HANDEYE_TRY(cls, classById(m->h(), id));
    // The masks go with it through ON DELETE CASCADE (foreign_keys is ON on every connection).
    HANDEYE_TRY(s, Statement::prepare(m->h(), "DELETE FROM label_classes WHERE id = ?1", action));
    s->bind(1, id);
    return s->run();
  });
}

Result<std::vector<LabelClass>> Project::classes() {
  HANDEYE_TRY(s, Statement::prepare(m->h(), "SELECT id, name, color FROM label_classes ORDER BY id",
                                     "cannot list classes"));
  std::vector<LabelClass> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(LabelClass{s->int64(0), s->text(1), s->text(2)});
  }
  return out;
}

Result<std::optional<LabelClass>> Project::classByName(const std::string& name) {
  HANDEYE_TRY(id, classIdByName(m->h(), name));
  if (!id->has_value()) return std::optional<LabelClass>();
  HANDEYE_TRY(cls, classById(m->h(), **id));
  return std::optional<LabelClass>(*cls);
}

// ---- masks ------------------------------------------------------------------------------------

Result<MaskInfo> Project::saveMask(Id image, Id cls, const cv::Mat& mask, const std::string& note) {
  const std::string action = "cannot save mask of image " + std::to_string(image);
  HANDEYE_TRY(writable, m->requireWritable(action));
  HANDEYE_TRY(info, imageById(m->h(), image));
  const std::string imageName = "'" + info->name + "'";
  if (mask.empty()) return fail("mask for image " + imageName + " is empty");
  if (mask.type() != CV_8UC1)
    return fail("mask for image " + imageName + " is " + typeText(mask) +
                "; masks are 8-bit single-channel");
  if (mask.cols != info->width || mask.rows != info->height)
    return fail("mask is " + sizeText(mask.cols, mask.rows) + " but image " + imageName + " is " +
                sizeText(info->width, info->height));
  cv::Mat binary;
  int foreground = 0;
  try {
    cv::compare(mask, 0, binary, cv::CMP_NE);  // any non-zero -> 255
    foreground = cv::countNonZero(binary);
  } catch (const cv::Exception& e) {
    return fail("cannot binarise mask for image " + imageName + ": " + e.what());
  }
  HANDEYE_TRY(png, encodePng(binary, kMaskPngCompression, "mask for image " + imageName, true));
  MaskInfo saved;
  HANDEYE_TRY(written, transaction([&]() -> Result<void> {
    HANDEYE_TRY(c, classById(m->h(), cls));
    HANDEYE_TRY(revision, nextRevision(m->h(), image, cls));
    HANDEYE_TRY(row, insertMask(m->h(), image, cls, *revision, *png, foreground, note));
    saved = *row;
    return success();
  }));
  return saved;
}

Result<std::optional<cv::Mat>> Project::loadMask(Id image, Id cls, int revision) {
  HANDEYE_TRY(info, imageById(m->h(), image));
  HANDEYE_TRY(c, classById(m->h(), cls));
  const std::string sql =
      revision > 0 ? "SELECT png, revision FROM masks WHERE image_id = ?1 AND class_id = ?2 "
                     "AND revision = ?3"
                   : "SELECT png, revision FROM masks WHERE image_id = ?1 AND class_id = ?2 "
                     "ORDER BY revision DESC LIMIT 1";
  HANDEYE_TRY(s, Statement::prepare(m->h(), sql, "cannot load mask of image '" + info->name + "'"));
  s->bind(1, image).bind(2, cls);
  if (revision > 0) s->bind(3, revision);
  HANDEYE_TRY(row, s->step());
  if (!*row) return std::optional<cv::Mat>();
  const std::string what = "revision " + std::to_string(s->int32(1)) + " of the '" + c->name +
                           "' mask of image '" + info->name + "'";
  HANDEYE_TRY(decoded, decodePng(s->blob(0), what));
  if (decoded->type() != CV_8UC1 || decoded->cols != info->width || decoded->rows != info->height)
    return fail(what + " decodes to " + sizeText(decoded->cols, decoded->rows) + " " +
                typeText(*decoded) + " instead of an 8-bit " +
                sizeText(info->width, info->height) + " mask");
  return std::optional<cv::Mat>(std::move(*decoded));
}

Result<std::vector<MaskInfo>> Project::maskRevisions(Id image, Id cls) {
  HANDEYE_TRY(info, imageById(m->h(), image));
  HANDEYE_TRY(c, classById(m->h(), cls));
  HANDEYE_TRY(s, Statement::prepare(
                     m->h(),
                     std::string(kMaskColumns) +
                         "WHERE image_id = ?1 AND class_id = ?2 ORDER BY revision",
                     "cannot list mask revisions of image '" + info->name + "'"));
  s->bind(1, image).bind(2, cls);
  std::vector<MaskInfo> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readMask(*s));
  }
  return out;
}

Result<std::vector<MaskInfo>> Project::latestMasks(Id cls) {
  HANDEYE_TRY(c, classById(m->h(), cls));
  HANDEYE_TRY(s, Statement::prepare(
                     m->h(),
                     std::string(kMaskColumns) +
                         "AS m WHERE class_id = ?1 AND revision = (SELECT max(revision) FROM "
                         "masks WHERE class_id = ?1 AND image_id = m.image_id) ORDER BY image_id",
                     "cannot list the masks of class '" + c->name + "'"));
  s->bind(1, cls);
  std::vector<MaskInfo> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    out.push_back(readMask(*s));
  }
  return out;
}

Result<MaskInfo> Project::restoreMaskRevision(Id image, Id cls, int revision) {
  const std::string action = "cannot restore a mask of image " + std::to_string(image);
  HANDEYE_TRY(writable, m->requireWritable(action));
  MaskInfo saved;
  HANDEYE_TRY(written, transaction([&]() -> Result<void> {
    HANDEYE_TRY(info, imageById(m->h(), image));
    HANDEYE_TRY(c, classById(m->h(), cls));
    HANDEYE_TRY(s, Statement::prepare(m->h(),
                                      "SELECT png, foreground FROM masks WHERE image_id = ?1 AND "
                                      "class_id = ?2 AND revision = ?3",
                                      action));
    s->bind(1, image).bind(2, cls).bind(3, revision);
    HANDEYE_TRY(row, s->step());
    if (!*row)
      return fail("image '" + info->name + "' has no revision " + std::to_string(revision) +
                  " of its '" + c->name + "' mask");
    // The stored bytes are copied as they are: the restored revision is identical to the old one.
    const std::vector<std::uint8_t> png = s->blob(0);
    const int foreground = s->int32(1);
    HANDEYE_TRY(next, nextRevision(m->h(), image, cls));
    HANDEYE_TRY(inserted, insertMask(m->h(), image, cls, *next, png, foreground,
                                     "restore of revision " + std::to_string(revision)));
    saved = *inserted;
    return success();
  }));
  return saved;
}

// ---- artefacts --------------------------------------------------------------------------------

Result<Id> Project::addArtefact(const std::string& kind, const std::string& name,
                                const std::vector<std::uint8_t>& data, const std::string& metaJson) {
  const std::string action = "cannot add artefact '" + name + "'";
  HANDEYE_TRY(writable, m->requireWritable(action));
  if (kind.empty()) return fail(action + ": its kind is empty");
  if (name.empty()) return fail("cannot add an artefact with an empty name");
  const std::string meta = metaJson.empty() ? "{}" : metaJson;
  {
    HANDEYE_TRY(s, Statement::prepare(m->h(), "SELECT json_valid(?1)", action));
    s->bind(1, meta);
    HANDEYE_TRY(row, s->step());
    if (s->int32(0) != 1) return fail("metadata of artefact '" + name + "' is not valid JSON");
  }
  Id id = 0;
  HANDEYE_TRY(written, transaction([&]() -> Result<void> {
    HANDEYE_TRY(s, Statement::prepare(
                       m->h(),
                       "INSERT INTO artefacts (kind, name, meta, data) VALUES (?1, ?2, ?3, ?4) "
                       "RETURNING id",
                       action));
    s->bind(1, kind).bind(2, name).bind(3, meta).bindBlob(4, data.data(), data.size());
    HANDEYE_TRY(row, s->step());
    if (!*row) return fail(action + ": no row inserted");
    id = s->int64(0);
    return s->run();
  }));
  return id;
}

Result<std::vector<Artefact>> Project::artefacts(const std::string& kind) {
  const std::string sql = std::string("SELECT id, kind, name, meta, created FROM artefacts ") +
                          (kind.empty() ? "" : "WHERE kind = ?1 ") + "ORDER BY id DESC";
  HANDEYE_TRY(s, Statement::prepare(m->h(), sql, "cannot list artefacts"));
  if (!kind.empty()) s->bind(1, kind);
  std::vector<Artefact> out;
  for (;;) {
    HANDEYE_TRY(row, s->step());
    if (!*row) break;
    Artefact a;
    a.id = s->int64(0);
    a.kind = s->text(1);
    a.name = s->text(2);
    a.metaJson = s->text(3);
    a.created = s->text(4);
    out.push_back(std::move(a));
  }
  return out;
}

Result<Artefact> Project::artefact(Id id) {
  HANDEYE_TRY(s, Statement::prepare(
                     m->h(), "SELECT id, kind, name, meta, data, created FROM artefacts WHERE id = ?1",
                     "cannot read artefact " + std::to_string(id)));
  s->bind(1, id);
  HANDEYE_TRY(row, s->step());
  if (!*row) return fail("artefact " + std::to_string(id) + " does not exist");
  Artefact a;
  a.id = s->int64(0);
  a.kind = s->text(1);
  a.name = s->text(2);
  a.metaJson = s->text(3);
  a.data = s->blob(4);
  a.created = s->text(5);
  return a;
}

}  // namespace handeye::project
