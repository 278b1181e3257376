#include "labelio.h"

#ifdef HANDEYE_HAVE_INTERCHANGE
#include <handeye/interchange/interchange.h>
#endif

namespace handeye::labeler {

#ifdef HANDEYE_HAVE_INTERCHANGE
#include "labelio_interchange.inc"
#else
namespace {
Error missing(const char* what) {
  return fail(std::string(what) + " is not available: this build has no core/interchange");
}
}  // namespace

Result<int> importLabelmeFile(project::Project&, project::Id, const std::string&) {
  return missing("labelme import");
}
Result<int> importMaskFolder(project::Project&, project::Id, const std::string&) {
  return missing("PNG mask import");
}
Result<int> importCocoFile(project::Project&, project::Id, const std::string&) {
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
