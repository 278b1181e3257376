// The offscreen inspection picture (render.h). One vtkRenderWindow per SceneRenderer, offscreen
// on the X display from ensureDisplay(); vtkWindowToImageFilter copies it (rows bottom-up).

#include <handeye/meshvtk/display.h>
#include <handeye/meshvtk/render.h>

#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkConeSource.h>
#include <vtkCoordinate.h>
#include <vtkCubeSource.h>
#include <vtkDoubleArray.h>
#include <vtkGlyph3D.h>
#include <vtkImageData.h>
#include <vtkLegendBoxActor.h>
#include <vtkLookupTable.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataAlgorithm.h>
#include <vtkPolyDataMapper.h>
#include <vtkPropPicker.h>
#include <vtkProperty.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkScalarBarActor.h>
#include <vtkSmartPointer.h>
#include <vtkSphereSource.h>
#include <vtkTextActor.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVertexGlyphFilter.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cmath>
#include <map>

namespace handeye::meshvtk {

using mesh::Vec3;

namespace {
constexpr double kPi = 3.14159265358979323846;

vtkSmartPointer<vtkPolyData> pointCloud(const std::vector<Vec3>& pts) {
  vtkNew<vtkPoints> points;
  for (const auto& p : pts) points->InsertNextPoint(p.x(), p.y(), p.z());
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  return poly;
}

vtkSmartPointer<vtkActor> actorFor(vtkAlgorithmOutput* port) {
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputConnection(port);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  return actor;
}

vtkSmartPointer<vtkActor> actorFor(vtkPolyData* poly) {
  vtkNew<vtkPolyDataMapper> mapper;
  mapper->SetInputData(poly);
  auto actor = vtkSmartPointer<vtkActor>::New();
  actor->SetMapper(mapper);
  return actor;
}
}  // namespace

struct SceneRenderer::Impl {
  vtkNew<vtkRenderWindow> window;
  vtkNew<vtkRenderer> renderer;
  std::map<vtkProp*, std::string> names;
  Vec3 sphereCentre = Vec3::Zero();  ///< where the sphere's geometry was built
  Vec3 sphereShown = Vec3::Zero();   ///< where the last render drew it (to the view's right)
  double sphereRadius = 0;
  vtkActor* sphereActor = nullptr;   ///< owned by the renderer
  MeshScene scene;
  Vec3 centre = Vec3::Zero();
  double size = 1;
  bool glChecked = false;
  int lastHeight = 0;
  vtkNew<vtkLegendBoxActor> legend;
  int legendCameras = -1;  ///< showCameras the legend was filled for; -1: not yet for this scene
};

namespace {
vtkSmartPointer<vtkPolyData> symbolOf(vtkPolyDataAlgorithm* source) {
  source->Update();
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->DeepCopy(source->GetOutput());
  return poly;
}

/// The legend in the top-left corner: one entry for each kind of thing the scene shows, with
/// its symbol and colour (the cameras only when they are shown). The box colours the text with
/// the entry's colour, so the mesh's entry is a darker grey than the mesh for contrast.
void fillLegend(vtkLegendBoxActor* legend, const MeshScene& scene, bool showCameras) {
  struct Entry {
    vtkSmartPointer<vtkPolyData> symbol;
    const char* text;
    double rgb[3];
  };
  std::vector<Entry> entries;
  vtkNew<vtkSphereSource> sphere;
  vtkNew<vtkCubeSource> cube;
  vtkNew<vtkConeSource> cone;
  cone->SetResolution(4);
  vtkNew<vtkCubeSource> plate;
  plate->SetZLength(0.05);
  if (!scene.mesh.faces.empty()) entries.push_back({symbolOf(plate), "estimated mesh", {0.42, 0.44, 0.48}});
  if (!scene.groundTruth.empty()) entries.push_back({symbolOf(sphere), "ground truth", {0.1, 0.3, 0.9}});
  bool surface = false, uncertain = false;
  for (const auto& p : scene.points) (p.kind == mesh::PointKind::Surface ? surface : uncertain) = true;
  if (surface) entries.push_back({symbolOf(sphere), "surface points", {0.85, 0.1, 0.1}});
  if (uncertain) entries.push_back({symbolOf(cube), "uncertain points", {1.0, 0.55, 0.0}});
  if (showCameras && !scene.cameras.empty()) entries.push_back({symbolOf(cone), "cameras", {0.1, 0.6, 0.2}});
  legend->SetNumberOfEntries(int(entries.size()));
  for (std::size_t i = 0; i < entries.size(); ++i)
    legend->SetEntry(int(i), entries[i].symbol, entries[i].text, entries[i].rgb);
  legend->SetVisibility(!entries.empty());
  const double h = 0.032 * double(entries.size());
  legend->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
  legend->GetPositionCoordinate()->SetValue(0.01, 0.98 - h);
  legend->GetPosition2Coordinate()->SetCoordinateSystemToNormalizedViewport();
  legend->GetPosition2Coordinate()->SetValue(0.2, h);
}
}  // namespace

SceneRenderer::SceneRenderer() : m(std::make_unique<Impl>()) {}
SceneRenderer::~SceneRenderer() = default;

Result<void> SceneRenderer::setScene(const MeshScene& scene) {
  m->renderer->RemoveAllViewProps();
  m->names.clear();
  m->scene = scene;
  m->renderer->SetBackground(1.0, 1.0, 1.0);
  m->renderer->SetBackground2(0.86, 0.89, 0.94);
  m->renderer->GradientBackgroundOn();

  // Scene size from the mesh (or the points), so symbols scale with the object.
  Vec3 lo = Vec3::Constant(1e18), hi = -lo;
  auto grow = [&](const Vec3& p) { lo = lo.cwiseMin(p), hi = hi.cwiseMax(p); };
  for (const auto& v : scene.mesh.vertices) grow(v);
  for (const auto& p : scene.points) grow(p.p);
  if (lo.x() > hi.x()) lo = Vec3::Constant(-50), hi = Vec3::Constant(50);
  m->centre = (lo + hi) / 2;
  m->size = std::max(10.0, (hi - lo).norm());
  const double s = m->size;

  if (!scene.mesh.faces.empty()) {
    vtkNew<vtkPoints> points;
    for (const auto& v : scene.mesh.vertices) points->InsertNextPoint(v.x(), v.y(), v.z());
    vtkNew<vtkCellArray> cells;
    for (const auto& f : scene.mesh.faces) {
      const vtkIdType ids[3] = {f[0], f[1], f[2]};
      cells->InsertNextCell(3, ids);
    }
    vtkNew<vtkPolyData> poly;
    poly->SetPoints(points);
    poly->SetPolys(cells);
    auto actor = actorFor(poly);
    actor->GetProperty()->SetColor(0.62, 0.64, 0.68);
    actor->GetProperty()->SetOpacity(0.55);
    actor->GetProperty()->EdgeVisibilityOn();
    actor->GetProperty()->SetEdgeColor(0.05, 0.05, 0.05);
    actor->GetProperty()->SetLineWidth(2.0);
    m->renderer->AddActor(actor);
    m->names[actor] = "mesh";
  }
  if (!scene.groundTruth.empty()) {
    auto cloud = pointCloud(scene.groundTruth);
    vtkNew<vtkVertexGlyphFilter> vertices;
    vertices->SetInputData(cloud);
    auto actor = actorFor(vertices->GetOutputPort());
    actor->GetProperty()->SetColor(0.1, 0.3, 0.9);
    actor->GetProperty()->SetPointSize(2.5);
    m->renderer->AddActor(actor);
    m->names[actor] = "ground truth";
  }
  for (int kind = 0; kind < 2; ++kind) {
    std::vector<Vec3> pts;
    for (const auto& p : scene.points)
      if (int(p.kind) == kind) pts.push_back(p.p);
    if (pts.empty()) continue;
    auto cloud = pointCloud(pts);
    vtkNew<vtkGlyph3D> glyphs;
    glyphs->SetInputData(cloud);
    vtkNew<vtkSphereSource> sphere;
    sphere->SetRadius(s * 0.018);
    sphere->SetThetaResolution(16);
    sphere->SetPhiResolution(12);
    vtkNew<vtkCubeSource> cube;
    cube->SetXLength(s * 0.04), cube->SetYLength(s * 0.04), cube->SetZLength(s * 0.04);
    if (kind == 0) glyphs->SetSourceConnection(sphere->GetOutputPort());
    else glyphs->SetSourceConnection(cube->GetOutputPort());
    glyphs->ScalingOff();
    auto actor = actorFor(glyphs->GetOutputPort());
    if (kind == 0) {
      actor->GetProperty()->SetColor(0.85, 0.1, 0.1);
    } else {
      actor->GetProperty()->SetColor(1.0, 0.55, 0.0);
      actor->GetProperty()->SetRepresentationToWireframe();
      actor->GetProperty()->SetLineWidth(2.5);
    }
    m->renderer->AddActor(actor);
    m->names[actor] = kind == 0 ? "surface point" : "uncertain point";
  }
  for (const auto& cam : scene.cameras) {
    const Eigen::Matrix3d R = cam.orientation.normalized().toRotationMatrix();
    const Vec3 axis = R.col(2);
    vtkNew<vtkConeSource> cone;
    const double h = s * 0.12;
    cone->SetHeight(h);
    cone->SetRadius(h * 0.45);
    cone->SetResolution(4);
    // The cone's tip points along the optical axis, its base at the camera.
    const Vec3 c = cam.position + axis * h / 2;
    cone->SetCenter(c.x(), c.y(), c.z());
    cone->SetDirection(axis.x(), axis.y(), axis.z());
    auto actor = actorFor(cone->GetOutputPort());
    actor->GetProperty()->SetColor(0.1, 0.6, 0.2);
    actor->SetVisibility(true);
    m->renderer->AddActor(actor);
    m->names[actor] = "camera";
  }
  m->sphereRadius = 0;
  m->sphereActor = nullptr;
  if (!scene.sphereErrors.empty() && scene.sphereNPhi > 0 && scene.sphereNZ > 0 &&
      int(scene.sphereErrors.size()) == scene.sphereNPhi * scene.sphereNZ) {
    m->sphereRadius = s * 0.25;
    m->sphereCentre = m->centre + Vec3(s * 0.75, 0, 0);
    vtkNew<vtkSphereSource> sphere;
    sphere->SetRadius(m->sphereRadius);
    sphere->SetCenter(m->sphereCentre.x(), m->sphereCentre.y(), m->sphereCentre.z());
    sphere->SetThetaResolution(96);
    sphere->SetPhiResolution(48);
    sphere->Update();
    vtkPolyData* poly = sphere->GetOutput();
    vtkNew<vtkDoubleArray> scalars;
    scalars->SetName("e_mm");
    double lo = 1e18, hi = -1e18;
    for (double e : scene.sphereErrors) lo = std::min(lo, e), hi = std::max(hi, e);
    for (vtkIdType i = 0; i < poly->GetNumberOfPoints(); ++i) {
      double p[3];
      poly->GetPoint(i, p);
      const Vec3 d = (Vec3(p[0], p[1], p[2]) - m->sphereCentre).normalized();
      const int j = std::clamp(int(std::floor((d.z() + 1) / 2 * scene.sphereNZ)), 0, scene.sphereNZ - 1);
      double phi = std::atan2(d.y(), d.x());
      if (phi < 0) phi += 2 * kPi;
      const int k = std::clamp(int(std::floor(phi / (2 * kPi) * scene.sphereNPhi)), 0, scene.sphereNPhi - 1);
      scalars->InsertNextValue(scene.sphereErrors[std::size_t(j) * scene.sphereNPhi + k]);
    }
    poly->GetPointData()->SetScalars(scalars);
    vtkNew<vtkLookupTable> lut;
    lut->SetHueRange(0.667, 0.0);
    lut->SetTableRange(lo, std::max(hi, lo + 1e-6));
    lut->Build();
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(poly);
    mapper->SetLookupTable(lut);
    mapper->SetScalarRange(lo, std::max(hi, lo + 1e-6));
    mapper->ScalarVisibilityOn();
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    m->renderer->AddActor(actor);
    m->names[actor] = "sphere";
    m->sphereActor = actor;
    vtkNew<vtkScalarBarActor> bar;
    bar->SetLookupTable(lut);
    bar->SetTitle("e [mm]");
    bar->SetNumberOfLabels(5);
    bar->SetMaximumWidthInPixels(90);
    bar->GetTitleTextProperty()->SetColor(0, 0, 0);
    bar->GetLabelTextProperty()->SetColor(0, 0, 0);
    bar->GetPositionCoordinate()->SetValue(0.9, 0.1);
    bar->SetWidth(0.08);
    bar->SetHeight(0.8);
    m->renderer->AddActor2D(bar);
  }
  if (!scene.caption.empty()) {
    vtkNew<vtkTextActor> text;
    text->SetInput(scene.caption.c_str());
    text->GetTextProperty()->SetFontSize(18);
    text->GetTextProperty()->SetColor(0.05, 0.05, 0.05);
    text->SetDisplayPosition(12, 12);
    m->renderer->AddActor2D(text);
  }
  m->legendCameras = -1;
  m->legend->BorderOff();
  m->legend->BoxOff();
  m->legend->PickableOff();  // a click on the legend reaches the scene behind it
  m->legend->GetEntryTextProperty()->SetColor(0.05, 0.05, 0.05);
  m->renderer->AddActor2D(m->legend);
  m->window->AddRenderer(m->renderer);
  return success();
}

Result<cv::Mat> SceneRenderer::render(const RenderParams& p) {
  if (p.width < 16 || p.height < 16 || p.width > 8192 || p.height > 8192)
    return fail("picture size " + std::to_string(p.width) + "x" + std::to_string(p.height) +
                " is outside 16x16 .. 8192x8192");
  HANDEYE_TRY(display, ensureDisplay());
  m->window->SetOffScreenRendering(1);
  m->window->SetMultiSamples(4);
  m->window->SetSize(p.width, p.height);
  if (!m->glChecked) {
    if (!m->window->SupportsOpenGL())
      return fail("display " + *display + " offers no usable OpenGL (VTK needs OpenGL 3.2; on Debian install libgl1-mesa-dri)");
    m->glChecked = true;
  }
  for (auto& [prop, name] : m->names)
    if (name == "camera") prop->SetVisibility(p.showCameras);
  if (m->legendCameras != int(p.showCameras)) {  // not at every frame of a drag
    fillLegend(m->legend, m->scene, p.showCameras);
    m->legendCameras = int(p.showCameras);
  }
  vtkCamera* cam = m->renderer->GetActiveCamera();
  const Vec3 c = m->centre;
  cam->SetFocalPoint(c.x(), c.y(), c.z());
  cam->SetPosition(c.x(), c.y() - m->size * 3, c.z());
  cam->SetViewUp(0, 0, 1);
  cam->Azimuth(p.azimuthDeg);
  cam->Elevation(p.elevationDeg);
  cam->OrthogonalizeViewUp();
  if (m->sphereActor) {
    // The heat-map sphere stays beside the object on the picture's right however the view
    // turns (moved, not rotated: its colours keep the object's directions).
    double dop[3], up[3];
    cam->GetDirectionOfProjection(dop);
    cam->GetViewUp(up);
    const Vec3 right = Vec3(dop[0], dop[1], dop[2]).cross(Vec3(up[0], up[1], up[2])).normalized();
    m->sphereShown = m->centre + right * (m->sphereCentre - m->centre).norm();
    const Vec3 shift = m->sphereShown - m->sphereCentre;
    m->sphereActor->SetPosition(shift.x(), shift.y(), shift.z());
  }
  m->renderer->ResetCamera();
  // Fit to the object, not to far cameras: ResetCamera fits everything, then zoom in to the
  // object when cameras are shown far away.
  double bounds[6];
  m->renderer->ComputeVisiblePropBounds(bounds);
  const double all = std::sqrt(std::pow(bounds[1] - bounds[0], 2) + std::pow(bounds[3] - bounds[2], 2) +
                               std::pow(bounds[5] - bounds[4], 2));
  const double object = m->size * (m->sphereRadius > 0 ? 1.6 : 1.0);
  const double fit = all > 0 ? std::clamp(all / object, 1.0, 4.0) : 1.0;
  cam->Zoom(std::clamp(p.zoom, 0.05, 50.0) * (p.showCameras ? 1.0 : fit));
  m->renderer->ResetCameraClippingRange();
  m->window->Render();
  vtkNew<vtkWindowToImageFilter> grab;
  grab->SetInput(m->window);
  grab->SetInputBufferTypeToRGB();
  grab->ReadFrontBufferOff();
  grab->Update();
  vtkImageData* img = grab->GetOutput();
  int dims[3];
  img->GetDimensions(dims);
  if (dims[0] != p.width || dims[1] != p.height)
    return fail("the offscreen render is " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                ", not the requested size");
  auto* data = static_cast<unsigned char*>(img->GetScalarPointer());
  cv::Mat out(p.height, p.width, CV_8UC3);
  for (int y = 0; y < p.height; ++y) {
    const unsigned char* src = data + std::size_t(p.height - 1 - y) * p.width * 3;  // bottom-up
    auto* dst = out.ptr<cv::Vec3b>(y);
    for (int x = 0; x < p.width; ++x) dst[x] = cv::Vec3b(src[3 * x + 2], src[3 * x + 1], src[3 * x]);
  }
  m->lastHeight = p.height;
  return out;
}

Result<PickResult> SceneRenderer::pick(int x, int y) {
  if (m->lastHeight == 0) return fail("nothing rendered yet to pick from");
  vtkNew<vtkPropPicker> picker;
  PickResult r;
  if (!picker->Pick(x, m->lastHeight - 1 - y, 0, m->renderer)) return r;
  vtkProp* prop = picker->GetViewProp();
  auto it = m->names.find(prop);
  if (it == m->names.end()) return r;
  double pos[3];
  picker->GetPickPosition(pos);
  r.hit = true;
  r.what = it->second;
  r.position = Vec3(pos[0], pos[1], pos[2]);
  if (r.what == "sphere" && m->sphereRadius > 0) {
    const Vec3 d = (r.position - m->sphereShown).normalized();
    const auto& s = m->scene;
    const int j = std::clamp(int(std::floor((d.z() + 1) / 2 * s.sphereNZ)), 0, s.sphereNZ - 1);
    double phi = std::atan2(d.y(), d.x());
    if (phi < 0) phi += 2 * kPi;
    const int k = std::clamp(int(std::floor(phi / (2 * kPi) * s.sphereNPhi)), 0, s.sphereNPhi - 1);
    r.sphereError = s.sphereErrors[std::size_t(j) * s.sphereNPhi + k];
  }
  return r;
}

Result<cv::Mat> renderScene(const MeshScene& scene, const RenderParams& params) {
  HANDEYE_TRY(display, ensureDisplay());
  SceneRenderer renderer;
  HANDEYE_TRY(set, renderer.setScene(scene));
  return renderer.render(params);
}

}  // namespace handeye::meshvtk
