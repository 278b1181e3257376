#pragma once
// A locale whose decimal separator is a comma (de_DE, fr_FR, ...), to prove that numbers in
// files keep their '.' whatever locale a user runs handeye in.

#include <langinfo.h>
#include <locale.h>

#include <cstdlib>
#include <filesystem>
#include <string>

namespace handeye::testsupport {

struct CommaLocale {
  std::string name;     ///< for LC_ALL / setlocale; empty when there is none
  std::string locPath;  ///< LOCPATH to set first when the locale was compiled here, else empty
  bool found() const { return !name.empty(); }
};

/// An installed comma locale, or de_DE compiled with localedef into `scratch` (needs the
/// `locales` package's sources); none when neither is possible.
inline CommaLocale findCommaLocale(const std::filesystem::path& scratch) {
  for (const char* name : {"de_DE.UTF-8", "de_DE.utf8", "fr_FR.UTF-8", "fr_FR.utf8", "it_IT.UTF-8",
                           "es_ES.UTF-8", "nl_NL.UTF-8", "pt_BR.UTF-8", "ru_RU.UTF-8"}) {
    locale_t l = newlocale(LC_NUMERIC_MASK, name, static_cast<locale_t>(nullptr));
    if (l == nullptr) continue;
    const bool comma = std::string(nl_langinfo_l(RADIXCHAR, l)) == ",";
    freelocale(l);
    if (comma) return {name, {}};
  }
  namespace fs = std::filesystem;
  if (!fs::exists("/usr/share/i18n/locales/de_DE") || !fs::exists("/usr/bin/localedef")) return {};
  const fs::path out = scratch / "de_DE.UTF-8";
  const std::string command = "/usr/bin/localedef -i de_DE -f UTF-8 '" + out.string() + "' >/dev/null 2>&1";
  (void)std::system(command.c_str());  // warnings give exit code 1 and a usable locale
  if (!fs::exists(out / "LC_NUMERIC")) return {};
  return {"de_DE.UTF-8", scratch.string()};
}

}  // namespace handeye::testsupport
