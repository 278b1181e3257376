// summarize(): what a project holds (summary.h).

#include <handeye/project/summary.h>

#include <map>

namespace handeye::project {

Result<ProjectSummary> summarize(Project& project) {
  ProjectSummary s;
  s.schema = project.schemaVersion();
  auto journal = project.journalMode();
  s.journal = journal ? journal.value() : "unknown";

  HANDEYE_TRY(images, project.images());
  s.images = int(images->size());
  for (const auto& im : *images) {
    if (im.role == Role::Train) ++s.train;
    else if (im.role == Role::Validation) ++s.validation;
    else ++s.unused;
  }
  HANDEYE_TRY(classes, project.classes());
  for (const auto& c : *classes) {
    HANDEYE_TRY(masks, project.latestMasks(c.id));
    s.classes.push_back({c.name, c.color, int(masks->size())});
  }
  HANDEYE_TRY(runs, project.runs());
  s.runs = std::move(*runs);
  HANDEYE_TRY(artefacts, project.artefacts());
  s.artefacts = int(artefacts->size());

  // An older file opened read-only has no localization or mesh tables: no dataset, no mesh.
  LocalizationStore loc = project.locStore();
  if (loc.hasTables()) {
    HANDEYE_TRY(sets, loc.datasets());
    for (const auto& d : *sets) {
      HANDEYE_TRY(models, loc.models(d.id));
      s.datasets.push_back({d.name, d.kind, d.rowCount, d.rejectedCount, int(models->size())});
    }
  }
  MeshStore meshStore = project.meshStore();
  if (meshStore.hasTables()) {
    HANDEYE_TRY(recordings, meshStore.recordings());
    HANDEYE_TRY(meshes, meshStore.meshes());
    std::map<Id, int> perRecording;
    for (const auto& m : *meshes) ++perRecording[m.recording];
    s.meshes = int(meshes->size());
    for (const auto& r : *recordings)
      s.recordings.push_back({r.name, r.object, r.source, r.views, perRecording[r.id]});
  }
  return s;
}

}  // namespace handeye::project
