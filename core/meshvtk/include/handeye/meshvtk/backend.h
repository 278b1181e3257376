#pragma once
// The VTK part as a late-loaded library. Loading VTK 9.1 from Debian pulls in ~45 shared
// libraries (GDAL, HDF5, Open MPI ...), which costs every `handeye` start about 0.3 s when a
// plugin links it. So libhandeye_meshvtk.so exports one function table, `handeye_meshvtk_api`,
// and the mesh plugin dlopen()s it only when a command or the page renders or writes a mesh.
// Types cross the boundary by value (same compiler and headers: one build).

#include <handeye/common/result.h>
#include <handeye/meshvtk/meshio.h>
#include <handeye/meshvtk/render.h>

#include <memory>

namespace handeye::meshvtk {

/// A SceneRenderer behind virtual calls (no link-time symbols needed by the caller).
class RendererHandle {
 public:
  virtual ~RendererHandle() = default;
  virtual Result<void> setScene(const MeshScene& scene) = 0;
  virtual Result<cv::Mat> render(const RenderParams& params) = 0;
  virtual Result<PickResult> pick(int x, int y) = 0;
};

/// The table; `version` changes whenever the table or a type in it changes.
struct Api {
  int version = 0;
  Result<std::string> (*ensureDisplay)() = nullptr;
  bool (*startedOwnDisplay)() = nullptr;
  Result<void> (*writeMesh)(const mesh::TriMesh&, const std::filesystem::path&, Format) = nullptr;
  Result<mesh::TriMesh> (*readMesh)(const std::filesystem::path&, Format) = nullptr;
  Result<cv::Mat> (*renderScene)(const MeshScene&, const RenderParams&) = nullptr;
  RendererHandle* (*newRenderer)() = nullptr;  ///< owned by the caller (delete it)
};

inline constexpr int kApiVersion = 1;

}  // namespace handeye::meshvtk

/// Exported by libhandeye_meshvtk.so.
extern "C" const handeye::meshvtk::Api* handeye_meshvtk_api();
