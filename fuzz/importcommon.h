#pragma once
// The property every import target checks: a failed import changes nothing (same classes,
// same mask revisions), a successful one leaves masks that load at their image's size.
#include "fuzzsupport.h"

#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

namespace handeye::fuzz {

/// (class name, image id, revision count) of every mask in the fixture, plus image count.
inline std::vector<std::string> projectState(project::Project& p) {
  std::vector<std::string> out;
  auto images = p.images();
  auto classes = p.classes();
  if (!images || !classes) std::abort();
  out.push_back("images " + std::to_string(images->size()));
  for (const auto& c : *classes)
    for (const auto& im : *images) {
      auto revs = p.maskRevisions(im.id, c.id);
      if (!revs) std::abort();
      out.push_back(c.name + "/" + im.name + " " + std::to_string(revs->size()));
    }
  return out;
}

/// Runs one import inside a rolled-back transaction and checks the property.
template <class Import>
void checkImport(Import&& import) {
  project::Project& p = fixtureProject();
  const std::vector<std::string> before = projectState(p);
  Result<void> r = rolledBack([&]() -> Result<void> {
    Result<void> done = import(p);
    if (!done) {
      if (done.message().empty()) std::abort();
      if (projectState(p) != before) {
        std::fprintf(stderr, "a failed import changed the project: %s\n", done.message().c_str());
        std::abort();
      }
      return done;
    }
    auto images = p.images();
    auto classes = p.classes();
    for (const auto& c : *classes)
      for (const auto& im : *images) {
        auto mask = p.loadMask(im.id, c.id);
        if (!mask) std::abort();
        if (mask->has_value() && ((*mask)->cols != im.width || (*mask)->rows != im.height)) std::abort();
      }
    return done;
  });
  (void)r;
  if (projectState(p) != before) std::abort();  // the rollback restored everything
}

}  // namespace handeye::fuzz
