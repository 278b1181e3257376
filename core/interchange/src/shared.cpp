#include "shared.h"

#include <cerrno>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace handeye::interchange::detail {

std::string sizeText(int width, int height) {
  return std::to_string(width) + "x" + std::to_string(height);
}

std::string quoted(const std::filesystem::path& p) {
  // Appending (not "'" + s) avoids a GCC 12 -Wrestrict false positive.
  std::string s(1, '\'');
  s += p.string();
  s += '\'';
  return s;
}

Result<std::map<std::string, project::ImageInfo>> imagesByName(project::Project& project) {
  HANDEYE_TRY(list, project.images());
  std::map<std::string, project::ImageInfo> out;
  for (const auto& info : list.value()) out.emplace(info.name, info);
  return out;
}

Result<std::vector<std::uint8_t>> decodeBase64(const std::string& text) {
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  std::uint32_t bits = 0;
  int have = 0, digits = 0, padding = 0;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (c == ' ' || c == '\n' || c == '\r' || c == '\t') continue;
    int v = -1;
    if (c >= 'A' && c <= 'Z') v = c - 'A';
    else if (c >= 'a' && c <= 'z') v = c - 'a' + 26;
    else if (c >= '0' && c <= '9') v = c - '0' + 52;
    else if (c == '+') v = 62;
    else if (c == '/') v = 63;
    else if (c == '=') {
      ++padding;
      continue;
    }
    if (v < 0 || padding > 0) {
      std::string what = v < 0 ? "character '" + std::string(1, c) + "'" : "data after '='";
      return fail(what + " at " + std::to_string(i) + " is not base64");
    }
    ++digits;
    bits = (bits << 6) | static_cast<std::uint32_t>(v);
    have += 6;
    if (have >= 8) {
      have -= 8;
      out.push_back(static_cast<std::uint8_t>((bits >> have) & 0xFF));
    }
  }
  if (digits % 4 == 1 || padding > 2 || (padding > 0 && (digits + padding) % 4 != 0)) {
    return fail("base64 of " + std::to_string(digits) + " digits and " + std::to_string(padding) +
                " '=' is cut short");
  }
  return out;
}

Result<std::string> readFile(const std::filesystem::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) return fail("cannot read " + quoted(file) + ": " + std::strerror(errno));
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) return fail("cannot read " + quoted(file) + ": " + std::strerror(errno));
  return s.str();
}

Result<int> saveMasks(project::Project& project, const std::vector<PendingMask>& masks,
                      const std::map<std::string, std::string>& colors, const std::string& note,
                      const Progress& onImported) {
  // Distinct, pleasant defaults for classes an import creates.
  static const char* kPalette[] = {"#ff0000", "#00c8ff", "#ff5000", "#40d040",
                                   "#c040ff", "#ffd000", "#00a080", "#ff40a0"};
  auto result = project.transaction([&]() -> Result<void> {
    std::map<std::string, project::Id> classIds;
    HANDEYE_TRY(existing, project.classes());
    std::size_t created = existing.value().size();
    for (const auto& c : existing.value()) classIds.emplace(c.name, c.id);
    for (const PendingMask& m : masks) {
      if (classIds.count(m.className)) continue;
      auto color = colors.find(m.className);
      const std::string chosen = color != colors.end() && !color->second.empty()
                                     ? color->second
                                     : kPalette[created++ % (sizeof kPalette / sizeof *kPalette)];
      HANDEYE_TRY(id, project.addClass(m.className, chosen));
      classIds.emplace(m.className, id.value());
    }
    for (const PendingMask& m : masks) {
      auto saved = project.saveMask(m.image, classIds.at(m.className), m.mask, note);
      if (!saved) {
        return fail("cannot save the mask of '" + m.imageName + "' (class '" + m.className +
                    "'): " + saved.message());
      }
    }
    return success();
  });
  if (!result) return result.error();
  const int total = static_cast<int>(masks.size());
  if (onImported) {
    for (int i = 0; i < total; ++i) onImported(masks[i].imageName, i + 1, total);
  }
  return total;
}

}  // namespace handeye::interchange::detail
