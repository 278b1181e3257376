#include <handeye/meshvtk/meshio.h>

#include <vtkCellArray.h>
#include <vtkCleanPolyData.h>
#include <vtkNew.h>
#include <vtkOBJReader.h>
#include <vtkOBJWriter.h>
#include <vtkPLYReader.h>
#include <vtkPLYWriter.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkSTLReader.h>
#include <vtkSTLWriter.h>
#include <vtkSmartPointer.h>
#include <vtkTriangleFilter.h>

#include <filesystem>
#include <fstream>

namespace handeye::meshvtk {

namespace fs = std::filesystem;

namespace {

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

vtkSmartPointer<vtkPolyData> toPolyData(const mesh::TriMesh& m) {
  vtkNew<vtkPoints> points;
  points->SetDataTypeToDouble();
  for (const auto& v : m.vertices) points->InsertNextPoint(v.x(), v.y(), v.z());
  vtkNew<vtkCellArray> cells;
  for (const auto& f : m.faces) {
    const vtkIdType ids[3] = {f[0], f[1], f[2]};
    cells->InsertNextCell(3, ids);
  }
  auto poly = vtkSmartPointer<vtkPolyData>::New();
  poly->SetPoints(points);
  poly->SetPolys(cells);
  return poly;
}

}  // namespace

Result<Format> parseFormat(const std::string& name) {
  if (name == "ply") return Format::Ply;
  if (name == "stl") return Format::Stl;
  if (name == "obj") return Format::Obj;
  return fail("unknown mesh format '" + name + "' (expected ply, stl or obj)");
}

const char* formatName(Format f) { return f == Format::Ply ? "ply" : f == Format::Stl ? "stl" : "obj"; }

Result<void> writeMesh(const mesh::TriMesh& m, const fs::path& file, Format format) {
  if (m.faces.empty()) return fail("cannot write " + quoted(file) + ": the mesh has no triangles");
  {
    // VTK's writers report a bad path through their error observer only; check it ourselves.
    std::ofstream probe(file, std::ios::binary | std::ios::app);
    if (!probe) return fail("cannot write " + quoted(file) + ": the folder does not exist or is not writable");
  }
  auto poly = toPolyData(m);
  int ok = 0;
  switch (format) {
    case Format::Ply: {
      vtkNew<vtkPLYWriter> w;
      w->SetFileName(file.c_str());
      w->SetInputData(poly);
      w->SetFileTypeToBinary();
      ok = w->Write();
      break;
    }
    case Format::Stl: {
      vtkNew<vtkSTLWriter> w;
      w->SetFileName(file.c_str());
      w->SetInputData(poly);
      w->SetFileTypeToBinary();
      ok = w->Write();
      break;
    }
    case Format::Obj: {
      vtkNew<vtkOBJWriter> w;
      w->SetFileName(file.c_str());
      w->SetInputData(poly);
      ok = w->Write();
      break;
    }
  }
  std::error_code ec;
  if (!ok || fs::file_size(file, ec) == 0 || ec)
    return fail("cannot write " + quoted(file) + " as " + formatName(format));
  return success();
}

Result<mesh::TriMesh> readMesh(const fs::path& file, Format format) {
  if (!fs::exists(file)) return fail("mesh file " + quoted(file) + " does not exist");
  vtkSmartPointer<vtkPolyData> poly;
  switch (format) {
    case Format::Ply: {
      if (!vtkPLYReader::CanReadFile(file.c_str())) return fail(quoted(file) + " is not a PLY file");
      vtkNew<vtkPLYReader> r;
      r->SetFileName(file.c_str());
      r->Update();
      poly = r->GetOutput();
      break;
    }
    case Format::Stl: {
      vtkNew<vtkSTLReader> r;
      r->SetFileName(file.c_str());
      r->MergingOn();
      r->Update();
      poly = r->GetOutput();
      break;
    }
    case Format::Obj: {
      vtkNew<vtkOBJReader> r;
      r->SetFileName(file.c_str());
      r->Update();
      poly = r->GetOutput();
      break;
    }
  }
  if (!poly || poly->GetNumberOfPoints() == 0 || poly->GetNumberOfPolys() == 0)
    return fail(quoted(file) + " holds no triangles readable as " + formatName(format));
  vtkNew<vtkTriangleFilter> tri;
  tri->SetInputData(poly);
  tri->Update();
  vtkPolyData* out = tri->GetOutput();
  mesh::TriMesh m;
  for (vtkIdType i = 0; i < out->GetNumberOfPoints(); ++i) {
    double p[3];
    out->GetPoint(i, p);
    m.vertices.emplace_back(p[0], p[1], p[2]);
  }
  vtkCellArray* polys = out->GetPolys();
  polys->InitTraversal();
  vtkIdType n;
  const vtkIdType* ids;
  while (polys->GetNextCell(n, ids))
    if (n == 3) m.faces.push_back({int(ids[0]), int(ids[1]), int(ids[2])});
  return m;
}

}  // namespace handeye::meshvtk
