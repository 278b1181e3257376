#include "statement.h"

#include <utility>

namespace handeye::project::detail {

std::string sqliteError(sqlite3* db, const std::string& context) {
  return context + ": " + (db ? sqlite3_errmsg(db) : "out of memory");
}

Result<void> exec(sqlite3* db, const char* sql, const std::string& context) {
  char* message = nullptr;
  if (sqlite3_exec(db, sql, nullptr, nullptr, &message) != SQLITE_OK) {
    std::string text = context + ": " + (message ? message : sqlite3_errmsg(db));
    sqlite3_free(message);
    return fail(std::move(text));
  }
  return success();
}

Result<Statement> Statement::prepare(sqlite3* db, std::string_view sql, std::string context) {
  sqlite3_stmt* stmt = nullptr;
  if (sqlite3_prepare_v2(db, sql.data(), int(sql.size()), &stmt, nullptr) != SQLITE_OK) {
    sqlite3_finalize(stmt);
    return fail(sqliteError(db, context));
  }
  return Statement(db, stmt, std::move(context));
}

Statement::Statement(Statement&& other) noexcept
    : m_db(other.m_db),
      m_stmt(std::exchange(other.m_stmt, nullptr)),
      m_context(std::move(other.m_context)),
      m_bindError(other.m_bindError) {}

Statement::~Statement() { sqlite3_finalize(m_stmt); }

void Statement::check(int rc) {
  if (rc != SQLITE_OK && m_bindError == SQLITE_OK) m_bindError = rc;
}

Statement& Statement::bind(int i, std::int64_t value) {
  check(sqlite3_bind_int64(m_stmt, i, value));
  return *this;
}

Statement& Statement::bind(int i, double value) {
  check(sqlite3_bind_double(m_stmt, i, value));
  return *this;
}

Statement& Statement::bind(int i, std::string_view text) {
  check(sqlite3_bind_text64(m_stmt, i, text.data(), text.size(), SQLITE_TRANSIENT, SQLITE_UTF8));
  return *this;
}

Statement& Statement::bindBlob(int i, const void* data, std::size_t size) {
  // A zero-length blob must still be a blob, not NULL: pass a non-null pointer.
  static const char empty = 0;
  check(sqlite3_bind_blob64(m_stmt, i, size ? data : &empty, size, SQLITE_TRANSIENT));
  return *this;
}

Result<bool> Statement::step() {
  if (m_bindError != SQLITE_OK)
    return fail(m_context + ": cannot bind a parameter (" + sqlite3_errstr(m_bindError) + ")");
  const int rc = sqlite3_step(m_stmt);
  if (rc == SQLITE_ROW) return true;
  if (rc == SQLITE_DONE) return false;
  return fail(sqliteError(m_db, m_context));
}

Result<void> Statement::run() {
  for (;;) {
    HANDEYE_TRY(row, step());
    if (!*row) return success();
  }
}

std::string Statement::text(int col) const {
  const auto* p = sqlite3_column_text(m_stmt, col);
  const int n = sqlite3_column_bytes(m_stmt, col);
  return p ? std::string(reinterpret_cast<const char*>(p), std::size_t(n)) : std::string();
}

std::vector<std::uint8_t> Statement::blob(int col) const {
  const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(m_stmt, col));
  const int n = sqlite3_column_bytes(m_stmt, col);
  return p ? std::vector<std::uint8_t>(p, p + n) : std::vector<std::uint8_t>();
}

}  // namespace handeye::project::detail
