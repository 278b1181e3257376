#pragma once
// The CSV files handeye reads (localization datasets, recorded frames, mesh recordings), as
// spreadsheets and other programs write them: an optional UTF-8 byte-order mark, CRLF or LF,
// fields in double quotes, and ';' or tabs between the columns with a decimal comma where the
// locale writes one. One reader for all of them.

#include <handeye/common/numbers.h>

#include <algorithm>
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

}  // namespace handeye::csv
