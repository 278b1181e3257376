#pragma once
// The CSV files handeye reads (localization datasets, recorded frames, mesh recordings), as
// spreadsheets and other programs write them: an optional UTF-8 byte-order mark, CRLF or LF,
// fields in double quotes, and ';' or tabs between the columns with a decimal comma where the
// locale writes one. One reader for all of them.

#include <handeye/common/numbers.h>
#include <handeye/common/result.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <string>
#include <vector>

namespace handeye::csv {

/// Removes the UTF-8 byte-order mark a header line may begin with.
inline void dropBom(std::string& line) {
  if (line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
}

/// The separator of a file, from its header: ',' unless the header has none and has ';'
/// (spreadsheets of locales with a decimal comma save so) or tabs.
inline char separatorOf(const std::string& header) {
  if (header.find(',') != std::string::npos) return ',';
  if (header.find(';') != std::string::npos) return ';';
  if (header.find('\t') != std::string::npos) return '\t';
  return ',';
}

/// One line split at `separator` outside double quotes (the quotes removed); every field
/// trimmed of spaces, tabs and '\r'. A trailing separator gives an empty last field.
inline std::vector<std::string> split(const std::string& line, char separator = ',') {
  std::vector<std::string> out;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == separator && !quoted) {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  out.push_back(cur);
  for (std::string& f : out) {
    const auto b = f.find_first_not_of(" \t\r"), e = f.find_last_not_of(" \t\r");
    f = b == std::string::npos ? std::string() : f.substr(b, e - b + 1);
  }
  return out;
}

/// True when the whole of `text` is a number (strtod's, in the C locale: nan and inf too). In
/// a file separated by ';' or tabs one comma is a decimal comma ("0,25"), never a thousands one.
inline bool number(std::string text, double& out, char separator = ',') {
  if (text.empty()) return false;
  if (separator != ',' && std::count(text.begin(), text.end(), ',') == 1) {
    std::replace(text.begin(), text.end(), ',', '.');
  }
  char* end = nullptr;
  out = numbers::strtod(text.c_str(), &end);
  return end == text.c_str() + text.size();
}

/// A CSV file read row by row, as every reader of handeye's CSV files does it: the header (a
/// byte-order mark dropped, the separator taken from it, a column named twice refused), then one
/// data row at a time (blank lines skipped, the number of fields checked), with its fields read
/// as finite numbers or whole numbers in a range. Every error names the file and the line.
class Table {
 public:
  /// Where an error points: "<what> line 8", or with rowNumbers "<what> row 7 (line 8)" for
  /// files whose rows are numbered elsewhere too (a dataset's checks name rows).
  enum class Places { Lines, RowsAndLines };

  /// Opens `file` and reads its header; `what` names the file in every error ("CSV 'a.csv'").
  static Result<Table> open(const std::filesystem::path& file, std::string what,
                            Places places = Places::Lines) {
    Table t;
    t.m_in = std::make_unique<std::ifstream>(file, std::ios::binary);
    t.m_what = std::move(what);
    t.m_places = places;
    if (!*t.m_in) return fail(t.m_what + " cannot be opened");
    std::string line;
    if (!std::getline(*t.m_in, line)) return fail(t.m_what + " is empty (no header)");
    dropBom(line);
    t.m_separator = separatorOf(line);
    t.m_header = split(line, t.m_separator);
    for (int i = 0; i < static_cast<int>(t.m_header.size()); ++i) {
      if (t.m_header[i].empty()) continue;  // a trailing separator, or an unnamed column
      if (!t.m_columns.emplace(t.m_header[i], i).second) {
        return fail(t.m_what + ": column '" + t.m_header[i] + "' appears twice in the header");
      }
    }
    return t;
  }

  bool has(const std::string& column) const { return m_columns.count(column) > 0; }

  /// Fails when the header lacks any of `columns`: "<what> lacks the columns a, b" (at most six
  /// named, then "and N more"), followed by `hint` when it is not empty.
  Result<void> require(const std::vector<std::string>& columns, const std::string& hint = {}) const {
    std::string named;
    int missing = 0;
    for (const std::string& c : columns) {
      if (has(c)) continue;
      if (missing > 0 && missing < 6) named += ", ";
      if (missing < 6) named += c;
      ++missing;
    }
    if (missing == 0) return success();
    std::string message = m_what + " lacks the column" + (missing > 1 ? "s " : " ") + named;
    if (missing > 6) message += " and " + std::to_string(missing - 6) + " more";
    if (!hint.empty()) message += " " + hint;
    return fail(message);
  }

  /// Reads the next row that is not blank: true when there is one, false at the end. Fails when
  /// its number of fields differs from the header's.
  Result<bool> next() {
    std::string line;
    while (std::getline(*m_in, line)) {
      ++m_line;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      ++m_row;
      m_fields = split(line, m_separator);
      if (m_fields.size() != m_header.size()) {
        return fail(where() + " has " + std::to_string(m_fields.size()) + " fields, the header " +
                    std::to_string(m_header.size()));
      }
      return true;
    }
    return false;
  }

  int line() const { return m_line; }  ///< the current row's line number (the header is 1)
  /// "<what> line 8" or "<what> row 7 (line 8)" for the current row.
  std::string where() const {
    return m_what + (m_places == Places::RowsAndLines
                         ? " row " + std::to_string(m_row) + " (line " + std::to_string(m_line) + ")"
                         : " line " + std::to_string(m_line));
  }

  /// The current row's field of `column` (trimmed); the column must be in the header.
  const std::string& text(const std::string& column) const {
    return m_fields[static_cast<std::size_t>(m_columns.at(column))];
  }

  /// The field as a number (a decimal comma where the separator is not ','): a finite one
  /// unless `finite` is false (then nan and inf too, for a reading a sensor did not make).
  Result<double> number(const std::string& column, bool finite = true) const {
    const std::string& t = text(column);
    double v = 0;
    if (!csv::number(t, v, m_separator)) return fail(where() + ": " + column + " '" + t + "' is not a number");
    if (finite && !std::isfinite(v)) return fail(where() + ": " + column + " is not a finite number ('" + t + "')");
    return v;
  }

  /// The field as a whole number in [lo, hi] ("3", "3.0" and "3e2" are whole; "2.5" is not).
  Result<long long> integer(const std::string& column, long long lo, long long hi,
                            const std::string& meaning = "a whole number") const {
    HANDEYE_TRY(v, number(column));
    const double d = v.value();
    if (d != std::floor(d) || d < static_cast<double>(lo) || d > static_cast<double>(hi)) {
      return fail(where() + ": " + column + " '" + text(column) + "' is not " + meaning + " (" +
                  std::to_string(lo) + " to " + std::to_string(hi) + ")");
    }
    return static_cast<long long>(d);
  }

 private:
  Table() = default;
  std::unique_ptr<std::ifstream> m_in;
  std::string m_what;
  Places m_places = Places::Lines;
  char m_separator = ',';
  std::vector<std::string> m_header;
  std::map<std::string, int> m_columns;
  std::vector<std::string> m_fields;
  int m_line = 1;
  int m_row = 0;
};

}  // namespace handeye::csv
