#pragma once
// The 3D view's state (orbit camera, zoom, what to show), kept out of the widget so that it can be
// driven and tested headless. The widget maps mouse drags and wheel steps onto it.

#include <handeye/meshvtk/render.h>

#include <algorithm>
#include <cmath>

namespace handeye::meshplugin {

struct MeshViewState {
  double azimuthDeg = 35, elevationDeg = 25, zoom = 1.0;
  bool showCameras = false;  ///< cameras sit 250-450 mm away; off by default so the object fills the view

  /// A mouse drag of (dx, dy) pixels: half a degree per pixel, elevation kept within +-85.
  void drag(int dx, int dy) {
    azimuthDeg = std::fmod(azimuthDeg - 0.5 * dx, 360.0);
    elevationDeg = std::clamp(elevationDeg + 0.5 * dy, -85.0, 85.0);
  }
  /// Wheel steps (one notch = 1): 15 % per notch, zoom kept within 0.1 .. 20.
  void wheel(double steps) { zoom = std::clamp(zoom * std::pow(1.15, steps), 0.1, 20.0); }
  meshvtk::RenderParams params(int width, int height) const {
    meshvtk::RenderParams p;
    p.width = std::max(16, width), p.height = std::max(16, height);
    p.azimuthDeg = azimuthDeg, p.elevationDeg = elevationDeg, p.zoom = zoom, p.showCameras = showCameras;
    return p;
  }
};

}  // namespace handeye::meshplugin
