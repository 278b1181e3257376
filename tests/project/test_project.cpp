// Tests of handeye::project: schema, migrations, refusal of foreign / broken / newer files,
// images, classes, mask revisions, artefacts, runs, transactions, WAL and crash safety.

#include <handeye/project/project.h>
#include <handeye/project/summary.h>

#include "schema.h"

#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <sqlite3.h>
#include <poll.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <iterator>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace fs = std::filesystem;
using namespace handeye::project;

namespace {

// ---- helpers ----------------------------------------------------------------------------------

std::vector<char> fileBytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void writeBytes(const fs::path& p, const std::vector<char>& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

cv::Mat randomImage(int width, int height, int type, std::uint64_t seed) {
  cv::Mat m(height, width, type);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

bool sameMat(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  return cv::countNonZero(a.reshape(1) != b.reshape(1)) == 0;
}

/// Executes raw SQL on a connection, failing the test on error.
void rawExec(sqlite3* db, const std::string& sql) {
  char* err = nullptr;
  const int rc = sqlite3_exec(db, sql.c_str(), nullptr, nullptr, &err);
  ASSERT_EQ(rc, SQLITE_OK) << sql << ": " << (err ? err : "");
  sqlite3_free(err);
}

std::int64_t rawInt(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sql;
  std::int64_t v = -1;
  if (s && sqlite3_step(s) == SQLITE_ROW) v = sqlite3_column_int64(s, 0);
  sqlite3_finalize(s);
  return v;
}

std::vector<std::uint8_t> rawBlob(sqlite3* db, const std::string& sql) {
  sqlite3_stmt* s = nullptr;
  EXPECT_EQ(sqlite3_prepare_v2(db, sql.c_str(), -1, &s, nullptr), SQLITE_OK) << sql;
  std::vector<std::uint8_t> out;
  if (s && sqlite3_step(s) == SQLITE_ROW) {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(s, 0));
    out.assign(p, p + sqlite3_column_bytes(s, 0));
  }
  sqlite3_finalize(s);
  return out;
}

class ProjectTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "handeye-project-XXXXXX").string();
    ASSERT_NE(::mkdtemp(tmpl.data()), nullptr);
    m_dir = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(m_dir, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(m_dir, ec);
  }
  fs::path file(const std::string& name = "p.handeye") const { return m_dir / name; }
  std::unique_ptr<Project> make(const std::string& name = "p.handeye") {
    auto p = Project::create(file(name));
    EXPECT_TRUE(p.ok()) << p.message();
    return p.ok() ? std::move(p).value() : nullptr;
  }
  /// A closed project with some images, a class and masks (enough for several pages).
  fs::path populated(const std::string& name = "full.handeye") {
    auto p = make(name);
    auto cls = p->addClass("hand");
    EXPECT_TRUE(cls.ok());
    for (int i = 0; i < 8; ++i) {
      auto id = p->addImage("img_" + std::to_string(i), randomImage(96, 64, CV_8UC3, i));
      EXPECT_TRUE(id.ok()) << id.message();
      cv::Mat mask = cv::Mat::zeros(64, 96, CV_8UC1);
      cv::circle(mask, {40, 30}, 10 + i, 255, -1);
      EXPECT_TRUE(p->saveMask(*id, *cls, mask).ok());
    }
    return file(name);
  }
  fs::path m_dir;
};

bool isRoot() { return ::geteuid() == 0; }

/// A refused open leaves no -wal / -shm side files behind (the file had none before).
void expectNoSidecars(const fs::path& p) {
  EXPECT_FALSE(fs::exists(p.string() + "-wal")) << p;
  EXPECT_FALSE(fs::exists(p.string() + "-shm")) << p;
}

// ---- sha256 and roles -------------------------------------------------------------------------

TEST(Sha256, KnownVectors) {
  // FIPS 180-2 appendix B test vectors.
  EXPECT_EQ(sha256Hex("", 0), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(sha256Hex("abc", 3),
            "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  const std::string two = "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq";
  EXPECT_EQ(sha256Hex(two.data(), two.size()),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  const std::string million(1000000, 'a');
  EXPECT_EQ(sha256Hex(million.data(), million.size()),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

TEST(Roles, NamesRoundTrip) {
  for (Role r : {Role::Train, Role::Validation, Role::Unused}) EXPECT_EQ(parseRole(roleName(r)), r);
  EXPECT_STREQ(roleName(Role::Validation), "validation");
  EXPECT_FALSE(parseRole("Train").has_value());
  EXPECT_FALSE(parseRole("").has_value());
}

// ---- create / open ----------------------------------------------------------------------------

TEST_F(ProjectTest, CreateSetsSchemaAndPragmas) {
  auto p = make();
  ASSERT_TRUE(p);
  EXPECT_EQ(p->schemaVersion(), Project::kSchemaVersion);
  EXPECT_FALSE(p->readOnly());
  EXPECT_EQ(p->path(), file());
  auto mode = p->journalMode();
  ASSERT_TRUE(mode.ok());
  EXPECT_EQ(*mode, "wal");
  EXPECT_EQ(rawInt(p->handle(), "PRAGMA application_id"), detail::kApplicationId);
  EXPECT_EQ(rawInt(p->handle(), "PRAGMA foreign_keys"), 1);
  EXPECT_EQ(rawInt(p->handle(), "PRAGMA synchronous"), 1);  // NORMAL
  EXPECT_EQ(rawInt(p->handle(), "SELECT count(*) FROM sqlite_schema WHERE type = 'table' AND "
                                "name IN ('images', 'label_classes', 'masks', 'artefacts', 'runs', "
                                "'run_generations', 'run_bests', 'run_checkpoints')"),
            8);
  auto check = p->integrityCheck();
  ASSERT_TRUE(check.ok());
  EXPECT_EQ(*check, "ok");
}

TEST_F(ProjectTest, CreateRefusesExistingFile) {
  ASSERT_TRUE(make());
  auto again = Project::create(file());
  ASSERT_FALSE(again.ok());
  EXPECT_EQ(again.message(), "cannot create project '" + file().string() + "': the file already exists");
}

TEST_F(ProjectTest, CreateRefusesMissingFolderAndFileAsFolder) {
  const fs::path missing = m_dir / "no-such-folder" / "p.handeye";
  auto r = Project::create(missing);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("does not exist"), std::string::npos) << r.message();
  EXPECT_FALSE(fs::exists(missing.parent_path()));

  // A parent that is a regular file fails even for root.
  writeBytes(m_dir / "plain", {'x'});
  auto q = Project::create(m_dir / "plain" / "p.handeye");
  ASSERT_FALSE(q.ok());
  EXPECT_NE(q.message().find("is not a folder"), std::string::npos) << q.message();
  EXPECT_EQ(fileBytes(m_dir / "plain"), std::vector<char>{'x'});
}

TEST_F(ProjectTest, CreateInReadOnlyFolderFailsWhenNotRoot) {
  if (isRoot()) GTEST_SKIP() << "root writes into read-only folders; covered by the file-as-folder case";
  const fs::path folder = m_dir / "locked";
  fs::create_directory(folder);
  fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec);
  auto r = Project::create(folder / "p.handeye");
  fs::permissions(folder, fs::perms::owner_all);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("is not writable"), std::string::npos) << r.message();
  EXPECT_FALSE(fs::exists(folder / "p.handeye"));
}

TEST_F(ProjectTest, OpenRefusesMissingFile) {
  auto r = Project::open(file("missing.handeye"));
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "project '" + file("missing.handeye").string() + "' does not exist");
  EXPECT_FALSE(fs::exists(file("missing.handeye")));  // open never creates
}

TEST_F(ProjectTest, OpenRefusesNonSqliteFilesUntouched) {
  std::mt19937 gen(7);
  std::vector<char> noise(10000);
  for (char& c : noise) c = char(gen());
  const std::string text = "this is a text file, not a project\n";
  struct Case {
    std::string name;
    std::vector<char> bytes;
    std::string reason;
  };
  const std::vector<Case> cases = {
      {"random.handeye", noise, "it is not an SQLite database"},
      {"text.handeye", std::vector<char>(text.begin(), text.end()), "it is not an SQLite database"},
      {"empty.handeye", {}, "the file is empty"},
  };
  for (const Case& c : cases) {
    writeBytes(file(c.name), c.bytes);
    for (bool readOnly : {false, true}) {
      auto r = Project::open(file(c.name), readOnly);
      ASSERT_FALSE(r.ok()) << c.name;
      // (built with += : GCC 12 warns falsely on "'" + std::string&&, PR 105329)
      std::string expected = "'";
      expected += file(c.name).string() + "' is not a handeye project (" + c.reason + ")";
      EXPECT_EQ(r.message(), expected);
      EXPECT_EQ(fileBytes(file(c.name)), c.bytes) << c.name;
    }
  }
}

TEST_F(ProjectTest, OpenRefusesForeignSqliteDatabase) {
  const fs::path foreign = file("foreign.db");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
  rawExec(db, "CREATE TABLE notes (id INTEGER PRIMARY KEY, body TEXT); "
              "INSERT INTO notes (body) VALUES ('hello'); PRAGMA user_version = 1");
  sqlite3_close(db);
  const auto before = fileBytes(foreign);
  auto r = Project::open(foreign);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "'" + foreign.string() +
                             "' is not a handeye project (an SQLite database with application id "
                             "0x00000000, not 0x48455945)");
  EXPECT_EQ(fileBytes(foreign), before);
  EXPECT_FALSE(fs::exists(foreign.string() + "-wal"));
}

TEST_F(ProjectTest, OpenRefusesTruncatedProjectUntouched) {
  const fs::path full = populated();
  auto bytes = fileBytes(full);
  ASSERT_GT(bytes.size(), 8 * 4096u);
  bytes.resize(bytes.size() / 2);
  writeBytes(full, bytes);
  expectNoSidecars(full);
  for (bool readOnly : {false, true}) {
    auto r = Project::open(full, readOnly);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.message().rfind("project '" + full.string() + "' is corrupt: ", 0), 0u)
        << r.message();
    EXPECT_EQ(fileBytes(full), bytes);
    expectNoSidecars(full);
  }
}

TEST_F(ProjectTest, OpenRefusesCorruptedPagesUntouched) {
  const fs::path full = populated();
  auto bytes = fileBytes(full);
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open_v2(full.c_str(), &db, SQLITE_OPEN_READONLY, nullptr), SQLITE_OK);
  const std::int64_t pageSize = rawInt(db, "PRAGMA page_size");
  const std::int64_t root = rawInt(db, "SELECT rootpage FROM sqlite_schema WHERE name = 'masks'");
  sqlite3_close(db);
  // That read-only connection left empty side files behind (SQLite does so); start without them.
  fs::remove(full.string() + "-wal");
  fs::remove(full.string() + "-shm");
  ASSERT_GT(root, 1);
  // Overwrite the b-tree root page of the masks table with garbage.
  for (std::int64_t i = (root - 1) * pageSize; i < root * pageSize; ++i) bytes[i] = char(0xa5);
  writeBytes(full, bytes);
  auto r = Project::open(full);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message().rfind("project '" + full.string() + "' is corrupt: ", 0), 0u)
      << r.message();
  EXPECT_EQ(r.message().find('\n'), std::string::npos) << "only the first line is reported";
  EXPECT_EQ(fileBytes(full), bytes);
  expectNoSidecars(full);
}

TEST_F(ProjectTest, OpenRefusesNewerSchemaUntouched) {
  const fs::path full = populated();
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(full.c_str(), &db), SQLITE_OK);
  rawExec(db, "PRAGMA user_version = 7");
  sqlite3_close(db);
  const auto before = fileBytes(full);
  for (bool readOnly : {false, true}) {
    auto r = Project::open(full, readOnly);
    ASSERT_FALSE(r.ok());
    EXPECT_EQ(r.message(), "project '" + full.string() +
                               "' has schema version 7; this build reads up to " +
                               std::to_string(Project::kSchemaVersion));
    EXPECT_EQ(fileBytes(full), before);
    expectNoSidecars(full);
  }
}

TEST_F(ProjectTest, OpenRefusesFolder) {
  auto r = Project::open(m_dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("is not a handeye project (it is a folder)"), std::string::npos);
}

TEST_F(ProjectTest, ReopenKeepsData) {
  const fs::path full = populated();
  auto p = Project::open(full);
  ASSERT_TRUE(p.ok()) << p.message();
  auto imgs = (*p)->images();
  ASSERT_TRUE(imgs.ok());
  ASSERT_EQ(imgs->size(), 8u);
  auto loaded = (*p)->loadImage((*imgs)[3].id);
  ASSERT_TRUE(loaded.ok());
  EXPECT_TRUE(sameMat(*loaded, randomImage(96, 64, CV_8UC3, 3)));
  EXPECT_EQ((*p)->schemaVersion(), Project::kSchemaVersion);
}

TEST_F(ProjectTest, MigratesVersion1FileToVersion2) {
  const fs::path old = file("v1.handeye");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(old.c_str(), &db), SQLITE_OK);
  rawExec(db, "PRAGMA journal_mode = WAL");
  rawExec(db, std::string("BEGIN; ") + detail::migrationSql(1) +
                  "; PRAGMA application_id = " + std::to_string(detail::kApplicationId) +
                  "; PRAGMA user_version = 1; "
                  "INSERT INTO label_classes (name, color) VALUES ('hand', '#00ff00'); COMMIT");
  sqlite3_close(db);

  // Read-only: no migration, and the run API says why.
  {
    auto ro = Project::open(old, true);
    ASSERT_TRUE(ro.ok()) << ro.message();
    EXPECT_EQ((*ro)->schemaVersion(), 1);
    auto runs = (*ro)->runs();
    ASSERT_FALSE(runs.ok());
    EXPECT_NE(runs.message().find("schema version 1"), std::string::npos) << runs.message();
  }
  auto p = Project::open(old);
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_EQ((*p)->schemaVersion(), Project::kSchemaVersion);
  auto cls = (*p)->classByName("hand");
  ASSERT_TRUE(cls.ok());
  ASSERT_TRUE(cls->has_value());
  EXPECT_EQ((*cls)->color, "#00ff00");
  RunRecord run;
  run.seed = 5;
  run.className = "hand";
  auto id = (*p)->createRun(run);
  ASSERT_TRUE(id.ok()) << id.message();
  auto check = (*p)->integrityCheck();
  ASSERT_TRUE(check.ok());
  EXPECT_EQ(*check, "ok");
}

// Version 3 adds the skipped count per generation row: a version-2 file reads 0 read-only,
// keeps its rows when upgraded, and new rows store their count.
TEST_F(ProjectTest, MigratesVersion2RunsToVersion3) {
  const fs::path old = file("v2.handeye");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(old.c_str(), &db), SQLITE_OK);
  rawExec(db, "PRAGMA journal_mode = WAL");
  rawExec(db, std::string("BEGIN; ") + detail::migrationSql(1) + "; " + detail::migrationSql(2) +
                  "; PRAGMA application_id = " + std::to_string(detail::kApplicationId) +
                  "; PRAGMA user_version = 2; INSERT INTO runs (status, seed, class_name, "
                  "engine_version, settings, dataset, result) VALUES ('finished', 1, 'hand', '1', "
                  "'{}', '{}', ''); INSERT INTO run_generations (run_id, island, generation, "
                  "evaluations, best_fitness, mean_fitness, seconds) VALUES (1, 0, 10, 40, 0.5, "
                  "0.6, 2.0); COMMIT");
  sqlite3_close(db);
  {
    auto ro = Project::open(old, true);
    ASSERT_TRUE(ro.ok()) << ro.message();
    EXPECT_EQ((*ro)->schemaVersion(), 2);
    auto stats = (*ro)->runStore().generationStats(1);
    ASSERT_TRUE(stats.ok()) << stats.message();
    ASSERT_EQ(stats->size(), 1u);
    EXPECT_EQ((*stats)[0].evaluations, 40);
    EXPECT_EQ((*stats)[0].skipped, 0);
  }
  auto p = Project::open(old);
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_GE((*p)->schemaVersion(), 3);
  EpochWrite epoch;
  GenerationStat g{0, 1, 20, 90, 0.4, 0.5, 3.0};
  g.skipped = 7;
  epoch.stats.push_back(g);
  ASSERT_TRUE((*p)->writeEpoch(1, epoch).ok());
  auto stats = (*p)->runStore().generationStats(1);
  ASSERT_TRUE(stats.ok()) << stats.message();
  ASSERT_EQ(stats->size(), 2u);
  EXPECT_EQ((*stats)[0].evaluations, 40);
  EXPECT_EQ((*stats)[0].skipped, 0);
  EXPECT_EQ((*stats)[1].island, 1);
  EXPECT_EQ((*stats)[1].skipped, 7);
}

TEST_F(ProjectTest, MigrationStepsAreKnown) {
  EXPECT_NE(detail::migrationSql(1), nullptr);
  EXPECT_NE(detail::migrationSql(Project::kSchemaVersion), nullptr);
  EXPECT_EQ(detail::migrationSql(Project::kSchemaVersion + 1), nullptr);
  EXPECT_EQ(detail::migrationSql(0), nullptr);
}

TEST_F(ProjectTest, ReadOnlyOpenReadsButRefusesWrites) {
  const fs::path full = populated();
  fs::permissions(full, fs::perms::owner_read | fs::perms::group_read | fs::perms::others_read);
  auto p = Project::open(full, true);
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_TRUE((*p)->readOnly());
  auto imgs = (*p)->images();
  ASSERT_TRUE(imgs.ok());
  EXPECT_EQ(imgs->size(), 8u);
  auto cls = (*p)->classByName("hand");
  ASSERT_TRUE(cls.ok() && cls->has_value());
  auto mask = (*p)->loadMask((*imgs)[0].id, (*cls)->id);
  ASSERT_TRUE(mask.ok()) << mask.message();
  EXPECT_TRUE(mask->has_value());

  auto add = (*p)->addClass("other");
  ASSERT_FALSE(add.ok());
  EXPECT_EQ(add.message(), "cannot add class 'other': project '" + full.string() +
                               "' is open read-only");
  auto save = (*p)->saveMask((*imgs)[0].id, (*cls)->id, cv::Mat::zeros(64, 96, CV_8UC1));
  ASSERT_FALSE(save.ok());
  EXPECT_NE(save.message().find("is open read-only"), std::string::npos);
  EXPECT_FALSE((*p)->setRole((*imgs)[0].id, Role::Unused).ok());
  EXPECT_FALSE((*p)->createRun(RunRecord{}).ok());
  fs::permissions(full, fs::perms::owner_all);
}

TEST_F(ProjectTest, WritableOpenOfReadOnlyFileFailsWhenNotRoot) {
  if (isRoot()) GTEST_SKIP() << "root can write a 0444 file";
  const fs::path full = populated();
  fs::permissions(full, fs::perms::owner_read);
  const auto before = fileBytes(full);
  auto p = Project::open(full);
  ASSERT_FALSE(p.ok());
  EXPECT_NE(p.message().find("read-only"), std::string::npos) << p.message();
  EXPECT_EQ(fileBytes(full), before);
  auto ro = Project::open(full, true);
  EXPECT_TRUE(ro.ok()) << ro.message();
  fs::permissions(full, fs::perms::owner_all);
}

TEST_F(ProjectTest, ReadOnlyFolderWithoutShmIsExplainedWhenNotRoot) {
  if (isRoot()) GTEST_SKIP() << "root writes into read-only folders";
  const fs::path folder = m_dir / "ro";
  fs::create_directory(folder);
  {
    auto p = Project::create(folder / "p.handeye");
    ASSERT_TRUE(p.ok()) << p.message();
  }
  const auto before = fileBytes(folder / "p.handeye");
  fs::permissions(folder, fs::perms::owner_read | fs::perms::owner_exec);
  auto r = Project::open(folder / "p.handeye", true);
  fs::permissions(folder, fs::perms::owner_all);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("its folder is read-only and it has no -shm file"), std::string::npos)
      << r.message();
  EXPECT_EQ(fileBytes(folder / "p.handeye"), before);
}

// ---- images -----------------------------------------------------------------------------------

TEST_F(ProjectTest, AddImageStoresLosslesslyAndDeduplicates) {
  auto p = make();
  const cv::Mat bgr = randomImage(40, 30, CV_8UC3, 1);
  const cv::Mat grey = randomImage(40, 30, CV_8UC1, 2);
  auto a = p->addImage("bgr", bgr, Role::Validation);
  auto b = p->addImage("grey", grey);
  ASSERT_TRUE(a.ok() && b.ok()) << a.message() << b.message();
  EXPECT_NE(*a, *b);

  auto again = p->addImage("bgr-copy", bgr.clone(), Role::Unused);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(*again, *a);
  auto all = p->images();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].name, "bgr");  // the duplicate updated nothing
  EXPECT_EQ((*all)[0].role, Role::Validation);
  EXPECT_EQ((*all)[0].width, 40);
  EXPECT_EQ((*all)[0].height, 30);
  EXPECT_EQ((*all)[0].channels, 3);
  EXPECT_EQ((*all)[1].channels, 1);
  EXPECT_EQ((*all)[0].hash.size(), 64u);
  EXPECT_NE((*all)[0].hash, (*all)[1].hash);
  EXPECT_EQ((*all)[0].created.size(), 24u);  // 2026-12-13T09:00:00.000Z
  EXPECT_EQ((*all)[0].created.back(), 'Z');

  auto lb = p->loadImage(*a);
  auto lg = p->loadImage(*b);
  ASSERT_TRUE(lb.ok() && lg.ok());
  EXPECT_TRUE(sameMat(*lb, bgr));
  EXPECT_TRUE(sameMat(*lg, grey));

  // A non-continuous view (ROI) hashes and stores like its copy.
  const cv::Mat big = randomImage(80, 60, CV_8UC3, 9);
  const cv::Mat roi = big(cv::Rect(5, 7, 20, 10));
  auto r1 = p->addImage("roi", roi);
  ASSERT_TRUE(r1.ok());
  auto r2 = p->addImage("roi-copy", roi.clone());
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(*r1, *r2);
  auto lr = p->loadImage(*r1);
  ASSERT_TRUE(lr.ok());
  EXPECT_TRUE(sameMat(*lr, roi.clone()));

  // Same bytes, different shape: different images.
  const cv::Mat flat = grey.reshape(1, 20);  // 60x20
  auto f = p->addImage("flat", flat);
  ASSERT_TRUE(f.ok());
  EXPECT_NE(*f, *b);
}

TEST_F(ProjectTest, AddImageRefusesBadInput) {
  auto p = make();
  auto empty = p->addImage("e", cv::Mat());
  ASSERT_FALSE(empty.ok());
  EXPECT_EQ(empty.message(), "image 'e' is empty");

  cv::Mat huge(9000, 9000, CV_8UC1);
  auto big = p->addImage("x", huge);
  ASSERT_FALSE(big.ok());
  EXPECT_EQ(big.message(), "image 'x' is 9000x9000; the largest supported is 8192x8192");
  cv::Mat tall(8193, 4, CV_8UC1, cv::Scalar(1));
  EXPECT_FALSE(p->addImage("tall", tall).ok());

  auto deep = p->addImage("d", cv::Mat(4, 4, CV_16UC1, cv::Scalar(3)));
  ASSERT_FALSE(deep.ok());
  EXPECT_EQ(deep.message(),
            "image 'd' is 16-bit unsigned with 1 channel; only 8-bit grey or BGR images are stored");
  EXPECT_FALSE(p->addImage("bgra", cv::Mat(4, 4, CV_8UC4, cv::Scalar::all(1))).ok());
  auto unnamed = p->addImage("", randomImage(4, 4, CV_8UC1, 1));
  ASSERT_FALSE(unnamed.ok());
  EXPECT_EQ(unnamed.message(), "cannot add an image with an empty name");

  ASSERT_TRUE(p->addImage("img_004", randomImage(8, 8, CV_8UC1, 1)).ok());
  auto clash = p->addImage("img_004", randomImage(8, 8, CV_8UC1, 2));
  ASSERT_FALSE(clash.ok());
  EXPECT_EQ(clash.message(), "image name 'img_004' is already used by different pixels");
  auto all = p->images();
  ASSERT_TRUE(all.ok());
  EXPECT_EQ(all->size(), 1u);
}

TEST_F(ProjectTest, ImageLookupsAndRoles) {
  auto p = make();
  auto id = p->addImage("left_01", randomImage(16, 12, CV_8UC3, 4));
  ASSERT_TRUE(id.ok());
  auto info = p->image(*id);
  ASSERT_TRUE(info.ok());
  EXPECT_EQ(info->name, "left_01");
  EXPECT_EQ(info->role, Role::Train);
  auto byName = p->imageByName("left_01");
  ASSERT_TRUE(byName.ok() && byName->has_value());
  EXPECT_EQ((*byName)->id, *id);
  auto none = p->imageByName("nope");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());

  ASSERT_TRUE(p->setRole(*id, Role::Validation).ok());
  EXPECT_EQ(p->image(*id)->role, Role::Validation);
  auto bad = p->setRole(4242, Role::Train);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "image 4242 does not exist");
  EXPECT_EQ(p->image(4242).message(), "image 4242 does not exist");
  EXPECT_EQ(p->loadImage(4242).message(), "image 4242 does not exist");

  // Pixels are immutable in the database itself.
  EXPECT_NE(sqlite3_exec(p->handle(), "UPDATE images SET png = x'00'", nullptr, nullptr, nullptr),
            SQLITE_OK);
}

// ---- classes ----------------------------------------------------------------------------------

TEST_F(ProjectTest, ClassesAddRenameRecolor) {
  auto p = make();
  auto hand = p->addClass("hand", "#FF8800");
  ASSERT_TRUE(hand.ok());
  auto cup = p->addClass("  cup ");
  ASSERT_TRUE(cup.ok());
  auto all = p->classes();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].name, "hand");
  EXPECT_EQ((*all)[0].color, "#ff8800");
  EXPECT_EQ((*all)[1].name, "cup");
  EXPECT_EQ((*all)[1].color, "#ff0000");

  auto dup = p->addClass("hand");
  ASSERT_FALSE(dup.ok());
  EXPECT_EQ(dup.message(), "class name 'hand' is already used");
  EXPECT_EQ(p->addClass("   ").message(), "class name is empty");
  EXPECT_EQ(p->addClass("x", "red").message(), "colour 'red' is not of the form #rrggbb");
  EXPECT_FALSE(p->addClass("y", "#12345g").ok());

  ASSERT_TRUE(p->renameClass(*cup, "mug").ok());
  ASSERT_TRUE(p->renameClass(*cup, "mug").ok());  // same name: no-op
  EXPECT_EQ(p->renameClass(*cup, "hand").message(), "class name 'hand' is already used");
  EXPECT_EQ(p->renameClass(99, "z").message(), "class 99 does not exist");
  ASSERT_TRUE(p->recolorClass(*cup, "#00AA00").ok());
  EXPECT_FALSE(p->recolorClass(*cup, "00aa00").ok());
  EXPECT_EQ(p->recolorClass(99, "#000000").message(), "class 99 does not exist");
  auto mug = p->classByName("mug");
  ASSERT_TRUE(mug.ok() && mug->has_value());
  EXPECT_EQ((*mug)->id, *cup);
  EXPECT_EQ((*mug)->color, "#00aa00");
  auto gone = p->classByName("cup");
  ASSERT_TRUE(gone.ok());
  EXPECT_FALSE(gone->has_value());
}

TEST_F(ProjectTest, DeleteClassCascadesItsMasksOnly) {
  auto p = make();
  auto img = p->addImage("a", randomImage(20, 10, CV_8UC1, 1));
  auto img2 = p->addImage("b", randomImage(20, 10, CV_8UC1, 2));
  auto hand = p->addClass("hand");
  auto cup = p->addClass("cup");
  ASSERT_TRUE(img.ok() && img2.ok() && hand.ok() && cup.ok());
  const cv::Mat mask = cv::Mat::ones(10, 20, CV_8UC1);
  for (int i = 0; i < 3; ++i) ASSERT_TRUE(p->saveMask(*img, *hand, mask).ok());
  ASSERT_TRUE(p->saveMask(*img2, *hand, mask).ok());
  ASSERT_TRUE(p->saveMask(*img, *cup, mask).ok());
  auto count = p->maskCountOfClass(*hand);
  ASSERT_TRUE(count.ok());
  EXPECT_EQ(*count, 4);
  EXPECT_EQ(*p->maskCountOfClass(*cup), 1);
  EXPECT_EQ(p->maskCountOfClass(77).message(), "class 77 does not exist");

  ASSERT_TRUE(p->deleteClass(*hand).ok());
  EXPECT_EQ(rawInt(p->handle(), "SELECT count(*) FROM masks WHERE class_id = " +
                                    std::to_string(*hand)),
            0);
  EXPECT_EQ(rawInt(p->handle(), "SELECT count(*) FROM masks"), 1);
  EXPECT_EQ(p->classes()->size(), 1u);
  EXPECT_EQ(p->deleteClass(*hand).message(), "class " + std::to_string(*hand) + " does not exist");
  EXPECT_EQ(p->images()->size(), 2u);  // images stay
}

// ---- masks ------------------------------------------------------------------------------------

TEST_F(ProjectTest, MaskRevisionsAppendAndLoad) {
  auto p = make();
  auto img = p->addImage("img_004", randomImage(32, 24, CV_8UC3, 1));
  auto cls = p->addClass("hand");
  ASSERT_TRUE(img.ok() && cls.ok());

  auto none = p->loadMask(*img, *cls);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());

  cv::Mat first = cv::Mat::zeros(24, 32, CV_8UC1);
  first(cv::Rect(2, 2, 5, 4)).setTo(7);  // any non-zero is foreground
  auto r1 = p->saveMask(*img, *cls, first, "brush");
  ASSERT_TRUE(r1.ok()) << r1.message();
  EXPECT_EQ(r1->revision, 1);
  EXPECT_EQ(r1->foreground, 20);
  EXPECT_EQ(r1->note, "brush");
  EXPECT_EQ(r1->imageId, *img);
  EXPECT_EQ(r1->classId, *cls);
  EXPECT_FALSE(r1->created.empty());

  cv::Mat second = cv::Mat::zeros(24, 32, CV_8UC1);
  second(cv::Rect(10, 10, 3, 3)).setTo(255);
  auto r2 = p->saveMask(*img, *cls, second);
  ASSERT_TRUE(r2.ok());
  EXPECT_EQ(r2->revision, 2);
  EXPECT_EQ(r2->foreground, 9);

  auto latest = p->loadMask(*img, *cls);
  ASSERT_TRUE(latest.ok() && latest->has_value());
  EXPECT_TRUE(sameMat(**latest, second));
  auto old = p->loadMask(*img, *cls, 1);
  ASSERT_TRUE(old.ok() && old->has_value());
  cv::Mat expected = first != 0;  // stored as 0/255
  EXPECT_TRUE(sameMat(**old, expected));
  auto missing = p->loadMask(*img, *cls, 9);
  ASSERT_TRUE(missing.ok());
  EXPECT_FALSE(missing->has_value());

  auto revs = p->maskRevisions(*img, *cls);
  ASSERT_TRUE(revs.ok());
  ASSERT_EQ(revs->size(), 2u);
  EXPECT_EQ((*revs)[0].revision, 1);
  EXPECT_EQ((*revs)[1].revision, 2);
  EXPECT_EQ((*revs)[0].foreground, 20);

  EXPECT_EQ(p->loadMask(555, *cls).message(), "image 555 does not exist");
  EXPECT_EQ(p->loadMask(*img, 555).message(), "class 555 does not exist");
  EXPECT_EQ(p->maskRevisions(*img, 555).message(), "class 555 does not exist");
}

TEST_F(ProjectTest, SaveMaskRefusesBadInput) {
  auto p = make();
  auto img = p->addImage("img_004", randomImage(320, 240, CV_8UC1, 1));
  auto cls = p->addClass("hand");
  ASSERT_TRUE(img.ok() && cls.ok());
  auto wrongSize = p->saveMask(*img, *cls, cv::Mat::zeros(480, 640, CV_8UC1));
  ASSERT_FALSE(wrongSize.ok());
  EXPECT_EQ(wrongSize.message(), "mask is 640x480 but image 'img_004' is 320x240");
  auto colour = p->saveMask(*img, *cls, cv::Mat::zeros(240, 320, CV_8UC3));
  ASSERT_FALSE(colour.ok());
  EXPECT_EQ(colour.message(),
            "mask for image 'img_004' is 8-bit unsigned with 3 channels; masks are 8-bit "
            "single-channel");
  EXPECT_FALSE(p->saveMask(*img, *cls, cv::Mat::zeros(240, 320, CV_32FC1)).ok());
  EXPECT_EQ(p->saveMask(*img, *cls, cv::Mat()).message(), "mask for image 'img_004' is empty");
  EXPECT_EQ(p->saveMask(999, *cls, cv::Mat::zeros(240, 320, CV_8UC1)).message(),
            "image 999 does not exist");
  EXPECT_EQ(p->saveMask(*img, 999, cv::Mat::zeros(240, 320, CV_8UC1)).message(),
            "class 999 does not exist");
  EXPECT_EQ(rawInt(p->handle(), "SELECT count(*) FROM masks"), 0);
}

TEST_F(ProjectTest, OlderRevisionsNeverChange) {
  auto p = make();
  auto img = p->addImage("a", randomImage(64, 48, CV_8UC1, 3));
  auto cls = p->addClass("hand");
  ASSERT_TRUE(img.ok() && cls.ok());
  cv::Mat mask = cv::Mat::zeros(48, 64, CV_8UC1);
  cv::circle(mask, {20, 20}, 9, 255, -1);
  ASSERT_TRUE(p->saveMask(*img, *cls, mask).ok());
  const std::string rev1 = "SELECT png FROM masks WHERE revision = 1";
  const auto bytes1 = rawBlob(p->handle(), rev1);
  const auto created1 = p->maskRevisions(*img, *cls)->at(0).created;
  ASSERT_FALSE(bytes1.empty());
  for (int i = 0; i < 5; ++i) {
    cv::circle(mask, {30 + i, 25}, 5, 255, -1);
    ASSERT_TRUE(p->saveMask(*img, *cls, mask).ok());
  }
  EXPECT_EQ(rawBlob(p->handle(), rev1), bytes1);
  EXPECT_EQ(p->maskRevisions(*img, *cls)->at(0).created, created1);
  EXPECT_EQ(p->maskRevisions(*img, *cls)->size(), 6u);
  // The database itself refuses to rewrite a revision.
  char* err = nullptr;
  EXPECT_NE(sqlite3_exec(p->handle(), "UPDATE masks SET png = x'00' WHERE revision = 1", nullptr,
                         nullptr, &err),
            SQLITE_OK);
  EXPECT_NE(std::string(err ? err : "").find("never rewritten"), std::string::npos);
  sqlite3_free(err);
  EXPECT_EQ(rawBlob(p->handle(), rev1), bytes1);
}

TEST_F(ProjectTest, RestoreRevisionAppendsCopy) {
  auto p = make();
  auto img = p->addImage("a", randomImage(30, 20, CV_8UC1, 3));
  auto cls = p->addClass("hand");
  ASSERT_TRUE(img.ok() && cls.ok());
  cv::Mat m1 = cv::Mat::zeros(20, 30, CV_8UC1);
  m1(cv::Rect(0, 0, 10, 10)).setTo(255);
  cv::Mat m2 = cv::Mat::zeros(20, 30, CV_8UC1);
  ASSERT_TRUE(p->saveMask(*img, *cls, m1).ok());
  ASSERT_TRUE(p->saveMask(*img, *cls, m2).ok());
  auto restored = p->restoreMaskRevision(*img, *cls, 1);
  ASSERT_TRUE(restored.ok()) << restored.message();
  EXPECT_EQ(restored->revision, 3);
  EXPECT_EQ(restored->note, "restore of revision 1");
  EXPECT_EQ(restored->foreground, 100);
  auto latest = p->loadMask(*img, *cls);
  ASSERT_TRUE(latest.ok() && latest->has_value());
  EXPECT_TRUE(sameMat(**latest, m1));
  EXPECT_EQ(rawBlob(p->handle(), "SELECT png FROM masks WHERE revision = 3"),
            rawBlob(p->handle(), "SELECT png FROM masks WHERE revision = 1"));
  EXPECT_EQ(p->maskRevisions(*img, *cls)->size(), 3u);

  auto bad = p->restoreMaskRevision(*img, *cls, 8);
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "image 'a' has no revision 8 of its 'hand' mask");
  EXPECT_EQ(p->maskRevisions(*img, *cls)->size(), 3u);
}

TEST_F(ProjectTest, LatestMasksPerImage) {
  auto p = make();
  auto a = p->addImage("a", randomImage(8, 8, CV_8UC1, 1));
  auto b = p->addImage("b", randomImage(8, 8, CV_8UC1, 2));
  auto c = p->addImage("c", randomImage(8, 8, CV_8UC1, 3));
  auto hand = p->addClass("hand");
  auto cup = p->addClass("cup");
  const cv::Mat m = cv::Mat::ones(8, 8, CV_8UC1);
  ASSERT_TRUE(p->saveMask(*a, *hand, m).ok());
  ASSERT_TRUE(p->saveMask(*a, *hand, m).ok());
  ASSERT_TRUE(p->saveMask(*b, *hand, m).ok());
  ASSERT_TRUE(p->saveMask(*c, *cup, m).ok());
  auto latest = p->latestMasks(*hand);
  ASSERT_TRUE(latest.ok());
  ASSERT_EQ(latest->size(), 2u);
  EXPECT_EQ((*latest)[0].imageId, *a);
  EXPECT_EQ((*latest)[0].revision, 2);
  EXPECT_EQ((*latest)[1].imageId, *b);
  EXPECT_EQ((*latest)[1].revision, 1);
  EXPECT_EQ(p->latestMasks(*cup)->size(), 1u);
  EXPECT_EQ(p->latestMasks(31).message(), "class 31 does not exist");
}

TEST_F(ProjectTest, LargeMaskRoundTrip) {
  auto p = make();
  auto img = p->addImage("cam", randomImage(1280, 960, CV_8UC3, 11));
  auto cls = p->addClass("hand");
  ASSERT_TRUE(img.ok() && cls.ok());
  cv::Mat mask = cv::Mat::zeros(960, 1280, CV_8UC1);
  cv::ellipse(mask, {640, 480}, {300, 200}, 30, 0, 360, 255, -1);
  auto saved = p->saveMask(*img, *cls, mask);
  ASSERT_TRUE(saved.ok());
  EXPECT_EQ(saved->foreground, cv::countNonZero(mask));
  auto back = p->loadMask(*img, *cls);
  ASSERT_TRUE(back.ok() && back->has_value());
  EXPECT_TRUE(sameMat(**back, mask));
}

TEST_F(ProjectTest, OddSizedMasksRoundTrip) {
  // Masks are stored as 1-bit PNGs: widths that are not a multiple of 8 must survive the packing.
  auto p = make();
  auto cls = p->addClass("hand");
  ASSERT_TRUE(cls.ok());
  for (cv::Size size : {cv::Size(1, 1), cv::Size(33, 17), cv::Size(7, 300), cv::Size(1001, 3)}) {
    auto img = p->addImage("img_" + std::to_string(size.width) + "x" + std::to_string(size.height),
                           randomImage(size.width, size.height, CV_8UC1, std::uint64_t(size.area())));
    ASSERT_TRUE(img.ok()) << img.message();
    cv::Mat mask = randomImage(size.width, size.height, CV_8UC1, 77);
    auto saved = p->saveMask(*img, *cls, mask);
    ASSERT_TRUE(saved.ok()) << saved.message();
    EXPECT_EQ(saved->foreground, cv::countNonZero(mask));
    auto back = p->loadMask(*img, *cls);
    ASSERT_TRUE(back.ok() && back->has_value()) << back.message();
    cv::Mat expected = mask != 0;
    EXPECT_TRUE(sameMat(**back, expected)) << size;
  }
}

// ---- transactions -----------------------------------------------------------------------------

TEST_F(ProjectTest, TransactionRollsBackOnErrorAndException) {
  auto p = make();
  auto r = p->transaction([&]() -> handeye::Result<void> {
    if (!p->addClass("a").ok()) return handeye::fail("unexpected");
    if (!p->addClass("b").ok()) return handeye::fail("unexpected");
    return handeye::fail("user cancelled");
  });
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "user cancelled");
  EXPECT_EQ(p->classes()->size(), 0u);

  auto t = p->transaction([&]() -> handeye::Result<void> {
    (void)p->addClass("c");
    throw std::runtime_error("boom");
  });
  ASSERT_FALSE(t.ok());
  EXPECT_NE(t.message().find("boom"), std::string::npos);
  EXPECT_EQ(p->classes()->size(), 0u);

  // A failed nested call rolls back only its own part; the outer transaction commits the rest.
  auto n = p->transaction([&]() -> handeye::Result<void> {
    if (!p->addClass("kept").ok()) return handeye::fail("unexpected");
    auto dup = p->addClass("kept");  // fails inside its savepoint
    if (dup.ok()) return handeye::fail("duplicate accepted");
    auto inner = p->transaction([&]() -> handeye::Result<void> {
      (void)p->addClass("dropped");
      return handeye::fail("inner failure");
    });
    if (inner.ok()) return handeye::fail("inner succeeded");
    return handeye::success();
  });
  ASSERT_TRUE(n.ok()) << n.message();
  auto names = p->classes();
  ASSERT_TRUE(names.ok());
  ASSERT_EQ(names->size(), 1u);
  EXPECT_EQ((*names)[0].name, "kept");
  EXPECT_TRUE(sqlite3_get_autocommit(p->handle()));  // nothing left open
}

TEST_F(ProjectTest, TransactionIsInvisibleToOthersUntilCommit) {
  auto writer = make();
  auto reader = Project::open(file(), true);
  ASSERT_TRUE(reader.ok()) << reader.message();
  auto r = writer->transaction([&]() -> handeye::Result<void> {
    if (!writer->addClass("hand").ok()) return handeye::fail("add failed");
    // WAL: the reader is not blocked and sees the last committed state.
    auto seen = (*reader)->classes();
    if (!seen.ok()) return handeye::fail("reader blocked: " + seen.message());
    if (!seen->empty()) return handeye::fail("reader saw an uncommitted class");
    return handeye::success();
  });
  ASSERT_TRUE(r.ok()) << r.message();
  auto seen = (*reader)->classes();
  ASSERT_TRUE(seen.ok());
  ASSERT_EQ(seen->size(), 1u);
  EXPECT_EQ((*seen)[0].name, "hand");
}

TEST_F(ProjectTest, SecondWriterWaitsForFirst) {
  auto a = make();
  auto b = Project::open(file());
  ASSERT_TRUE(b.ok()) << b.message();
  std::thread other;
  auto r = a->transaction([&]() -> handeye::Result<void> {
    if (!a->addClass("first").ok()) return handeye::fail("add failed");
    // b's write waits on the busy timeout and succeeds after a commits.
    other = std::thread([&] { EXPECT_TRUE((*b)->addClass("second").ok()); });
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    return handeye::success();
  });
  other.join();
  ASSERT_TRUE(r.ok());
  auto all = a->classes();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].name, "first");
  EXPECT_EQ((*all)[1].name, "second");
}

// ---- artefacts --------------------------------------------------------------------------------

TEST_F(ProjectTest, Artefacts) {
  auto p = make();
  const std::vector<std::uint8_t> code = {'i', 'n', 't', ' ', 'x', ';'};
  auto a = p->addArtefact("cgp-export", "hand_filter.cpp", code, R"({"run": 1})");
  auto b = p->addArtefact("genome", "best", {1, 2, 3});
  auto c = p->addArtefact("cgp-export", "hand_filter2.cpp", {});
  ASSERT_TRUE(a.ok() && b.ok() && c.ok()) << a.message() << b.message() << c.message();
  auto exports = p->artefacts("cgp-export");
  ASSERT_TRUE(exports.ok());
  ASSERT_EQ(exports->size(), 2u);
  EXPECT_EQ((*exports)[0].id, *c);  // newest first
  EXPECT_EQ((*exports)[1].name, "hand_filter.cpp");
  EXPECT_TRUE((*exports)[1].data.empty());  // listing carries no data
  EXPECT_EQ((*exports)[1].metaJson, R"({"run": 1})");
  EXPECT_EQ(p->artefacts()->size(), 3u);
  auto full = p->artefact(*a);
  ASSERT_TRUE(full.ok());
  EXPECT_EQ(full->data, code);
  EXPECT_EQ(full->kind, "cgp-export");
  EXPECT_EQ(p->artefact(*b)->metaJson, "{}");
  EXPECT_TRUE(p->artefact(*c)->data.empty());

  EXPECT_EQ(p->artefact(42).message(), "artefact 42 does not exist");
  EXPECT_EQ(p->addArtefact("genome", "g", {}, "{not json").message(),
            "metadata of artefact 'g' is not valid JSON");
  EXPECT_FALSE(p->addArtefact("", "g", {}).ok());
  EXPECT_FALSE(p->addArtefact("genome", "", {}).ok());
  EXPECT_EQ(p->artefacts()->size(), 3u);
}

// ---- runs -------------------------------------------------------------------------------------

TEST_F(ProjectTest, RunLifecycle) {
  auto p = make();
  RunRecord in;
  in.seed = 0xfedcba9876543210ull;  // above INT64_MAX: stored as its bit pattern
  in.className = "hand";
  in.engineVersion = "0.1.0";
  in.settingsJson = R"({"islands": 8})";
  in.datasetJson = R"({"train": [1, 2]})";
  auto id = p->createRun(in);
  ASSERT_TRUE(id.ok()) << id.message();
  auto out = p->run(*id);
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->status, "running");
  EXPECT_EQ(out->seed, in.seed);
  EXPECT_EQ(out->className, "hand");
  EXPECT_EQ(out->engineVersion, "0.1.0");
  EXPECT_EQ(out->settingsJson, in.settingsJson);
  EXPECT_EQ(out->datasetJson, in.datasetJson);
  EXPECT_TRUE(out->resultJson.empty());
  EXPECT_EQ(out->created, out->updated);

  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(p->setRunStatus(*id, "paused").ok());
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(p->setRunStatus(*id, "finished", R"({"mcc": 0.9})").ok());
  auto done = p->run(*id);
  ASSERT_TRUE(done.ok());
  EXPECT_EQ(done->status, "finished");
  EXPECT_EQ(done->resultJson, R"({"mcc": 0.9})");
  EXPECT_EQ(done->created, out->created);
  EXPECT_GT(done->updated, out->updated);
  ASSERT_TRUE(p->setRunStatus(*id, "stopped").ok());  // empty result keeps the stored one
  EXPECT_EQ(p->run(*id)->resultJson, R"({"mcc": 0.9})");

  EXPECT_EQ(p->setRunStatus(*id, "exploded").message(),
            "cannot set the status of run " + std::to_string(*id) +
                ": unknown status 'exploded' (expected running, paused, stopped, finished or "
                "failed)");
  EXPECT_EQ(p->run(*id)->status, "stopped");
  EXPECT_EQ(p->setRunStatus(42, "failed").message(), "run 42 does not exist");
  EXPECT_EQ(p->run(42).message(), "run 42 does not exist");
  RunRecord bad;
  bad.status = "walking";
  EXPECT_FALSE(p->createRun(bad).ok());

  auto second = p->createRun(RunRecord{});
  ASSERT_TRUE(second.ok());
  auto all = p->runs();
  ASSERT_TRUE(all.ok());
  ASSERT_EQ(all->size(), 2u);
  EXPECT_EQ((*all)[0].id, *id);
  EXPECT_EQ((*all)[1].id, *second);
}

TEST_F(ProjectTest, RunStoreOwnsTheRunTables) {
  auto p = make();
  ASSERT_TRUE(p);
  // Schema steps 2 and 3 are the run store's own migrations.
  EXPECT_STREQ(detail::migrationSql(2), detail::runStoreMigration(2));
  EXPECT_STREQ(detail::migrationSql(3), detail::runStoreMigration(3));
  EXPECT_NE(std::string(detail::runStoreMigration(2)).find("CREATE TABLE runs"), std::string::npos);
  EXPECT_NE(std::string(detail::runStoreMigration(3)).find("run_generations"), std::string::npos);
  RunStore store = p->runStore();
  RunRecord r;
  r.seed = 42;
  r.className = "hand";
  r.engineVersion = "1";
  auto id = store.createRun(r);
  ASSERT_TRUE(id.ok()) << id.message();
  // The store and Project's forwarders see the same rows.
  auto viaProject = p->run(*id);
  ASSERT_TRUE(viaProject.ok()) << viaProject.message();
  EXPECT_EQ(viaProject->seed, 42u);
  EXPECT_EQ(viaProject->status, "running");
  EpochWrite epoch;
  epoch.stats.push_back(GenerationStat{0, 1, 10, 50, 0.4, 0.6, 1.5});
  ASSERT_TRUE(p->writeEpoch(*id, epoch).ok());
  auto stats = store.generationStats(*id);
  ASSERT_TRUE(stats.ok());
  ASSERT_EQ(stats->size(), 1u);
  EXPECT_EQ((*stats)[0].evaluations, 50);
  EXPECT_EQ(store.run(*id + 1).message(), "run " + std::to_string(*id + 1) + " does not exist");
  p.reset();
  auto ro = Project::open(file(), true);
  ASSERT_TRUE(ro.ok());
  EXPECT_EQ((*ro)->runStore().setRunStatus(*id, "finished").message(),
            "cannot set the status of run " + std::to_string(*id) + ": project '" + file().string() +
                "' is open read-only");
}

TEST_F(ProjectTest, EpochsAreIncremental) {
  auto p = make();
  auto run = p->createRun(RunRecord{});
  ASSERT_TRUE(run.ok());
  auto other = p->createRun(RunRecord{});
  ASSERT_TRUE(other.ok());

  auto none = p->latestCheckpoint(*run);
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());

  EpochWrite e1;
  for (int island = 0; island < 3; ++island)
    e1.stats.push_back({0, island, 10, 50 * (island + 1), 0.5 - 0.1 * island, 0.7, 1.5});
  BestRecord best;
  best.generation = 10;
  best.evaluations = 150;
  best.island = 2;
  best.trainFitness = 0.3;
  best.trainMcc = 0.7;
  best.trainIou = 0.6;
  best.validationMcc = 0.65;
  best.validationIou = 0.55;
  best.genomeJson = R"({"nodes": []})";
  e1.bests.push_back(best);
  e1.checkpoint = Checkpoint{0, 10, 150, R"({"state": 1})", ""};
  ASSERT_TRUE(p->writeEpoch(*run, e1).ok());
  ASSERT_TRUE(p->writeEpoch(*other, e1).ok());

  auto stats = p->generationStats(*run);
  ASSERT_TRUE(stats.ok());
  ASSERT_EQ(stats->size(), 3u);
  EXPECT_EQ((*stats)[1].island, 1);
  EXPECT_EQ((*stats)[1].generation, 10);
  EXPECT_EQ((*stats)[1].evaluations, 100);
  EXPECT_DOUBLE_EQ((*stats)[1].bestFitness, 0.4);
  EXPECT_DOUBLE_EQ((*stats)[1].meanFitness, 0.7);
  EXPECT_DOUBLE_EQ((*stats)[1].seconds, 1.5);
  EXPECT_LT((*stats)[0].rowId, (*stats)[2].rowId);
  const std::int64_t seenStats = stats->back().rowId;
  auto bests = p->bests(*run);
  ASSERT_TRUE(bests.ok());
  ASSERT_EQ(bests->size(), 1u);
  EXPECT_EQ((*bests)[0].genomeJson, best.genomeJson);
  EXPECT_DOUBLE_EQ((*bests)[0].validationIou, 0.55);
  EXPECT_EQ((*bests)[0].island, 2);
  const std::int64_t seenBests = bests->back().rowId;

  EpochWrite e2;
  e2.stats.push_back({0, 0, 20, 400, 0.2, 0.4, 3.0});
  best.generation = 20;
  best.trainFitness = 0.2;
  e2.bests.push_back(best);
  e2.checkpoint = Checkpoint{0, 20, 400, R"({"state": 2})", ""};
  ASSERT_TRUE(p->writeEpoch(*run, e2).ok());

  auto newer = p->generationStats(*run, seenStats);
  ASSERT_TRUE(newer.ok());
  ASSERT_EQ(newer->size(), 1u);
  EXPECT_EQ((*newer)[0].generation, 20);
  auto newBests = p->bests(*run, seenBests);
  ASSERT_TRUE(newBests.ok());
  ASSERT_EQ(newBests->size(), 1u);
  EXPECT_EQ((*newBests)[0].generation, 20);
  auto cp = p->latestCheckpoint(*run);
  ASSERT_TRUE(cp.ok() && cp->has_value());
  EXPECT_EQ((*cp)->generation, 20);
  EXPECT_EQ((*cp)->evaluations, 400);
  EXPECT_EQ((*cp)->stateJson, R"({"state": 2})");
  EXPECT_FALSE((*cp)->created.empty());
  EXPECT_EQ(p->generationStats(*other)->size(), 3u);  // runs do not mix
  EXPECT_EQ((*p->latestCheckpoint(*other))->generation, 10);

  EXPECT_EQ(p->writeEpoch(999, e1).message(), "run 999 does not exist");
  EXPECT_EQ(p->generationStats(999).message(), "run 999 does not exist");
  EXPECT_EQ(p->bests(999).message(), "run 999 does not exist");
  EXPECT_EQ(p->latestCheckpoint(999).message(), "run 999 does not exist");

  // An epoch is all or nothing: rolled back inside an outer transaction, none of it remains.
  auto cancelled = p->transaction([&]() -> handeye::Result<void> {
    if (!p->writeEpoch(*run, e2).ok()) return handeye::fail("write failed");
    return handeye::fail("cancelled");
  });
  ASSERT_FALSE(cancelled.ok());
  EXPECT_EQ(p->generationStats(*run)->size(), 4u);
  EXPECT_EQ(p->bests(*run)->size(), 2u);

  // Statistics rows are insert-only.
  EXPECT_NE(sqlite3_exec(p->handle(), "UPDATE run_generations SET island = 5", nullptr, nullptr,
                         nullptr),
            SQLITE_OK);
}

TEST_F(ProjectTest, ReaderSeesWholeEpochs) {
  auto writer = make();
  auto run = writer->createRun(RunRecord{});
  ASSERT_TRUE(run.ok());
  auto reader = Project::open(file(), true);
  ASSERT_TRUE(reader.ok());
  std::int64_t after = 0;
  std::size_t total = 0;
  for (int epoch = 0; epoch < 5; ++epoch) {
    EpochWrite e;
    for (int island = 0; island < 8; ++island)
      e.stats.push_back({0, island, epoch, 0, 1.0, 1.0, 0.0});
    ASSERT_TRUE(writer->writeEpoch(*run, e).ok());
    auto fresh = (*reader)->generationStats(*run, after);
    ASSERT_TRUE(fresh.ok());
    ASSERT_EQ(fresh->size(), 8u);  // a whole epoch, nothing twice
    EXPECT_EQ(fresh->front().generation, epoch);
    after = fresh->back().rowId;
    total += fresh->size();
  }
  EXPECT_EQ(total, 40u);
}

// ---- crash safety -----------------------------------------------------------------------------

cv::Mat crashImage(int i) { return randomImage(192, 144, CV_8UC3, 1000 + i); }

TEST_F(ProjectTest, SigkillLeavesEveryCommittedImage) {
  ASSERT_TRUE(make());  // create and close
  // A reader in this process watches the child's commits as they happen (WAL across processes).
  auto watcher = Project::open(file(), true);
  ASSERT_TRUE(watcher.ok()) << watcher.message();
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    // exec a fresh copy of this binary: no state (OpenCV threads, gtest) crosses the fork.
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl("/proc/self/exe", "test_project", "--sigkill-writer", file().c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  std::vector<std::string> done;
  std::string buffer;
  bool killed = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(45);
  for (;;) {
    pollfd pfd{fds[0], POLLIN, 0};
    if (::poll(&pfd, 1, 1000) <= 0) {
      if (std::chrono::steady_clock::now() > deadline) break;
      continue;
    }
    char chunk[4096];
    const ssize_t n = ::read(fds[0], chunk, sizeof chunk);
    if (n <= 0) break;
    buffer.append(chunk, std::size_t(n));
    for (std::size_t nl; (nl = buffer.find('\n')) != std::string::npos; buffer.erase(0, nl + 1)) {
      const std::string line = buffer.substr(0, nl);
      if (line.rfind("done ", 0) == 0) {
        done.push_back(line.substr(5));
        if (!killed) {
          auto seen = (*watcher)->imageByName(done.back());
          EXPECT_TRUE(seen.ok() && seen->has_value())
              << done.back() << " was committed but is not visible to a reader: " << seen.message();
        }
      } else {
        ADD_FAILURE() << "child: " << line;
      }
    }
    if (!killed && done.size() >= 20) {
      ::kill(pid, SIGKILL);
      killed = true;  // keep reading what it reported before dying
    }
  }
  if (!killed) ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ::close(fds[0]);
  ASSERT_TRUE(killed) << "child reported only " << done.size() << " images";
  ASSERT_TRUE(WIFSIGNALED(status));
  EXPECT_EQ(WTERMSIG(status), SIGKILL);

  watcher->reset();
  auto p = Project::open(file());
  ASSERT_TRUE(p.ok()) << p.message();
  auto check = (*p)->integrityCheck();
  ASSERT_TRUE(check.ok());
  EXPECT_EQ(*check, "ok");
  auto all = (*p)->images();
  ASSERT_TRUE(all.ok());
  EXPECT_GE(all->size(), done.size());
  for (const std::string& name : done) {
    auto info = (*p)->imageByName(name);
    ASSERT_TRUE(info.ok() && info->has_value()) << name << " was reported but is missing";
    auto pixels = (*p)->loadImage((*info)->id);
    ASSERT_TRUE(pixels.ok()) << pixels.message();
    EXPECT_TRUE(sameMat(*pixels, crashImage(std::stoi(name.substr(4))))) << name;
  }
}

/// Child side of the SIGKILL test: adds images until killed, reporting each commit.
int sigkillWriter(const char* path) {
  auto p = Project::open(path);
  if (!p.ok()) {
    std::printf("error %s\n", p.message().c_str());
    return 2;
  }
  for (int i = 0; i < 100000; ++i) {
    const std::string name = "img_" + std::to_string(i);
    auto id = (*p)->addImage(name, crashImage(i));
    if (!id.ok()) {
      std::printf("error %s\n", id.message().c_str());
      return 2;
    }
    std::printf("done %s\n", name.c_str());
    std::fflush(stdout);
  }
  return 0;
}


// ---- backups and the side files ----------------------------------------------------------------

/// Names of the entries of a folder, sorted.
std::set<std::string> folderEntries(const fs::path& dir) {
  std::set<std::string> out;
  for (const auto& e : fs::directory_iterator(dir)) out.insert(e.path().filename().string());
  return out;
}

/// Checks a backup: integrity_check passes, no side file is needed (journal mode DELETE in the
/// header), and it holds img_0 .. img_{n-1} with their exact pixels for some n >= atLeast.
/// Returns n.
std::size_t expectCompleteCopy(const fs::path& copy, std::size_t atLeast) {
  const std::vector<char> header = fileBytes(copy);
  EXPECT_GE(header.size(), 100u);
  if (header.size() < 100) return 0;
  // Bytes 18 / 19: file format write / read version, 1 = rollback journal, 2 = WAL.
  EXPECT_EQ(int(header[18]), 1) << copy << " still says WAL";
  EXPECT_EQ(int(header[19]), 1) << copy;
  EXPECT_FALSE(fs::exists(copy.string() + "-wal"));
  auto p = Project::open(copy, true);
  EXPECT_TRUE(p.ok()) << p.message();
  if (!p.ok()) return 0;
  auto check = (*p)->integrityCheck();
  EXPECT_TRUE(check.ok() && *check == "ok") << check.message() << (check.ok() ? *check : "");
  auto images = (*p)->images();
  EXPECT_TRUE(images.ok()) << images.message();
  if (!images.ok()) return 0;
  EXPECT_GE(images->size(), atLeast) << copy << " lost committed images";
  for (std::size_t i = 0; i < images->size(); ++i) {
    const ImageInfo& info = (*images)[i];
    EXPECT_EQ(info.name, "img_" + std::to_string(i)) << "the copy is not one committed state";
    if (i % 7 != 0 && i + 1 != images->size()) continue;  // pixels of a sample (decoding is slow)
    auto pixels = (*p)->loadImage(info.id);
    EXPECT_TRUE(pixels.ok()) << pixels.message();
    if (pixels.ok()) {
      EXPECT_TRUE(sameMat(*pixels, crashImage(int(i)))) << info.name;
    }
  }
  return images->size();
}

TEST_F(ProjectTest, BackupWhileAnotherThreadWritesHoldsEveryCommittedRow) {
  ASSERT_TRUE(make());
  std::atomic<int> committed{0};
  std::atomic<bool> stop{false};
  std::string writerError;
  std::thread writer([&] {
    auto w = Project::open(file());
    if (!w.ok()) {
      writerError = w.message();
      return;
    }
    for (int i = 0; !stop && i < 400; ++i) {
      auto id = (*w)->addImage("img_" + std::to_string(i), crashImage(i));
      if (!id.ok()) {
        writerError = id.message();
        return;
      }
      ++committed;
    }
  });
  while (committed < 3 && writerError.empty()) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  auto source = Project::open(file(), true);
  ASSERT_TRUE(source.ok()) << source.message();
  std::vector<std::size_t> counts;
  for (int k = 0; k < 4; ++k) {
    const int before = committed;
    const fs::path out = file("copy" + std::to_string(k) + ".handeye");
    auto b = (*source)->backup(out);
    ASSERT_TRUE(b.ok()) << b.message();
    EXPECT_EQ(b->file, out);
    EXPECT_EQ(b->bytes, std::int64_t(fs::file_size(out)));
    counts.push_back(expectCompleteCopy(out, std::size_t(before)));
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
  }
  stop = true;
  writer.join();
  ASSERT_TRUE(writerError.empty()) << writerError;
  // The writer went on between the copies (else the test would prove nothing about concurrency).
  EXPECT_LT(counts.front(), std::size_t(committed.load()));
  // Nothing but the project, its side files and the copies is left in the folder.
  for (const std::string& name : folderEntries(m_dir))
    EXPECT_TRUE(name.rfind("p.handeye", 0) == 0 || name.rfind("copy", 0) == 0) << name;
}

TEST_F(ProjectTest, BackupWhileAnotherProcessWrites) {
  ASSERT_TRUE(make());
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::dup2(fds[1], STDOUT_FILENO);
    ::close(fds[0]);
    ::close(fds[1]);
    ::execl("/proc/self/exe", "test_project", "--sigkill-writer", file().c_str(),
            static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(fds[1]);
  FILE* in = ::fdopen(fds[0], "r");
  ASSERT_NE(in, nullptr);
  auto source = Project::open(file(), true);
  ASSERT_TRUE(source.ok()) << source.message();
  char line[256];
  int done = 0;
  std::vector<std::size_t> counts;
  while (counts.size() < 3 && std::fgets(line, sizeof line, in)) {
    ASSERT_EQ(std::strncmp(line, "done ", 5), 0) << line;
    if (++done % 8 != 0) continue;
    // Every image reported so far is committed: the copy must hold it.
    const fs::path out = file("copy" + std::to_string(counts.size()) + ".handeye");
    auto b = (*source)->backup(out);
    ASSERT_TRUE(b.ok()) << b.message();
    counts.push_back(expectCompleteCopy(out, std::size_t(done)));
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ::waitpid(pid, &status, 0);
  std::fclose(in);
  ASSERT_EQ(counts.size(), 3u);
  EXPECT_LT(counts[0], counts[2]);
}

TEST_F(ProjectTest, BackupRefusesBadOutputAndLeavesNothing) {
  const fs::path src = populated();
  auto p = Project::open(src, true);
  ASSERT_TRUE(p.ok()) << p.message();
  const fs::path existing = file("existing.handeye");
  writeBytes(existing, {'k', 'e', 'e', 'p'});
  fs::create_directory(m_dir / "folder");
  writeBytes(m_dir / "plain-file", {'x'});
  const std::set<std::string> before = folderEntries(m_dir);

  struct Case {
    fs::path out;
    std::string words;
  };
  const std::vector<Case> cases = {
      {existing, "the file already exists"},
      {m_dir / "no-such-folder" / "c.handeye", "folder '" + (m_dir / "no-such-folder").string() + "' does not exist"},
      {m_dir / "folder", "it is a folder"},
      {m_dir / "plain-file" / "c.handeye", "is not a folder"},
      {src, "it is the project itself"},
  };
  for (const Case& c : cases) {
    auto b = (*p)->backup(c.out);
    ASSERT_FALSE(b.ok()) << c.out;
    EXPECT_NE(b.message().find(c.words), std::string::npos) << b.message();
    EXPECT_EQ(b.message().rfind("cannot back up project '" + src.string() + "' to '", 0), 0)
        << b.message();
    EXPECT_EQ(b.message().find('\n'), std::string::npos) << b.message();
  }
  // The project itself is refused with replace as well.
  EXPECT_FALSE((*p)->backup(src, true).ok());
  EXPECT_EQ(folderEntries(m_dir), before);
  EXPECT_EQ(fileBytes(existing), std::vector<char>({'k', 'e', 'e', 'p'}));
  EXPECT_TRUE(folderEntries(m_dir / "folder").empty());

  // replace = true overwrites a file with a complete copy.
  auto replaced = (*p)->backup(existing, true);
  ASSERT_TRUE(replaced.ok()) << replaced.message();
  auto copy = Project::open(existing, true);
  ASSERT_TRUE(copy.ok()) << copy.message();
  EXPECT_EQ((*copy)->images()->size(), 8u);
  auto cls = (*copy)->classByName("hand");
  ASSERT_TRUE(cls.ok() && cls->has_value());
  EXPECT_EQ((*copy)->latestMasks((*cls)->id)->size(), 8u);
}

TEST_F(ProjectTest, BackupIntoReadOnlyFolderLeavesNothingWhenNotRoot) {
  if (isRoot()) GTEST_SKIP() << "root writes into read-only folders";
  const fs::path src = populated();
  auto p = Project::open(src, true);
  ASSERT_TRUE(p.ok());
  const fs::path ro = m_dir / "ro";
  fs::create_directory(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  auto b = (*p)->backup(ro / "c.handeye");
  fs::permissions(ro, fs::perms::owner_all);
  ASSERT_FALSE(b.ok());
  EXPECT_NE(b.message().find("is not writable"), std::string::npos) << b.message();
  EXPECT_TRUE(folderEntries(ro).empty());
}

TEST_F(ProjectTest, ClosingAWriterCheckpointsTheWalWhileAReaderStaysOpen) {
  ASSERT_TRUE(make());
  // A reader keeps the file open, as the GUI does: SQLite alone would then leave the latest
  // commits in the -wal when the writer closes.
  auto reader = Project::open(file(), true);
  ASSERT_TRUE(reader.ok()) << reader.message();
  ASSERT_EQ((*reader)->images()->size(), 0u);
  {
    auto writer = Project::open(file());
    ASSERT_TRUE(writer.ok()) << writer.message();
    for (int i = 0; i < 12; ++i) ASSERT_TRUE((*writer)->addImage("img_" + std::to_string(i), crashImage(i)).ok());
    EXPECT_GT(fs::file_size(file().string() + "-wal"), 0u);  // the commits are in the WAL now
  }
  const fs::path wal = file().string() + "-wal";
  std::error_code ec;
  const auto walBytes = fs::exists(wal) ? fs::file_size(wal, ec) : 0;
  EXPECT_EQ(walBytes, 0u) << "the -wal still holds " << walBytes << " bytes";
  // Copying only the .handeye (no side files) gives the latest commits.
  const fs::path elsewhere = m_dir / "elsewhere";
  fs::create_directory(elsewhere);
  fs::copy_file(file(), elsewhere / "p.handeye");
  auto copy = Project::open(elsewhere / "p.handeye", true);
  ASSERT_TRUE(copy.ok()) << copy.message();
  auto images = (*copy)->images();
  ASSERT_TRUE(images.ok());
  EXPECT_EQ(images->size(), 12u);
  EXPECT_EQ((*reader)->images()->size(), 12u);
}

TEST_F(ProjectTest, CloseDoesNotWaitLongForABusyReader) {
  ASSERT_TRUE(make());
  auto reader = Project::open(file(), true);
  ASSERT_TRUE(reader.ok());
  auto writer = Project::open(file());
  ASSERT_TRUE(writer.ok());
  ASSERT_TRUE((*writer)->addClass("hand").ok());
  // The reader holds a read transaction on the snapshot before the next commit, so a TRUNCATE
  // checkpoint cannot finish: the close must give up quickly and still lose nothing.
  ASSERT_TRUE((*reader)->transaction([&]() -> handeye::Result<void> {
    auto classes = (*reader)->classes();
    EXPECT_EQ(classes->size(), 1u);
    EXPECT_TRUE((*writer)->addClass("head").ok());
    const auto start = std::chrono::steady_clock::now();
    writer->reset();
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_LT(seconds, 2.0);
    return handeye::success();
  }).ok());
  auto again = Project::open(file(), true);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ((*again)->classes()->size(), 2u);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc == 3 && std::strcmp(argv[1], "--sigkill-writer") == 0) return sigkillWriter(argv[2]);
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}

// ---- LocalizationStore (schema v4) ------------------------------------------------------------

TEST_F(ProjectTest, LocalizationStoreKeepsDatasetsWholeAndRowsInsertOnly) {
  const fs::path f = file("loc.handeye");
  auto p = Project::create(f);
  ASSERT_TRUE(p.ok()) << p.message();
  auto store = (*p)->locStore();
  LocDatasetRecord d;
  d.name = "table";
  d.source = "simulator";
  std::vector<LocRow> rows(3);
  for (int i = 0; i < 3; ++i) {
    rows[i].v[0] = i;
    rows[i].p = {0.1 * i, 0.2, 0.3};
    rows[i].split = i == 0 ? "test" : "train";
  }
  rows[2].rejection = "the object is not found in the left image";
  auto id = store.createDataset(d, rows);
  ASSERT_TRUE(id.ok()) << id.message();
  auto back = store.rows(*id);
  ASSERT_TRUE(back.ok());
  ASSERT_EQ(back->size(), 3u);
  EXPECT_EQ((*back)[1].p[0], 0.1);
  EXPECT_EQ((*back)[0].split, "test");
  EXPECT_EQ((*back)[2].rejection, "the object is not found in the left image");
  auto listed = store.dataset("table");
  ASSERT_TRUE(listed.ok());
  EXPECT_EQ(listed->rowCount, 3);
  EXPECT_EQ(listed->rejectedCount, 1);
  // A second dataset of the same name, or one with a bad row, stores nothing.
  EXPECT_EQ(store.createDataset(d, rows).message(), "dataset 'table' already exists");
  LocDatasetRecord bad = d;
  bad.name = "bad";
  std::vector<LocRow> badRows = rows;
  badRows[1].split = "holdout";  // refused by the CHECK constraint after the first row
  EXPECT_FALSE(store.createDataset(bad, badRows).ok());
  EXPECT_EQ(store.datasets()->size(), 1u);
  EXPECT_FALSE(store.dataset("bad").ok());
  EXPECT_EQ(store.dataset("nope").message(), "no localization dataset 'nope' (have: table)");
  // Rows are never rewritten.
  char* err = nullptr;
  EXPECT_NE(sqlite3_exec((*p)->handle(), "UPDATE loc_rows SET v0 = 5", nullptr, nullptr, &err), SQLITE_OK);
  ASSERT_NE(err, nullptr);
  EXPECT_NE(std::string(err).find("never rewritten"), std::string::npos);
  sqlite3_free(err);
  // Models and evaluations.
  LocModelRecord m;
  m.dataset = *id;
  m.kind = "ann";
  m.modelJson = "{\"kind\":\"ann\"}";
  ASSERT_TRUE(store.addModel(m).ok());
  m.modelJson = "not json";
  EXPECT_FALSE(store.addModel(m).ok());
  auto latest = store.latestModel(*id, "ann");
  ASSERT_TRUE(latest.ok() && *latest);
  EXPECT_EQ((*latest)->modelJson, "{\"kind\":\"ann\"}");
  EXPECT_FALSE(*store.latestModel(*id, "gp"));
  LocEvaluationRecord e;
  e.dataset = *id;
  e.resultJson = "{\"models\":{}}";
  e.scatterPng = {1, 2, 3};
  ASSERT_TRUE(store.addEvaluation(e).ok());
  EXPECT_EQ((*store.latestEvaluation(*id))->scatterPng, e.scatterPng);
}

TEST_F(ProjectTest, Version2FileGainsLocalizationTablesWhenOpenedWritable) {
  const fs::path old = file("v2.handeye");
  sqlite3* db = nullptr;
  ASSERT_EQ(sqlite3_open(old.c_str(), &db), SQLITE_OK);
  rawExec(db, "PRAGMA journal_mode = WAL");
  rawExec(db, std::string("BEGIN; ") + detail::migrationSql(1) + "; " + detail::migrationSql(2) +
                  "; PRAGMA application_id = " + std::to_string(detail::kApplicationId) +
                  "; PRAGMA user_version = 2; COMMIT");
  sqlite3_close(db);
  {
    auto ro = Project::open(old, true);
    ASSERT_TRUE(ro.ok()) << ro.message();
    auto sets = (*ro)->locStore().datasets();
    ASSERT_FALSE(sets.ok());
    EXPECT_NE(sets.message().find("without localization tables; open it writable to upgrade it"), std::string::npos);
    // Its summary says it holds no dataset and no mesh (rather than failing).
    EXPECT_FALSE((*ro)->locStore().hasTables());
    EXPECT_FALSE((*ro)->meshStore().hasTables());
    auto s = summarize(**ro);
    ASSERT_TRUE(s.ok()) << s.message();
    EXPECT_EQ(s->schema, 2);
    EXPECT_TRUE(s->datasets.empty());
    EXPECT_TRUE(s->recordings.empty());
    EXPECT_EQ(s->meshes, 0);
  }
  auto p = Project::open(old);
  ASSERT_TRUE(p.ok()) << p.message();
  EXPECT_EQ((*p)->schemaVersion(), Project::kSchemaVersion);
  auto sets = (*p)->locStore().datasets();
  ASSERT_TRUE(sets.ok()) << sets.message();
  EXPECT_TRUE(sets->empty());
}
