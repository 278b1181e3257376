#pragma once
// A small RAII wrapper around sqlite3_stmt, private to core/project.

#include <handeye/common/result.h>

#include <sqlite3.h>

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace handeye::project::detail {

/// "<context>: <sqlite message>" for the last error on db.
std::string sqliteError(sqlite3* db, const std::string& context);

/// Runs one or more statements that return no rows.
Result<void> exec(sqlite3* db, const char* sql, const std::string& context);

/// One prepared statement; finalised on destruction. Binds are 1-based, columns 0-based.
class Statement {
 public:
  /// Prepares sql on db; the error names `context`.
  static Result<Statement> prepare(sqlite3* db, std::string_view sql, std::string context);
  Statement(Statement&& other) noexcept;
  Statement& operator=(Statement&&) = delete;
  Statement(const Statement&) = delete;
  ~Statement();

  /// Binds a value to parameter i; a failed bind is reported by the next step().
  Statement& bind(int i, std::int64_t value);
  Statement& bind(int i, int value) { return bind(i, std::int64_t(value)); }
  Statement& bind(int i, double value);
  Statement& bind(int i, std::string_view text);
  Statement& bind(int i, const char* text) { return bind(i, std::string_view(text)); }
  Statement& bind(int i, const std::string& text) { return bind(i, std::string_view(text)); }
  Statement& bindBlob(int i, const void* data, std::size_t size);

  /// Steps once: true with a row, false when done, an error otherwise.
  Result<bool> step();
  /// Steps to the end, for statements whose rows are not needed.
  Result<void> run();
  /// Resets the statement so it can be bound and stepped again.
  void reset() { sqlite3_reset(m_stmt); }

  std::int64_t int64(int col) const { return sqlite3_column_int64(m_stmt, col); }
  int int32(int col) const { return sqlite3_column_int(m_stmt, col); }
  double real(int col) const { return sqlite3_column_double(m_stmt, col); }
  std::string text(int col) const;
  std::vector<std::uint8_t> blob(int col) const;
  bool isNull(int col) const { return sqlite3_column_type(m_stmt, col) == SQLITE_NULL; }

 private:
  Statement(sqlite3* db, sqlite3_stmt* stmt, std::string context)
      : m_db(db), m_stmt(stmt), m_context(std::move(context)) {}
  void check(int rc);
  sqlite3* m_db = nullptr;
  sqlite3_stmt* m_stmt = nullptr;
  std::string m_context;
  int m_bindError = SQLITE_OK;
};

}  // namespace handeye::project::detail
