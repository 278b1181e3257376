#pragma once
// What a project holds, counted in one pass over its stores: images per role, classes with their
// masked images, evolution runs, artefacts, localization datasets with their models, mesh
// recordings and meshes. `project info` prints it; the host's welcome page shows it. A project
// from before the localization (schema 4) or mesh tables (schema 5), opened read-only, has none
// of those.

#include <handeye/common/result.h>
#include <handeye/project/project.h>

#include <string>
#include <vector>

namespace handeye::project {

struct ProjectSummary {
  struct ClassCount {
    std::string name, color;
    int maskedImages = 0;  ///< images with a mask of the class (their latest revision)
  };
  struct DatasetCount {
    std::string name, kind;
    int rows = 0, rejected = 0, models = 0;
  };
  struct RecordingCount {
    std::string name, object, source;
    int views = 0, meshes = 0;
  };
  int schema = 0;
  std::string journal;  ///< "wal", ... or "unknown"
  int images = 0, train = 0, validation = 0, unused = 0;
  std::vector<ClassCount> classes;
  std::vector<RunRecord> runs;
  int artefacts = 0;
  std::vector<DatasetCount> datasets;
  std::vector<RecordingCount> recordings;
  int meshes = 0;
};

/// Counts what `project` holds; fails only when a table it has cannot be read.
Result<ProjectSummary> summarize(Project& project);

}  // namespace handeye::project
