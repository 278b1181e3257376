// core/project MeshStore: the schema v5 tables, round trips, refusals and the migration.

#include <handeye/project/meshstore.h>
#include <handeye/project/project.h>
#include <handeye/project/summary.h>

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <sqlite3.h>

#include <cmath>
#include <filesystem>

using namespace handeye::project;
namespace fs = std::filesystem;

namespace {

struct MeshStoreTest : ::testing::Test {
  fs::path dir;
  void SetUp() override {
    dir = fs::temp_directory_path() / ("handeye-meshstore-" + std::to_string(::getpid()) + "-" +
                                       ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir);
    fs::create_directories(dir);
  }
  void TearDown() override { fs::remove_all(dir); }
};

MeshViewRecord view(int k, bool gt) {
  MeshViewRecord v;
  v.view = k;
  v.qw = 0.5, v.qx = 0.5, v.qy = 0.5, v.qz = 0.5;
  v.fx = 277, v.fy = 278, v.cx = 160, v.cy = 120;
  v.width = 320, v.height = 240;
  for (int i = 0; i < 64; ++i) v.depth[i] = 100 + i;
  v.depth[5] = std::nan("");
  v.imagePng = {1, 2, 3, std::uint8_t(k)};
  v.maskPng = {4, 5};
  if (gt) v.gtMaskPng = {6};
  return v;
}

}  // namespace

TEST_F(MeshStoreTest, RecordingsMeshesEvaluationsRoundTrip) {
  auto p = Project::create(dir / "p.handeye");
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_EQ((*p)->schemaVersion(), Project::kSchemaVersion);
  MeshStore store = (*p)->meshStore();
  MeshRecordingRecord rec;
  rec.name = "banana-01";
  rec.object = "banana";
  rec.source = "simulated";
  rec.metaJson = R"({"seed":3})";
  rec.approachJson = "[[1,1,0,0,0,120.5]]";
  rec.groundTruth = {1, 2, 3, 4, 5, 6};
  auto id = store.addRecording(rec, {view(1, true), view(2, false)});
  ASSERT_TRUE(id.ok()) << id.message();
  auto dup = store.addRecording(rec, {view(1, false)});
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.message(), "recording 'banana-01' already exists");
  rec.name = "empty";
  EXPECT_FALSE(store.addRecording(rec, {}).ok());

  auto list = store.recordings();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].views, 2);
  auto back = store.recordingByName("banana-01");
  ASSERT_TRUE(back.ok());
  EXPECT_EQ(back->groundTruth, rec.groundTruth);
  EXPECT_EQ(back->metaJson, R"({"seed":3})");
  EXPECT_EQ(store.recordingByName("nope").message(), "recording 'nope' does not exist");
  auto views = store.views(*id);
  ASSERT_TRUE(views.ok());
  ASSERT_EQ(views->size(), 2u);
  EXPECT_TRUE(std::isnan((*views)[0].depth[5]));
  EXPECT_EQ((*views)[0].depth[63], 163);
  EXPECT_EQ((*views)[0].fy, 278);
  EXPECT_EQ((*views)[0].gtMaskPng, std::vector<std::uint8_t>{6});
  EXPECT_TRUE((*views)[1].gtMaskPng.empty());
  EXPECT_EQ((*views)[1].imagePng.back(), 2);

  MeshRecord m;
  m.recording = *id;
  m.method = "hull";
  m.views = 2, m.points = 12, m.triangles = 2, m.ms = 0.25;
  m.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.faces = {0, 1, 2, 0, 2, 3};
  m.inputPoints = {0, 0, 0, 0, 1};
  m.cameras = {1, 2, 3, 1, 0, 0, 0};
  auto mid = store.addMesh(m);
  ASSERT_TRUE(mid.ok()) << mid.message();
  m.method = "cgal";
  EXPECT_FALSE(store.addMesh(m).ok());
  auto mb = store.mesh(*mid);
  ASSERT_TRUE(mb.ok());
  EXPECT_EQ(mb->recordingName, "banana-01");
  EXPECT_EQ(mb->faces, (std::vector<std::int32_t>{0, 1, 2, 0, 2, 3}));
  EXPECT_EQ(mb->vertices.size(), 12u);
  EXPECT_EQ(mb->cameras.size(), 7u);
  EXPECT_EQ(store.mesh(99).message(), "mesh 99 does not exist");
  auto meshes = store.meshes();
  ASSERT_TRUE(meshes.ok());
  EXPECT_EQ(meshes->size(), 1u);

  auto none = store.latestEvaluation(*mid);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  MeshEvaluationRecord e;
  e.mesh = *mid;
  e.eMean = 12.5, e.eMin = 1, e.eMax = 30, e.quadratureError = 0.1, e.nPhi = 4, e.nZ = 4;
  e.sphere = std::vector<float>(16, 2.0f);
  ASSERT_TRUE(store.addEvaluation(e).ok());
  e.eMean = 11.0, e.maskIou = 0.9;
  ASSERT_TRUE(store.addEvaluation(e).ok());
  auto latest = store.latestEvaluation(*mid);
  ASSERT_TRUE(latest.ok() && latest->has_value());
  EXPECT_EQ((*latest)->eMean, 11.0);
  EXPECT_EQ((*latest)->maskIou, 0.9);
  EXPECT_EQ((*latest)->sphere.size(), 16u);

  // Insert-only.
  char* err = nullptr;
  EXPECT_NE(sqlite3_exec((*p)->handle(), "UPDATE mesh_meshes SET ms = 0", nullptr, nullptr, &err), SQLITE_OK);
  ASSERT_NE(err, nullptr);
  EXPECT_NE(std::string(err).find("never rewritten"), std::string::npos);
  sqlite3_free(err);
}

TEST_F(MeshStoreTest, ReadOnlyAndOldFilesAreRefusedClearly) {
  const fs::path file = dir / "p.handeye";
  {
    auto p = Project::create(file);
    ASSERT_TRUE(p.ok());
  }
  auto ro = Project::open(file, true);
  ASSERT_TRUE(ro.ok());
  MeshRecordingRecord rec;
  rec.name = "x", rec.object = "x", rec.source = "imported";
  auto r = (*ro)->meshStore().addRecording(rec, {view(1, false)});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("is open read-only"), std::string::npos);
}

TEST_F(MeshStoreTest, Version4FileMigratesToMeshTables) {
  const fs::path file = dir / "old.handeye";
  {
    auto p = Project::create(file);
    ASSERT_TRUE(p.ok());
  }
  // Turn it back into a version-4 file (the step before the mesh tables): drop them, set
  // user_version 4.
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
  ASSERT_EQ(sqlite3_exec(db,
                         "BEGIN; DROP TABLE mesh_evaluations; DROP TABLE mesh_meshes; DROP TABLE mesh_views; "
                         "DROP TABLE mesh_recordings; PRAGMA user_version = 4; COMMIT",
                         nullptr, nullptr, nullptr),
            SQLITE_OK);
  sqlite3_close(db);
  {
    auto ro = Project::open(file, true);
    ASSERT_TRUE(ro.ok()) << ro.message();
    auto list = (*ro)->meshStore().recordings();
    ASSERT_FALSE(list.ok());
    EXPECT_NE(list.message().find("has schema version 4 without mesh tables"), std::string::npos) << list.message();
  }
  auto p = Project::open(file);
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_EQ((*p)->schemaVersion(), Project::kSchemaVersion);
  auto list = (*p)->meshStore().recordings();
  ASSERT_TRUE(list.ok()) << list.message();
  EXPECT_TRUE(list->empty());
}

// summarize() counts what every store holds: images per role, masked images per class, runs,
// artefacts, datasets with their models, recordings with their views and meshes.
TEST_F(MeshStoreTest, SummaryCountsEveryStore) {
  auto p = Project::create(dir / "s.handeye");
  ASSERT_TRUE(p.ok()) << p.message();
  Project& pr = **p;
  const cv::Mat img(8, 8, CV_8UC3, cv::Scalar(10, 20, 30));
  auto a = pr.addImage("a", img, Role::Train);
  auto b = pr.addImage("b", img + cv::Scalar(1, 1, 1), Role::Validation);
  auto c = pr.addImage("c", img + cv::Scalar(2, 2, 2), Role::Train);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok());
  auto hand = pr.addClass("hand", "#00ff00");
  auto cup = pr.addClass("cup");
  ASSERT_TRUE(hand.ok() && cup.ok());
  const cv::Mat mask(8, 8, CV_8UC1, cv::Scalar(255));
  ASSERT_TRUE(pr.saveMask(*a, *hand, mask).ok());
  ASSERT_TRUE(pr.saveMask(*a, *hand, mask).ok());  // a second revision: still one masked image
  ASSERT_TRUE(pr.saveMask(*b, *hand, mask).ok());

  LocalizationStore loc = pr.locStore();
  LocDatasetRecord d;
  d.name = "table";
  d.source = "simulator";
  std::vector<LocRow> rows(4);
  rows[3].rejection = "the object is not found in the left image";
  auto set = loc.createDataset(d, rows);
  ASSERT_TRUE(set.ok()) << set.message();
  LocModelRecord model;
  model.dataset = *set;
  model.kind = "ann";
  model.modelJson = "{}";
  ASSERT_TRUE(loc.addModel(model).ok());
  model.kind = "gp";
  ASSERT_TRUE(loc.addModel(model).ok());

  MeshStore store = pr.meshStore();
  MeshRecordingRecord rec;
  rec.name = "banana-01", rec.object = "banana", rec.source = "simulated";
  auto r1 = store.addRecording(rec, {view(1, true), view(2, false), view(3, false)});
  rec.name = "cup-01", rec.object = "cup";
  auto r2 = store.addRecording(rec, {view(1, false)});
  ASSERT_TRUE(r1.ok() && r2.ok());
  MeshRecord m;
  m.recording = *r1;
  m.method = "hull";
  m.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1};
  m.faces = {0, 1, 2, 0, 2, 3};
  ASSERT_TRUE(store.addMesh(m).ok());
  m.method = "paper";
  ASSERT_TRUE(store.addMesh(m).ok());

  auto s = summarize(pr);
  ASSERT_TRUE(s.ok()) << s.message();
  EXPECT_EQ(s->schema, Project::kSchemaVersion);
  EXPECT_EQ(s->journal, "wal");
  EXPECT_EQ(s->images, 3);
  EXPECT_EQ(s->train, 2);
  EXPECT_EQ(s->validation, 1);
  EXPECT_EQ(s->unused, 0);
  ASSERT_EQ(s->classes.size(), 2u);
  EXPECT_EQ(s->classes[0].name, "hand");
  EXPECT_EQ(s->classes[0].color, "#00ff00");
  EXPECT_EQ(s->classes[0].maskedImages, 2);
  EXPECT_EQ(s->classes[1].maskedImages, 0);
  EXPECT_TRUE(s->runs.empty());
  EXPECT_EQ(s->artefacts, 0);
  ASSERT_EQ(s->datasets.size(), 1u);
  EXPECT_EQ(s->datasets[0].rows, 4);
  EXPECT_EQ(s->datasets[0].rejected, 1);
  EXPECT_EQ(s->datasets[0].models, 2);
  ASSERT_EQ(s->recordings.size(), 2u);
  EXPECT_EQ(s->recordings[0].name, "banana-01");
  EXPECT_EQ(s->recordings[0].views, 3);
  EXPECT_EQ(s->recordings[0].meshes, 2);
  EXPECT_EQ(s->recordings[1].views, 1);
  EXPECT_EQ(s->recordings[1].meshes, 0);
  EXPECT_EQ(s->meshes, 2);
}
