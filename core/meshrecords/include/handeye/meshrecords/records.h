#pragma once
// Recordings (core/mesh) stored in and read from a project's mesh tables (MeshStore): views as
// PNG, ToF grids and orientations as numbers, the approach as JSON, the ground truth as float32.

#include <handeye/common/result.h>
#include <handeye/mesh/recording.h>
#include <handeye/project/project.h>

#include <string>

namespace handeye::meshrecords {

/// Stores a recording in one transaction; source "simulated" or "imported". A taken name is
/// "recording 'x' already exists".
Result<project::Id> storeRecording(project::Project& p, const mesh::Recording& rec, const std::string& source);

/// Reads a stored recording back ("recording 42 does not exist", or a view that does not decode).
Result<mesh::Recording> loadRecording(project::Project& p, project::Id recording);

}  // namespace handeye::meshrecords
