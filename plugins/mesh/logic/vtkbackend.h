#pragma once
// The mesh plugin's access to VTK: libhandeye_meshvtk.so loaded on first use (see
// core/meshvtk backend.h for why), from the library folder beside the plugin folder
// (<lib>/handeye/plugins/../../), else by name through the loader's search path.

#include <handeye/common/result.h>
#include <handeye/meshvtk/backend.h>

namespace handeye::meshplugin {

/// The loaded table; an error names the library and the loader's message.
Result<const meshvtk::Api*> vtkApi();

}  // namespace handeye::meshplugin
