#include "labelio.h"

#ifdef HANDEYE_HAVE_INTERCHANGE
#include <handeye/interchange/interchange.h>
#endif

namespace handeye::labeler {

#ifdef HANDEYE_HAVE_INTERCHANGE
namespace {

Result<std::string> className(project::Project& p, project::Id cls) {
  HANDEYE_TRY(classes, p.classes());
  for (const auto& c : classes.value())
    if (c.id == cls) return c.name;
  return fail("class id " + std::to_string(cls) + " does not exist");
}

Result<ImportSummary> summary(Result<interchange::MaskImport> r) {
  if (!r) return r.error();
  return ImportSummary{r->imported, r->skipped, r->warnings};
}

}  // namespace

Result<ImportSummary> importLabelmeFile(project::Project& p, project::Id cls, const std::string& path) {
  HANDEYE_TRY(name, className(p, cls));
  return summary(interchange::importLabelme(p, path, name.value()));
}

Result<ImportSummary> importMaskFolder(project::Project& p, project::Id cls, const std::string& dir,
                                       const std::string& labels) {
  HANDEYE_TRY(values, imaging::parseMaskValues(labels));
  HANDEYE_TRY(name, className(p, cls));
  return summary(interchange::importMasks(p, dir, name.value(), {}, values.value()));
}

Result<ImportSummary> importCocoFile(project::Project& p, project::Id cls, const std::string& path) {
  HANDEYE_TRY(name, className(p, cls));
  return summary(interchange::importCoco(p, path, name.value()));
}

Result<int> exportMaskFolder(project::Project& p, project::Id cls, const std::string& dir) {
  HANDEYE_TRY(name, className(p, cls));
  return interchange::exportMasks(p, dir, name.value());
}

Result<int> exportCocoFile(project::Project& p, project::Id cls, const std::string& path) {
  HANDEYE_TRY(name, className(p, cls));
  HANDEYE_TRY(masks, p.latestMasks(cls));
  HANDEYE_TRY(written, interchange::exportCoco(p, path, name.value()));
  return static_cast<int>(masks->size());
}
#else
namespace {
Error missing(const char* what) {
  return fail(std::string(what) + " is not available: this build has no core/interchange");
}
}  // namespace

Result<ImportSummary> importLabelmeFile(project::Project&, project::Id, const std::string&) {
  return missing("labelme import");
}
Result<ImportSummary> importMaskFolder(project::Project&, project::Id, const std::string&, const std::string&) {
  return missing("PNG mask import");
}
Result<ImportSummary> importCocoFile(project::Project&, project::Id, const std::string&) {
  return missing("COCO import");
}
Result<int> exportMaskFolder(project::Project&, project::Id, const std::string&) {
  return missing("PNG mask export");
}
Result<int> exportCocoFile(project::Project&, project::Id, const std::string&) {
  return missing("COCO export");
}
#endif

}  // namespace handeye::labeler
