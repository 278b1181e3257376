// Project::backup: a consistent single-file copy of a project that other connections may be
// writing, through SQLite's online backup API (https://sqlite.org/backup.html).
//
// Copying the .handeye file by hand is not safe while a project is in use: the latest commits may
// still be in its -wal side file (until a checkpoint moves them into the main file), and a copy
// taken during a checkpoint can mix old and new pages. The backup API instead reads every page
// inside one read transaction of the source connection, so the copy is exactly one committed
// state, while WAL lets writers go on meanwhile.

#include <handeye/project/project.h>

#include "statement.h"

#include <sqlite3.h>

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>
#include <system_error>

namespace fs = std::filesystem;

namespace handeye::project {

namespace {

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

struct DbCloser {
  void operator()(sqlite3* db) const { sqlite3_close_v2(db); }
};
using DbPtr = std::unique_ptr<sqlite3, DbCloser>;

struct BackupCloser {
  void operator()(sqlite3_backup* b) const { sqlite3_backup_finish(b); }
};

/// Removes the temporary copy and any side file SQLite made for it.
void removeTemporary(const fs::path& tmp) {
  std::error_code ignored;
  for (const char* suffix : {"", "-journal", "-wal", "-shm"})
    fs::remove(fs::path(tmp.string() + suffix), ignored);
}

/// fsync of a folder, so that a rename in it survives a power loss (best effort).
void syncFolder(const fs::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

Result<BackupInfo> Project::backup(const fs::path& out, bool replace) {
  const std::string action = "cannot back up project " + quoted(path()) + " to " + quoted(out);
  sqlite3* src = handle();
  if (!sqlite3_get_autocommit(src)) return fail(action + ": a transaction is open");
  if (out.empty() || !out.has_filename()) return fail(action + ": no file name");

  std::error_code ec;
  const fs::file_status outStatus = fs::status(out, ec);
  if (fs::is_directory(outStatus)) return fail(action + ": it is a folder");
  if (fs::exists(outStatus)) {
    if (fs::equivalent(out, path(), ec)) return fail(action + ": it is the project itself");
    if (!replace) return fail(action + ": the file already exists");
    if (!fs::is_regular_file(outStatus)) return fail(action + ": it is not a regular file");
  }
  fs::path folder = out.parent_path();
  if (folder.empty()) folder = ".";
  const fs::file_status folderStatus = fs::status(folder, ec);
  if (!fs::exists(folderStatus)) return fail(action + ": folder " + quoted(folder) + " does not exist");
  if (!fs::is_directory(folderStatus)) return fail(action + ": " + quoted(folder) + " is not a folder");

  // The copy is written beside `out` (same file system, so the final rename is atomic) under a
  // name no other process picks.
  std::string tmpl = (folder / ("." + out.filename().string() + ".backup-XXXXXX")).string();
  const int fd = ::mkstemp(tmpl.data());
  if (fd < 0) {
    const int err = errno;
    if (err == EACCES || err == EPERM || err == EROFS)
      return fail(action + ": folder " + quoted(folder) + " is not writable");
    return fail(action + ": cannot create a file in " + quoted(folder) + ": " + std::strerror(err));
  }
  // mkstemp makes the file 0600; a copy gets the permissions of any new file (0666 & ~umask).
  const mode_t mask = ::umask(0);
  ::umask(mask);
  ::fchmod(fd, 0666 & ~mask);
  ::close(fd);
  const fs::path tmp = tmpl;

  auto copy = [&]() -> Result<int> {
    sqlite3* raw = nullptr;
    const int rc = sqlite3_open_v2(tmp.c_str(), &raw, SQLITE_OPEN_READWRITE | SQLITE_OPEN_NOMUTEX,
                                   nullptr);
    DbPtr dst(raw);
    if (rc != SQLITE_OK)
      return fail(action + ": " + (raw ? sqlite3_errmsg(raw) : "out of memory"));
    sqlite3_extended_result_codes(dst.get(), 1);
    // FULL: the copy is on disk before it is renamed into place.
    HANDEYE_TRY(sync, detail::exec(dst.get(), "PRAGMA synchronous = FULL", action));

    std::unique_ptr<sqlite3_backup, BackupCloser> b(
        sqlite3_backup_init(dst.get(), "main", src, "main"));
    if (!b) return fail(detail::sqliteError(dst.get(), action));
    // Step -1 copies every page in one step, i.e. inside one read transaction of the source:
    // the copy is one committed state and never restarts because another connection wrote.
    // BUSY / LOCKED (a writer holding a lock SQLite needs for a moment) are retried for 5 s.
    int step = SQLITE_OK;
    for (int attempt = 0; attempt < 100; ++attempt) {
      step = sqlite3_backup_step(b.get(), -1);
      if (step != SQLITE_BUSY && step != SQLITE_LOCKED) break;
      sqlite3_sleep(50);
    }
    const int pages = sqlite3_backup_pagecount(b.get());
    const int finished = sqlite3_backup_finish(b.release());
    if (step != SQLITE_DONE) {
      const int code = step == SQLITE_OK ? finished : step;
      return fail(action + ": " + (code == SQLITE_BUSY || code == SQLITE_LOCKED
                                       ? std::string("the project stayed locked for 5 s")
                                       : std::string(sqlite3_errstr(code))));
    }
    if (finished != SQLITE_OK) return fail(detail::sqliteError(dst.get(), action));

    // The copy is a single file in rollback-journal mode (the source's WAL flag is not kept):
    // nothing beside it is needed to read it, and a writable open switches it back to WAL.
    HANDEYE_TRY(mode, detail::exec(dst.get(), "PRAGMA journal_mode = DELETE", action));
    {
      HANDEYE_TRY(check, detail::Statement::prepare(dst.get(), "PRAGMA quick_check(1)", action));
      HANDEYE_TRY(row, check->step());
      const std::string first = *row ? check->text(0) : "no result";
      if (first != "ok") return fail(action + ": the copy fails its check: " + first);
    }
    return pages;
  };

  Result<int> pages = copy();
  if (!pages.ok()) {
    removeTemporary(tmp);
    return Error{pages.error()};
  }
  fs::rename(tmp, out, ec);
  if (ec) {
    removeTemporary(tmp);
    return fail(action + ": cannot rename the copy into place: " + ec.message());
  }
  syncFolder(folder);
  BackupInfo info;
  info.file = out;
  info.bytes = static_cast<std::int64_t>(fs::file_size(out, ec));
  info.pages = *pages;
  return info;
}

}  // namespace handeye::project
