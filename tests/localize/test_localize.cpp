// core/localize: the eye chain against the published check, the simulator's datasets, Table 1
// scaling and row checks, the paper's ANN and GP on simulated data next to the baseline and
// the noise floor, the exports (C++ compiled and run, ONNX through cv::dnn) and the capture path.
#include <handeye/localize/ann.h>
#include <handeye/localize/capture.h>
#include <handeye/localize/evaluate.h>
#include <handeye/localize/export.h>
#include <handeye/localize/simulator.h>
#include <handeye/localize/symreg.h>

#include <gtest/gtest.h>

#include <onnx/checker.h>
#include <onnx/onnx_pb.h>
#include <onnx/shape_inference/implementation.h>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <random>
#include <set>
#include <sstream>

namespace fs = std::filesystem;
using namespace handeye::localize;

namespace {

fs::path tempDir(const std::string& tag) {
  std::random_device rd;
  fs::path p = fs::temp_directory_path() / ("handeye_localize_" + tag + "_" + std::to_string(rd()));
  fs::create_directories(p);
  return p;
}

// A table dataset shared by the tests that train (made once: 0.5 s).
const Dataset& tableSet() {
  static const Dataset d = [] {
    Dataset t = Simulator().tableDataset();
    assignSplit(t.rows, 1);
    return t;
  }();
  return d;
}

Estimator annEstimator(const AnnModel& m) {
  return [&m](const Sample& s) -> std::optional<Target> {
    double y[3] = {0, 0, NAN};
    m.predict(s.v, y);
    return Target{y[0], y[1], y[2]};
  };
}

// Compiles `main` with the header beside it, runs it on rows (13 numbers per line), returns
// its output values.
std::vector<double> compileAndRun(const fs::path& dir, const std::string& header, const std::string& headerName,
                                  const std::string& ns, int axes, const std::vector<Features>& rows) {
  std::ofstream(dir / headerName) << header;
  std::ofstream(dir / "main.cpp") << "#include \"" << headerName << "\"\n#include <cstdio>\nint main() {\n"
                                  << "  double v[13], out[" << axes << "];\n"
                                  << "  while (true) { for (int i = 0; i < 13; ++i) if (std::scanf(\"%lf\", &v[i]) != 1) return 0;\n"
                                  << "    " << ns << "::predict(v, out);\n"
                                  << "    for (int k = 0; k < " << axes << "; ++k) std::printf(\"%.17g\\n\", out[k]); }\n}\n";
  std::ofstream in(dir / "in.txt");
  in.precision(17);
  for (const auto& r : rows)
    for (double x : r) in << x << ' ';
  in.close();
  const std::string cmd = std::string(HANDEYE_CXX) + " -std=c++17 -O1 -Wall -Werror -o " + (dir / "prog").string() + " " +
                          (dir / "main.cpp").string() + " && " + (dir / "prog").string() + " < " +
                          (dir / "in.txt").string() + " > " + (dir / "out.txt").string();
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream out(dir / "out.txt");
  std::vector<double> values;
  double x;
  while (out >> x) values.push_back(x);
  return values;
}

}  // namespace

TEST(Kinematics, LeftEyeAtZeroMatchesTheReference) {
  const HeadModel h = HeadModel::icub(Camera{});
  const Joints zero{};
  const Eigen::Vector3d l = h.cameraPose(zero, true).translation(), r = h.cameraPose(zero, false).translation();
  // icub-kinematics.md: at all-zero angles the left eye sits at (-0.063, -0.034, 0.341) m.
  EXPECT_NEAR(l.x(), -0.063, 1e-3);
  EXPECT_NEAR(l.y(), -0.034, 1e-3);
  EXPECT_NEAR(l.z(), 0.341, 1e-3);
  EXPECT_NEAR((l - r).norm(), 0.068, 1e-6);  // baseline between the eyes
  // The optical axis (z) points forward, i.e. along -x of the root frame.
  EXPECT_LT(h.cameraPose(zero, true).linear().col(2).x(), -0.99);
}

TEST(Kinematics, ProjectionAndTriangulationAreConsistent) {
  const Simulator sim;
  const HeadModel& t = sim.truth();
  std::uint64_t rng = 5;
  for (int i = 0; i < 20; ++i) {
    const Eigen::Vector3d pos(-0.3 - 0.01 * i, 0.1 - 0.01 * i, 0.02 * (i % 5));
    auto q = sim.poseFor(pos, rng);
    ASSERT_TRUE(q);
    auto pl = t.project(pos, *q, true), pr = t.project(pos, *q, false);
    ASSERT_TRUE(pl && pr);
    // Undistortion inverts the distortion.
    const Eigen::Vector3d pc = t.cameraPose(*q, true).inverse() * pos;
    const Eigen::Vector2d n = t.left.undistort(*pl);
    EXPECT_NEAR(n.x(), pc.x() / pc.z(), 1e-9);
    EXPECT_NEAR(n.y(), pc.y() / pc.z(), 1e-9);
    auto back = t.triangulate(*pl, *pr, *q);
    ASSERT_TRUE(back);
    EXPECT_LT((*back - pos).norm(), 1e-7);
    // The CAD model does not know the mounting errors: it misses by millimetres to centimetres.
    auto cad = sim.nominal().triangulate(*pl, *pr, *q);
    ASSERT_TRUE(cad);
    EXPECT_GT((*cad - pos).norm(), 1e-4);
  }
}

TEST(Simulator, TableDatasetIsThePapersGrid) {
  const Dataset d = Simulator().tableDataset();
  std::map<int, int> perPoint;
  std::set<std::pair<long, long>> positions;
  int relative = 0;
  const FeatureLimits lim = d.limits();
  int outside = 0;
  for (const Sample& s : d.rows) {
    if (s.split == Split::Relative) {
      ++relative;
      continue;
    }
    ++perPoint[s.point];
    positions.insert({std::lround(s.p[0] * 1000), std::lround(s.p[1] * 1000)});
    for (int k = 0; k < 4; ++k) EXPECT_TRUE(s.v[k] > 0 && s.v[k] < (k % 2 ? 240 : 320));
    ASSERT_EQ(s.trueJoints.size(), 9u);
    for (int j = 0; j < 9; ++j) {
      EXPECT_GE(s.trueJoints[j], lim.min[4 + j]);
      EXPECT_LE(s.trueJoints[j], lim.max[4 + j]);
    }
    if (!lim.contains(s.v)) ++outside;
  }
  EXPECT_EQ(perPoint.size(), 32u);
  EXPECT_EQ(positions.size(), 32u);
  for (const auto& [point, n] : perPoint) EXPECT_GE(n, 30) << "point " << point;
  EXPECT_EQ(relative, 9);
  // Only encoder noise at a limit can push a reading outside: rare.
  EXPECT_LT(outside, int(d.rows.size()) / 20);
  // 6 cm grid.
  std::set<long> xs;
  for (auto [x, y] : positions) xs.insert(x);
  EXPECT_EQ(xs.size(), 6u);
  EXPECT_EQ(*std::next(xs.begin()) - *xs.begin(), 60);
}

TEST(Simulator, Dataset3dHas1036RandomPoints) {
  SimulatorParams p;
  const Dataset d = Simulator(p).dataset3d();
  EXPECT_EQ(d.rows.size(), 1036u);
  EXPECT_EQ(d.axes(), 3);
  double zmin = 1, zmax = -1;
  for (const Sample& s : d.rows) zmin = std::min(zmin, s.p[2]), zmax = std::max(zmax, s.p[2]);
  EXPECT_GT(zmax - zmin, 0.2);
}

TEST(Features, Table1ScalingAndRowChecks) {
  const FeatureLimits l = FeatureLimits::table1(320, 240);
  Features lo = l.min, hi = l.max;
  for (double x : l.scale(lo)) EXPECT_DOUBLE_EQ(x, -1.0);
  for (double x : l.scale(hi)) EXPECT_DOUBLE_EQ(x, 1.0);
  EXPECT_DOUBLE_EQ(l.max[12], 50);  // torso 2: 0..50 deg
  std::vector<Sample> rows(3);
  for (int i = 0; i < 3; ++i) rows[i].v[0] = i;
  rows[2].v[5] = 99;  // neck 1 beyond +-25: kept, flagged
  ASSERT_TRUE(checkRows(rows, l).ok());
  EXPECT_FALSE(rows[0].flags & kOutsideLimits);
  EXPECT_TRUE(rows[2].flags & kOutsideLimits);
  rows[1].v[3] = NAN;
  EXPECT_EQ(checkRows(rows, l).message(), "row 2: v3 is not a finite number");
  rows[1].v[3] = 0;
  rows[1].v[0] = 0;
  EXPECT_EQ(checkRows(rows, l, 5).message(), "row 6 duplicates row 5");
}

TEST(Features, SplitIs8020AndKeepsGivenSplits) {
  std::vector<Sample> rows(100);
  rows[0].split = Split::Test;
  assignSplit(rows, 3);
  EXPECT_EQ(rows[0].split, Split::Test);
  EXPECT_EQ(rowsOf(rows, Split::Test).size(), 21u);  // 1 given + round(0.2 * 99)
  EXPECT_EQ(rowsOf(rows, Split::Train).size(), 79u);
}

TEST(Ann, PaperNetworkBeatsTheBaselineAndStaysAboveTheFloor) {
  const Dataset& d = tableSet();
  AnnParams p = AnnParams::paper(10);
  p.runs = 2;
  auto runs = trainAnn(d, rowsOf(d.rows, Split::Train), p);
  ASSERT_TRUE(runs.ok()) << runs.message();
  const AnnRun& best = bestRun(*runs);
  EXPECT_EQ(best.model.nets.size(), 2u);  // one network per axis
  EXPECT_EQ(best.model.nets[0].layers()[0].out, 10);
  EXPECT_GT(best.model.epochs, 100);
  const auto test = rowsOf(d.rows, Split::Test);
  const Simulator sim;
  const double ann = errorStats(d, test, annEstimator(best.model)).mean2d;
  const double baseline = errorStats(d, test, triangulation(sim.nominal())).mean2d;
  const double floor = errorStats(d, test, noiseFloor(sim.truth())).mean2d;
  EXPECT_LT(ann, baseline);
  EXPECT_GT(ann, floor);
  EXPECT_LT(ann, 1.5);  // cm
  // The curve was recorded and the held-out error is the kept weights'.
  EXPECT_FALSE(best.curve.empty());
}

TEST(Ann, RunsOnThreadsGiveTheSameModels) {
  const Dataset& d = tableSet();
  AnnParams p = AnnParams::paper(6);
  p.runs = 3;
  p.maxEpochs = 40;
  p.threads = 1;
  auto one = trainAnn(d, rowsOf(d.rows, Split::Train), p);
  p.threads = 3;
  auto three = trainAnn(d, rowsOf(d.rows, Split::Train), p);
  ASSERT_TRUE(one.ok() && three.ok());
  ASSERT_EQ(one->size(), 3u);
  ASSERT_EQ(three->size(), 3u);
  for (std::size_t r = 0; r < 3; ++r) {
    EXPECT_EQ((*one)[r].model.toJson(), (*three)[r].model.toJson()) << "run " << r;
    EXPECT_EQ((*one)[r].validationRmse, (*three)[r].validationRmse);
  }
  EXPECT_NE((*one)[0].model.toJson(), (*one)[1].model.toJson());  // the runs differ
  // A progress that cancels stops every thread and the call fails.
  int calls = 0;
  auto cancelled = trainAnn(d, rowsOf(d.rows, Split::Train), p, [&](int, const CurvePoint&) { return ++calls < 5; });
  EXPECT_EQ(cancelled.message(), "training cancelled");
}

TEST(Ann, JsonRoundTripPredictsTheSame) {
  const Dataset& d = tableSet();
  AnnParams p = AnnParams::paper(4);
  p.runs = 1;
  p.maxEpochs = 20;
  auto runs = trainAnn(d, rowsOf(d.rows, Split::Train), p);
  ASSERT_TRUE(runs.ok());
  const AnnModel& m = runs->front().model;
  auto back = AnnModel::fromJson(m.toJson());
  ASSERT_TRUE(back.ok()) << back.message();
  for (int r = 0; r < 20; ++r) EXPECT_EQ(m.predict(d.rows[r].v), back->predict(d.rows[r].v));
  EXPECT_FALSE(AnnModel::fromJson("{}").ok());
  EXPECT_NE(AnnModel::fromJson("not json").message().find("network JSON"), std::string::npos);
}

TEST(Ann, RefusesTooFewRows) {
  Dataset d = tableSet();
  auto r = trainAnn(d, {0, 1, 2}, AnnParams::paper());
  EXPECT_EQ(r.message(), "training needs at least 10 rows, the dataset has 3");
}

TEST(Export, HeaderCompilesAndMatchesTheApp) {
  const Dataset& d = tableSet();
  for (const std::string kind : {"ann", "ann3"}) {
    AnnParams p = kind == "ann" ? AnnParams::paper(10) : AnnParams::ann3();
    p.runs = 1;
    p.maxEpochs = 30;
    auto runs = trainAnn(d, rowsOf(d.rows, Split::Train), p);
    ASSERT_TRUE(runs.ok());
    const AnnModel& m = runs->front().model;
    auto header = annHeader(m, "robot_" + kind);
    ASSERT_TRUE(header.ok()) << header.message();
    std::vector<Features> rows;
    for (int r = 0; r < 50; ++r) rows.push_back(d.rows[r * 7].v);
    const fs::path dir = tempDir("hdr");
    const auto out = compileAndRun(dir, *header, kind + ".h", "robot_" + kind, 2, rows);
    ASSERT_EQ(out.size(), rows.size() * 2);
    for (std::size_t r = 0; r < rows.size(); ++r) {
      const auto app = m.predict(rows[r]);
      EXPECT_NEAR(out[2 * r], app[0], 1e-9);
      EXPECT_NEAR(out[2 * r + 1], app[1], 1e-9);
    }
    fs::remove_all(dir);
  }
}

TEST(Export, OnnxLoadsInOpenCvDnnWithTheSameOutputs) {
  const Dataset& d = tableSet();
  for (const std::string kind : {"ann", "ann3"}) {
    AnnParams p = kind == "ann" ? AnnParams::paper(10) : AnnParams::ann3();
    p.runs = 1;
    p.maxEpochs = 30;
    auto runs = trainAnn(d, rowsOf(d.rows, Split::Train), p);
    ASSERT_TRUE(runs.ok());
    const AnnModel& m = runs->front().model;
    const fs::path dir = tempDir("onnx");
    ASSERT_TRUE(writeOnnx(m, dir / "m.onnx").ok());
    // What ONNX Runtime, TensorRT and the other readers check first: the reference checker and
    // strict shape inference (type and shape errors throw).
    {
      onnx::ModelProto proto;
      std::ifstream in(dir / "m.onnx", std::ios::binary);
      ASSERT_TRUE(proto.ParseFromIstream(&in)) << kind;
      EXPECT_NO_THROW(onnx::checker::check_model(proto)) << kind;
      onnx::ShapeInferenceOptions strict{true, 1, false};
      EXPECT_NO_THROW(onnx::shape_inference::InferShapes(proto, onnx::OpSchemaRegistry::Instance(), strict)) << kind;
      ASSERT_EQ(proto.graph().output_size(), 1) << kind;
      const auto& shape = proto.graph().output(0).type().tensor_type().shape();
      ASSERT_EQ(shape.dim_size(), 2) << kind;
      EXPECT_EQ(shape.dim(1).dim_value(), 2) << kind;  // x and y
    }
    cv::dnn::Net net = cv::dnn::readNetFromONNX((dir / "m.onnx").string());
    ASSERT_FALSE(net.empty());
    const int n = 64;
    cv::Mat in(n, 13, CV_32F);
    for (int r = 0; r < n; ++r)
      for (int k = 0; k < 13; ++k) in.at<float>(r, k) = float(d.rows[r * 5].v[k]);
    net.setInput(in);
    const cv::Mat out = net.forward();
    ASSERT_EQ(out.rows, n);
    ASSERT_EQ(out.total(), std::size_t(n) * 2);
    for (int r = 0; r < n; ++r) {
      Features f;
      for (int k = 0; k < 13; ++k) f[k] = double(in.at<float>(r, k));
      const auto app = m.predict(f);
      EXPECT_NEAR(out.at<float>(r, 0), app[0], 2e-5) << kind << " row " << r;  // metres, float32
      EXPECT_NEAR(out.at<float>(r, 1), app[1], 2e-5) << kind << " row " << r;
    }
    fs::remove_all(dir);
  }
}

TEST(Gp, RecoversALinearLawAndExportsIt) {
  // y = 0.02 v0 - 0.1 v4 + 0.3: a formula like equations (2) and (3).
  Dataset d;
  d.kind = "3d";
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-20, 20);
  for (int i = 0; i < 200; ++i) {
    Sample s;
    for (double& v : s.v) v = u(rng);
    s.p = {0.02 * s.v[0] - 0.1 * s.v[4] + 0.3, std::abs(s.v[7]) * 0.01, 0.5 * s.v[2]};
    d.rows.push_back(s);
  }
  std::vector<int> all(200);
  std::iota(all.begin(), all.end(), 0);
  GpParams p;
  p.generations = 30;
  p.population = 100;
  auto m = trainGp(d, all, p);
  ASSERT_TRUE(m.ok()) << m.message();
  ASSERT_EQ(m->formulas.size(), 3u);
  for (int k = 0; k < 3; ++k) EXPECT_LT(m->formulas[k].trainError, 1e-6) << m->formulas[k].text();
  EXPECT_FALSE(m->fronts[0].empty());
  // The front is ordered by size with falling error.
  for (std::size_t i = 1; i < m->fronts[0].size(); ++i) {
    EXPECT_GT(m->fronts[0][i].size(), m->fronts[0][i - 1].size());
    EXPECT_LT(m->fronts[0][i].trainError, m->fronts[0][i - 1].trainError);
  }
  auto back = GpModel::fromJson(m->toJson());
  ASSERT_TRUE(back.ok()) << back.message();
  std::vector<Features> rows;
  for (int r = 0; r < 30; ++r) rows.push_back(d.rows[r].v);
  const fs::path dir = tempDir("gp");
  const auto out = compileAndRun(dir, gpHeader(*back, "robot_gp"), "gp.h", "robot_gp", 3, rows);
  ASSERT_EQ(out.size(), rows.size() * 3);
  for (std::size_t r = 0; r < rows.size(); ++r) {
    double y[3];
    m->predict(rows[r], y);
    for (int k = 0; k < 3; ++k) EXPECT_NEAR(out[3 * r + k], y[k], 1e-9 * (1 + std::abs(y[k])));
  }
  EXPECT_NE(gpText(*m).find("x = "), std::string::npos);
  fs::remove_all(dir);
  EXPECT_FALSE(GpModel::fromJson(R"({"axes":1,"formulas":[{"genes":[["add","v1"]],"coef":[0,1]}]})").ok());
}

TEST(Gp, TableDatasetBeatsThePapersGp) {
  const Dataset& d = tableSet();
  GpParams p;
  p.generations = 40;  // a short run; `locate train --model gp` runs longer
  auto m = trainGp(d, rowsOf(d.rows, Split::Train), p);
  ASSERT_TRUE(m.ok());
  auto est = [&](const Sample& s) -> std::optional<Target> {
    double y[3] = {0, 0, NAN};
    m->predict(s.v, y);
    return Target{y[0], y[1], y[2]};
  };
  const double gp = errorStats(d, rowsOf(d.rows, Split::Test), est).mean2d;
  EXPECT_LT(gp, 6.0);  // cm; a constant guess is about 13 cm off
  EXPECT_GT(gp, errorStats(d, rowsOf(d.rows, Split::Test), noiseFloor(Simulator().truth())).mean2d);
}

TEST(Capture, RenderedBlockIsFoundNearItsProjection) {
  const Simulator sim;
  SimulatorSource src(sim, 1, 3);
  int found = 0, rejected = 0;
  for (int i = 0; i < 12; ++i) {
    auto f = src.next();
    ASSERT_TRUE(f.ok()) << f.message();
    ASSERT_TRUE(*f);
    const Frame& fr = **f;
    EXPECT_EQ(fr.left.size(), cv::Size(320, 240));
    auto s = captureSample(fr, [](const cv::Mat& m) -> handeye::Result<cv::Mat> { return redThreshold(m); });
    ASSERT_TRUE(s.ok());
    Joints q;
    std::copy(fr.trueJoints.begin(), fr.trueJoints.end(), q.begin());
    const Eigen::Vector3d pos((*fr.truth)[0], (*fr.truth)[1], (*fr.truth)[2]);
    auto pl = sim.truth().project(pos, q, true);
    if (!s->rejection.empty()) {
      ++rejected;
      continue;
    }
    ++found;
    ASSERT_TRUE(pl);
    // The blob centroid is not the projected centre (perspective, distortion), but close.
    EXPECT_LT(std::hypot(s->v[0] - pl->x(), s->v[1] - pl->y()), 3.0);
  }
  EXPECT_GE(found, 8);
}

TEST(Capture, MissingAndAmbiguousBlobsAreRejectedWithAReason) {
  cv::Mat empty = cv::Mat::zeros(240, 320, CV_8UC1);
  EXPECT_EQ(largestBlob(empty, "left").rejection, "the object is not found in the left image");
  cv::Mat two = empty.clone();
  cv::rectangle(two, cv::Rect(10, 10, 10, 10), 255, cv::FILLED);
  cv::rectangle(two, cv::Rect(100, 100, 9, 10), 255, cv::FILLED);
  EXPECT_EQ(largestBlob(two, "right").rejection.rfind("ambiguous blobs in the right image", 0), 0u);
  cv::rectangle(two, cv::Rect(200, 50, 30, 30), 255, cv::FILLED);
  auto b = largestBlob(two, "right");
  ASSERT_TRUE(b.centroid);
  EXPECT_NEAR(b.centroid->x, 215.0, 1e-9);
  EXPECT_NEAR(b.centroid->y, 65.0, 1e-9);
}

TEST(Capture, ReplayFolderGivesTheRecordedFrames) {
  const Simulator sim;
  SimulatorSource src(sim, 1, 9);
  std::vector<Frame> frames;
  for (int i = 0; i < 3; ++i) frames.push_back(**src.next());
  const fs::path dir = tempDir("replay");
  ASSERT_TRUE(writeReplayFolder(dir, frames).ok());
  auto replay = ReplaySource::open(dir);
  ASSERT_TRUE(replay.ok()) << replay.message();
  for (int i = 0; i < 3; ++i) {
    auto f = (*replay)->next();
    ASSERT_TRUE(f.ok() && *f);
    EXPECT_EQ((*f)->id, frames[i].id);
    for (int j = 0; j < 9; ++j) EXPECT_DOUBLE_EQ((*f)->encoders[j], frames[i].encoders[j]);
    EXPECT_EQ(cv::norm((*f)->left, frames[i].left, cv::NORM_INF), 0.0);
  }
  EXPECT_FALSE(*(*replay)->next());
  // A frame without a known position and reference point (p0..p2 empty, point -1) reads back
  // so; before, its empty p0 was "not a finite number".
  frames.resize(1);
  frames[0].truth.reset();
  frames[0].point = -1;
  ASSERT_TRUE(writeReplayFolder(dir, frames).ok());
  replay = ReplaySource::open(dir);
  ASSERT_TRUE(replay.ok()) << replay.message();
  auto bare = (*replay)->next();
  ASSERT_TRUE(bare.ok() && *bare) << bare.message();
  EXPECT_FALSE((*bare)->truth.has_value());
  EXPECT_EQ((*bare)->point, -1);
  // A point beyond any int is refused, not converted (that was undefined behaviour).
  std::ofstream(dir / "frames.csv") << "frame,v4,v5,v6,v7,v8,v9,v10,v11,v12,point\na,1,2,3,4,5,6,7,8,9,1e30\n";
  EXPECT_NE(ReplaySource::open(dir).message().find("line 2: point '1e30' is not a reference-point number or -1"),
            std::string::npos)
      << ReplaySource::open(dir).message();
  // A column named twice is refused (before, the later one silently won).
  std::ofstream(dir / "frames.csv") << "frame,v4,v5,v6,v7,v8,v9,v10,v11,v12,v4\na,1,2,3,4,5,6,7,8,9,1\n";
  EXPECT_NE(ReplaySource::open(dir).message().find("column 'v4' appears twice in the header"), std::string::npos);
  // A bad number names the file and line.
  std::ofstream(dir / "frames.csv") << "frame,v4,v5,v6,v7,v8,v9,v10,v11,v12\na,1,2,3,x,5,6,7,8,9\n";
  EXPECT_NE(ReplaySource::open(dir).message().find("line 2: v7 'x' is not a number"), std::string::npos);
  std::ofstream(dir / "frames.csv") << "frame,v4\n";
  EXPECT_NE(ReplaySource::open(dir).message().find("lacks the columns v5, v6, v7, v8, v9, v10 and 2 more"), std::string::npos);
  fs::remove_all(dir);
}
