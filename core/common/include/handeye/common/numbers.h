#pragma once
// Numbers in files and texts meant for programs: always the C locale's '.', whatever locale the
// process runs in. A Qt application hands the user's locale to the C library, and then, under
// de_DE, fr_FR and most other locales, strtod() stops at the '.' of "0.5" and printf() writes
// "0,5". core/ reads and writes numbers through these only.

#include <charconv>
#include <cstdlib>
#include <locale.h>
#include <string>
#include <system_error>

namespace handeye::numbers {

/// printf("%.*f", digits, v) in the C locale.
inline std::string fixed(double v, int digits) {
  char buf[512];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, digits);
  return r.ec == std::errc() ? std::string(buf, r.ptr) : std::string("nan");
}

/// printf("%.*g", precision, v) in the C locale ("%g" is precision 6).
inline std::string general(double v, int precision = 6) {
  char buf[512];
  const auto r = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::general, precision);
  return r.ec == std::errc() ? std::string(buf, r.ptr) : std::string("nan");
}

/// std::strtod in the C locale (the same numbers, nan, inf and hex floats included).
inline double strtod(const char* text, char** end) {
  static const locale_t c = newlocale(LC_ALL_MASK, "C", static_cast<locale_t>(nullptr));
  return strtod_l(text, end, c);
}

}  // namespace handeye::numbers
