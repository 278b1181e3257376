#pragma once
// Numbers in files and texts meant for programs: always the C locale's '.', whatever locale the
// process runs in. A Qt application hands the user's locale to the C library, and then, under
// de_DE, fr_FR and most other locales, strtod() stops at the '.' of "0.5" and printf() writes
// "0,5". core/ reads and writes numbers through these only.

#include <charconv>
#include <cmath>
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

/// The distance between labelled ticks of an axis from 0 to `range`: the smallest of 1, 2 and 5
/// times a power of ten that needs at most `maxIntervals` intervals (a chart's 0, 200, 400 ...
/// rather than fifths of its range: 0, 168, 336 ...). 1 for a range that is not positive.
inline double niceStep(double range, int maxIntervals = 5) {
  if (!(range > 0) || !std::isfinite(range) || maxIntervals < 1) return 1.0;
  double step = std::pow(10.0, std::floor(std::log10(range / maxIntervals)));
  for (int i = 0; range / step > maxIntervals; ++i) step *= (i % 3 == 1) ? 2.5 : 2.0;  // 1, 2, 5, 10, 20 ...
  return step;
}

/// Digits after the point that label multiples of `step` exactly (0 for 200, 1 for 0.5, 2 for 0.05).
inline int stepDigits(double step) {
  return step > 0 && step < 1 ? static_cast<int>(std::ceil(-std::log10(step) - 1e-9)) : 0;
}

}  // namespace handeye::numbers
