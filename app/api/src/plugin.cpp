// The IPlugin interface is header-only; this unit gives handeye_api its one shared object so
// that every plugin and the host resolve the interface's typeinfo from the same place.
#include <handeye/api/plugin.h>

namespace handeye::api {

/// The plugin IID this host accepts (HANDEYE_PLUGIN_IID).
const char* pluginIid() { return HANDEYE_PLUGIN_IID; }

}  // namespace handeye::api
