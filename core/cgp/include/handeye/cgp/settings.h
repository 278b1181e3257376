#pragma once
// One description of every run setting (name, type, range, default, help, the paper's value).
// The CLI options and their help, the GUI form, the range checks and the stored settings JSON
// are all derived from settings(), so they cannot disagree. No Qt.

#include <handeye/cgp/evolution.h>
#include <handeye/common/result.h>

#include <cstdint>
#include <string>
#include <variant>
#include <vector>

namespace handeye::cgp {

/// A run setting: a field of EvolveParams with its description.
struct Setting {
  const char* key;     ///< JSON key in the stored settings, e.g. "mutationRate"
  const char* option;  ///< CLI option without dashes, e.g. "mutation-rate"
  const char* label;   ///< GUI label, e.g. "Mutation rate"
  std::variant<int EvolveParams::*, std::int64_t EvolveParams::*, std::uint64_t EvolveParams::*,
               double EvolveParams::*, std::string EvolveParams::*>
      field;
  double min = 0, max = 0;           ///< numeric range (inclusive); unused for choices
  std::vector<const char*> choices;  ///< allowed values of a text setting
  const char* help;                  ///< one line, lower-case start, no final period
  const char* paper;                 ///< paper 000's value, or "" when the paper has none
  bool isInteger() const { return field.index() <= 2; }
  bool isChoice() const { return field.index() == 4; }
};

/// Every setting, in the order the CLI help and the GUI form show them.
const std::vector<Setting>& settings();
/// The setting with this JSON key or CLI option, or nullptr.
const Setting* findSetting(const std::string& keyOrOption);
/// The value of `s` in `p` as text ("8", "0.1", "ring").
std::string settingText(const EvolveParams& p, const Setting& s);
/// Parses `text` into `p`, checking type and range. Errors name the option:
/// "--islands '0' is outside [1, 1024]", "--mutation 'x' is not one of single-active, point".
Result<void> setSetting(EvolveParams& p, const Setting& s, const std::string& text);
/// Checks every setting's range / choices: "islands = 0 is outside [1, 1024]".
Result<void> checkSettings(const EvolveParams& p);

}  // namespace handeye::cgp
