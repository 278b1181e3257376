#pragma once
// Mesh files through VTK's writers and readers: PLY (binary), STL (binary), OBJ (text).

#include <handeye/common/result.h>
#include <handeye/mesh/geometry.h>

#include <filesystem>
#include <string>

namespace handeye::meshvtk {

enum class Format { Ply, Stl, Obj };
/// "ply" / "stl" / "obj"; anything else lists them.
Result<Format> parseFormat(const std::string& name);
const char* formatName(Format f);

/// Writes the mesh (mm) with vtkPLYWriter / vtkSTLWriter / vtkOBJWriter; the error names the file.
Result<void> writeMesh(const mesh::TriMesh& mesh, const std::filesystem::path& file, Format format);

/// Reads a mesh with vtkPLYReader / vtkSTLReader / vtkOBJReader (STL's duplicated vertices are
/// merged). A missing or unreadable file is an error naming it.
Result<mesh::TriMesh> readMesh(const std::filesystem::path& file, Format format);

}  // namespace handeye::meshvtk
