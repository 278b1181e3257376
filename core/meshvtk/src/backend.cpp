#include <handeye/meshvtk/backend.h>
#include <handeye/meshvtk/display.h>

namespace handeye::meshvtk {
namespace {

class Handle final : public RendererHandle {
 public:
  Result<void> setScene(const MeshScene& scene) override { return m_renderer.setScene(scene); }
  Result<cv::Mat> render(const RenderParams& params) override { return m_renderer.render(params); }
  Result<PickResult> pick(int x, int y) override { return m_renderer.pick(x, y); }

 private:
  SceneRenderer m_renderer;
};

RendererHandle* newRenderer() { return new Handle; }

}  // namespace
}  // namespace handeye::meshvtk

extern "C" __attribute__((visibility("default"))) const handeye::meshvtk::Api* handeye_meshvtk_api() {
  using namespace handeye::meshvtk;
  static const Api api{kApiVersion, &ensureDisplay, &startedOwnDisplay, &writeMesh,
                       &readMesh,   &renderScene,   &newRenderer};
  return &api;
}
