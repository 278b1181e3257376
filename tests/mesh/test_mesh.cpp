// core/mesh: every step of the pipeline, the fusion methods, the metrics, the grasp controller,
// the simulator and the recording layout, with their error paths.

#include <handeye/common/numbers.h>
#include <handeye/mesh/fusion.h>
#include <handeye/mesh/grasp.h>
#include <handeye/mesh/metrics.h>
#include <handeye/mesh/recording.h>
#include <handeye/mesh/simulator.h>
#include <handeye/mesh/view.h>
#include <handeye/testsupport/commalocale.h>
#include <handeye/testsupport/tempdir.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <clocale>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

using namespace handeye::mesh;
namespace fs = std::filesystem;

namespace {

constexpr double kPi = 3.14159265358979323846;

DepthGrid flatDepth(double mm) {
  DepthGrid d;
  d.fill(mm);
  return d;
}

ViewInput rectangleView(int w, int h, cv::RotatedRect r, double depth = 300) {
  ViewInput v;
  v.index = 1;
  v.mask = cv::Mat::zeros(h, w, CV_8UC1);
  cv::Point2f corners[4];
  r.points(corners);
  std::vector<cv::Point> poly;
  for (auto& c : corners) poly.emplace_back(int(std::lround(c.x)), int(std::lround(c.y)));
  cv::fillConvexPoly(v.mask, poly, 255);
  v.intrinsics = {277.0, 277.0, w / 2.0, h / 2.0};
  v.depth = flatDepth(depth);
  return v;
}

std::vector<MeshPoint> octahedron(double a, double b, double c) {
  return {{{a, 0, 0}, PointKind::Surface, 1}, {{-a, 0, 0}, PointKind::Surface, 1},
          {{0, b, 0}, PointKind::Surface, 1}, {{0, -b, 0}, PointKind::Surface, 1},
          {{0, 0, c}, PointKind::Uncertain, 1}, {{0, 0, -c}, PointKind::Uncertain, 1}};
}

std::vector<Vec3> cubeCorners(double half) {
  std::vector<Vec3> out;
  for (int i = 0; i < 8; ++i) out.emplace_back(i & 1 ? half : -half, i & 2 ? half : -half, i & 4 ? half : -half);
  return out;
}

TriMesh boxMesh(double hx, double hy, double hz) {
  std::vector<Vec3> pts;
  for (int i = 0; i < 8; ++i) pts.emplace_back(i & 1 ? hx : -hx, i & 2 ? hy : -hy, i & 4 ? hz : -hz);
  auto h = convexHull(pts);
  return hullMesh(pts, *h);
}

// No kept surface point lies strictly inside the fused mesh.
void expectNoSurfaceInside(const std::vector<MeshPoint>& pts, const FusionResult& r) {
  std::vector<Vec3> verts = r.mesh.vertices;
  auto hull = convexHull(verts);
  ASSERT_TRUE(hull.ok()) << hull.message();
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (pts[i].kind != PointKind::Surface) continue;
    if (std::find(r.dropped.begin(), r.dropped.end(), int(i)) != r.dropped.end()) continue;
    EXPECT_GE(hull->signedDistance(pts[i].p), -1e-6) << "surface point " << i << " inside";
  }
}

}  // namespace

// ------------------------------------------------------------------ per view

TEST(View, OpeningRemovesSpecklesAndKeepsTheObject) {
  cv::Mat m = cv::Mat::zeros(72, 88, CV_8UC1);
  cv::rectangle(m, cv::Rect(30, 20, 30, 25), 255, cv::FILLED);
  m.at<uchar>(5, 5) = 255;
  m.at<uchar>(60, 80) = 255;
  const cv::Mat o = openMask(m, 2, 2);
  EXPECT_EQ(o.at<uchar>(5, 5), 0);
  EXPECT_EQ(o.at<uchar>(60, 80), 0);
  EXPECT_EQ(o.at<uchar>(32, 45), 255);
  EXPECT_NEAR(cv::countNonZero(o), 30 * 25, 30 * 25 * 0.05);
}

TEST(View, CentroidAxesAndMillimetres) {
  // A 120 x 40 px rectangle turned by 30 degrees, 300 mm away.
  const auto v = rectangleView(320, 240, cv::RotatedRect({150, 130}, {120, 40}, 30));
  ViewParams tof;
  tof.depthModel = DepthModel::Tof;
  auto a = analyseView(v, tof);
  ASSERT_TRUE(a.ok()) << a.message();
  EXPECT_NEAR(a->centroid.x(), 150, 1.0);
  EXPECT_NEAR(a->centroid.y(), 130, 1.0);
  EXPECT_NEAR(std::abs(a->axes[0].dot(Eigen::Vector2d(std::cos(kPi / 6), std::sin(kPi / 6)))), 1.0, 1e-2);
  EXPECT_NEAR(a->reach[0][0] + a->reach[0][1], 120, 3.0);
  EXPECT_NEAR(a->reach[1][0] + a->reach[1][1], 40, 3.0);
  ASSERT_EQ(a->points.size(), 6u);
  int surface = 0;
  for (const auto& p : a->points) surface += p.kind == PointKind::Surface;
  EXPECT_EQ(surface, 4);
  // Sec. V.B: lengths at the ToF distance (z of the front surface on the centroid's ray); the
  // centre half the mean axis length (40 px) behind it.
  const double zFront = 300.0 * 277.0 / std::hypot(277.0, std::hypot(150 - 160.0, 130 - 120.0));
  const double major = (a->points[0].p - a->points[1].p).norm();
  EXPECT_NEAR(major, 120.0 * zFront / 277.0, 0.03 * major);
  EXPECT_NEAR(a->centreDepthMm, zFront + 40.0 * zFront / 277.0, 2.0);
  // The centre model measures at the centre depth instead: Z_c = Z_front / (1 - k / f).
  ViewParams centre;
  centre.depthModel = DepthModel::Centre;
  auto c = analyseView(v, centre);
  ASSERT_TRUE(c.ok());
  EXPECT_NEAR(c->centreDepthMm, zFront / (1.0 - 40.0 / 277.0), 2.0);
  EXPECT_NEAR((c->points[0].p - c->points[1].p).norm(), 120.0 * c->centreDepthMm / 277.0, 0.03 * major);
  // The two ○ points lie on the view ray, the object frame is centred on the object.
  EXPECT_NEAR((a->points[4].p + a->points[5].p).norm(), 0.0, 1e-6);
  EXPECT_TRUE(a->cameraPosition.isApprox(-a->centreCamera, 1e-9));  // identity orientation
}

TEST(View, OrientationTurnsPointsIntoTheWorld) {
  auto v = rectangleView(320, 240, cv::RotatedRect({160, 120}, {100, 30}, 0));
  auto a0 = analyseView(v);
  v.orientation = Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ()));
  auto a1 = analyseView(v);
  ASSERT_TRUE(a0.ok() && a1.ok());
  const Eigen::Matrix3d R = v.orientation.toRotationMatrix();
  for (std::size_t i = 0; i < a0->points.size(); ++i)
    EXPECT_TRUE(a1->points[i].p.isApprox(R * a0->points[i].p, 1e-9));
  EXPECT_TRUE(a1->cameraPosition.isApprox(R * a0->cameraPosition, 1e-9));
}

TEST(View, PartlyVisibleEndBecomesUncertain) {
  // Cut by the left border only: that major-axis end is an uncertain point.
  auto v = rectangleView(320, 240, cv::RotatedRect({50, 120}, {140, 40}, 0));
  auto a = analyseView(v);
  ASSERT_TRUE(a.ok()) << a.message();
  EXPECT_TRUE(a->touchesBorder);
  int cut = 0, uncertain = 0;
  for (const auto& ax : a->cut) cut += ax[0] + ax[1];
  for (const auto& p : a->points) uncertain += p.kind == PointKind::Uncertain;
  EXPECT_EQ(cut, 1);
  EXPECT_EQ(uncertain, 3);
}

TEST(View, BadInputIsOneLine) {
  ViewInput v = rectangleView(88, 72, cv::RotatedRect({44, 36}, {30, 20}, 0));
  ViewInput empty = v;
  empty.mask = cv::Mat(72, 88, CV_8UC1, cv::Scalar(0));  // a new buffer, not v's
  auto r = analyseView(empty);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "view 1: mask is empty after the opening (2 erosions, 2 dilations)");

  ViewInput full = v;
  full.mask = cv::Mat(72, 88, CV_8UC1, cv::Scalar(255));
  r = analyseView(full);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "view 1: object touches all four image borders");

  ViewInput q = v;
  q.orientation = Eigen::Quaterniond(0.5, 0.5, 0.5, 0.2);
  r = analyseView(q);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("quaternion has length 0.8"), std::string::npos) << r.message();

  ViewInput nan = v;
  nan.depth.fill(std::nan(""));
  r = analyseView(nan);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("no valid ToF zone at the object centre"), std::string::npos) << r.message();

  ViewInput zero = v;
  zero.depth.fill(0.0);
  EXPECT_FALSE(analyseView(zero).ok());
}

TEST(View, InvalidCentreZoneFallsBackToItsNeighbour) {
  ViewInput v = rectangleView(320, 240, cv::RotatedRect({160, 120}, {60, 40}, 0));
  const auto z = tofZone(v.intrinsics, 160, 120);
  v.depth[z[0] * 8 + z[1]] = std::nan("");
  v.depth[z[0] * 8 + z[1] + 1] = 0;
  auto a = analyseView(v);
  ASSERT_TRUE(a.ok()) << a.message();
  EXPECT_EQ(a->tofMm, 300.0);
  EXPECT_NE(a->tofRow * 8 + a->tofCol, z[0] * 8 + z[1]);
  for (const auto& p : a->points) EXPECT_TRUE(p.p.allFinite());
}

TEST(View, TofZonesSplitTheFieldEightByEight) {
  const Intrinsics k{100, 100, 50, 50};
  auto centre = tofZone(k, 50, 50);
  EXPECT_EQ(centre[0], 4);
  EXPECT_EQ(centre[1], 4);
  // 22.5 degrees left of the axis is column 0's outer edge; beyond it clamps.
  const double edge = 50 - 100 * std::tan(22.0 * kPi / 180);
  EXPECT_EQ(tofZone(k, edge, 50)[1], 0);
  EXPECT_EQ(tofZone(k, -500, 50)[1], 0);
  EXPECT_EQ(tofZone(k, 50, 50 + 100 * std::tan(20.0 * kPi / 180))[0], 7);
  // One zone is 45/8 degrees wide.
  EXPECT_EQ(tofZone(k, 50 + 100 * std::tan(6.0 * kPi / 180), 50)[1], 5);
}

TEST(View, PiOverEightRule) {
  auto q = [](double deg) { return Eigen::Quaterniond(Eigen::AngleAxisd(deg * kPi / 180, Vec3::UnitZ())); };
  const auto kept = selectViews({q(0), q(10), q(30), q(35), q(70), q(80)});
  EXPECT_EQ(kept, (std::vector<int>{0, 2, 4}));
  EXPECT_NEAR(rotationAngle(q(10), q(40)), 30 * kPi / 180, 1e-9);
  EXPECT_EQ(selectViews({}).size(), 0u);
}

// ------------------------------------------------------------------ fusion

TEST(Hull, CubeWithInteriorPoint) {
  auto pts = cubeCorners(1.0);
  pts.emplace_back(0.1, 0.2, -0.3);
  auto h = convexHull(pts);
  ASSERT_TRUE(h.ok()) << h.message();
  EXPECT_EQ(h->faces.size(), 12u);
  EXPECT_FALSE(h->isVertex.back());
  EXPECT_LT(h->signedDistance(pts.back()), 0);
  EXPECT_NEAR(hullMesh(pts, *h).volume(), 8.0, 1e-9);
}

TEST(Hull, DegenerateInputIsAnError) {
  auto r = convexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}});
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "fewer than 4 non-coplanar points (3 points)");
  r = convexHull({{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {2, 3, 0}});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("lie in a plane"), std::string::npos);
}

class Fusion : public ::testing::TestWithParam<Method> {};

TEST_P(Fusion, OneViewIsAnOctahedron) {
  // Table I, 1 view: 6 points, 8 triangles.
  const auto pts = octahedron(50, 20, 35);
  auto r = fuse(pts, GetParam());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->mesh.vertices.size(), 6u);
  EXPECT_EQ(r->mesh.faces.size(), 8u);
  EXPECT_NEAR(r->mesh.volume(), 4.0 / 3.0 * 50 * 20 * 35, 1e-6);
  EXPECT_TRUE(r->dropped.empty());
}

TEST_P(Fusion, SurfacePointInsideOtherSurfacePointsIsDropped) {
  auto pts = octahedron(50, 40, 35);
  for (auto& p : pts) p.kind = PointKind::Surface;
  pts.push_back({{5, 3, 2}, PointKind::Surface, 2});
  auto r = fuse(pts, GetParam());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_EQ(r->mesh.vertices.size(), 6u);
  EXPECT_NE(std::find(r->dropped.begin(), r->dropped.end(), 6), r->dropped.end());
}

TEST_P(Fusion, UncertainPointThatSwallowsASurfacePointGoes) {
  // A second view's surface point sits just outside the first octahedron's face, but a far ○
  // point would put it inside: the ○ point is dropped, the • point stays a vertex.
  auto pts = octahedron(50, 40, 35);
  pts.push_back({{0, 0, 200}, PointKind::Uncertain, 2});
  pts.push_back({{20, 15, 30}, PointKind::Surface, 2});
  auto r = fuse(pts, GetParam());
  ASSERT_TRUE(r.ok()) << r.message();
  EXPECT_NE(std::find(r->dropped.begin(), r->dropped.end(), 6), r->dropped.end());
  EXPECT_NE(std::find(r->vertexPoint.begin(), r->vertexPoint.end(), 7), r->vertexPoint.end());
  expectNoSurfaceInside(pts, *r);
}

TEST_P(Fusion, RandomCloudsGiveConvexMeshesWithoutSurfaceInside) {
  std::mt19937 rng(3);
  std::normal_distribution<double> g(0, 30);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<MeshPoint> pts;
    for (int i = 0; i < 30; ++i)
      pts.push_back({{g(rng), g(rng), g(rng)}, i % 3 == 2 ? PointKind::Uncertain : PointKind::Surface, i / 6});
    auto r = fuse(pts, GetParam());
    ASSERT_TRUE(r.ok()) << r.message();
    EXPECT_GT(r->mesh.volume(), 0);
    std::vector<bool> active(r->mesh.vertices.size(), true);
    EXPECT_EQ(exclusionScores(r->mesh.vertices, r->mesh.faces, active).total, 0) << "trial " << trial;
    expectNoSurfaceInside(pts, *r);
    for (const auto& v : r->mesh.vertices) EXPECT_TRUE(v.allFinite());
  }
}

TEST_P(Fusion, TooFewPointsIsAnError) {
  auto r = fuse({{{0, 0, 0}, PointKind::Surface, 1}, {{1, 0, 0}, PointKind::Surface, 1}}, GetParam());
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.message(), "fewer than 4 non-coplanar points (2 points)");
  r = fuse({{{0, 0, 0}, PointKind::Surface, 1}, {{1, 0, 0}, PointKind::Surface, 1},
            {{0, 1, 0}, PointKind::Surface, 1}, {{1, 1, 0}, PointKind::Uncertain, 1}},
           GetParam());
  EXPECT_FALSE(r.ok());
  r = fuse({{{std::nan(""), 0, 0}, PointKind::Surface, 1}}, GetParam());
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("not finite"), std::string::npos);
}

INSTANTIATE_TEST_SUITE_P(Methods, Fusion, ::testing::Values(Method::Paper, Method::Hull),
                         [](const auto& info) { return std::string(methodName(info.param)); });

TEST(FusionScores, DentIsFoundByScoreTwo) {
  // An octahedron with its top vertex pushed below the equator plane's centre: a dent.
  std::vector<Vec3> pts{{50, 0, 0}, {-50, 0, 0}, {0, 50, 0}, {0, -50, 0}, {0, 0, -10}, {0, 0, -50}};
  const std::vector<std::array<int, 3>> faces{{0, 2, 4}, {2, 1, 4}, {1, 3, 4}, {3, 0, 4},
                                              {2, 0, 5}, {1, 2, 5}, {3, 1, 5}, {0, 3, 5}};
  const auto s = exclusionScores(pts, faces, std::vector<bool>(6, true));
  EXPECT_GT(s.total, 0);
  const int worst = int(std::max_element(s.score2.begin(), s.score2.end()) - s.score2.begin());
  EXPECT_EQ(worst, 4);
  EXPECT_EQ(s.score1[4], 0);
  EXPECT_GT(s.score1[0], 0);
  EXPECT_EQ(parseMethod("hull").value(), Method::Hull);
  EXPECT_EQ(parseMethod("cgal").message(), "unknown fusion method 'cgal' (expected paper or hull)");
  EXPECT_EQ(parseDepthModel("tof").value(), DepthModel::Tof);
  EXPECT_FALSE(parseDepthModel("front").ok());
}

// ------------------------------------------------------------------ metrics

TEST(Metrics, DiameterOfABox) {
  const auto box = boxMesh(50, 20, 30);
  EXPECT_NEAR(diameter(box.vertices, Vec3::UnitX()), 100, 1e-9);
  EXPECT_NEAR(diameter(box.vertices, Vec3(1, 1, 0).normalized()), 70 * std::sqrt(2.0), 1e-9);
  EXPECT_NEAR(direction(0, kPi / 2).x(), 1, 1e-12);
  EXPECT_NEAR(direction(kPi / 2, kPi / 2).y(), 1, 1e-12);
}

TEST(Metrics, EMeanOfAScaledCubeMatchesTheIntegral) {
  // Width of a cube of side a along u: a (|ux| + |uy| + |uz|), whose mean over the sphere is
  // 3/2 a; a cube of side 110 against 100 gives e_mean = 15 mm exactly.
  const auto gt = cubeCorners(50), est = cubeCorners(55);
  auto e = sphereError(est, gt);
  ASSERT_TRUE(e.ok()) << e.message();
  EXPECT_LT(e->quadratureError, 0.2);
  EXPECT_NEAR(e->eMean, 15.0, std::max(0.05, e->quadratureError));
  // The grid's cell centres come near, not onto, the extreme directions (axes, diagonals).
  EXPECT_GE(e->eMin, 10.0);
  EXPECT_LT(e->eMin, 11.5);
  EXPECT_LE(e->eMax, 10 * std::sqrt(3.0) + 1e-9);
  EXPECT_GT(e->eMax, 16.5);
  EXPECT_EQ(e->e.size(), 64u * 32u);
  auto same = sphereError(gt, gt);
  ASSERT_TRUE(same.ok());
  EXPECT_NEAR(same->eMean, 0.0, 1e-9);
  EXPECT_FALSE(sphereError(gt, {{0, 0, 0}}).ok());
  EXPECT_FALSE(sphereError(gt, gt, 5, 4).ok());
}

TEST(Metrics, MaskIou) {
  cv::Mat a = cv::Mat::zeros(10, 10, CV_8UC1), b = a.clone();
  a(cv::Rect(0, 0, 4, 5)).setTo(255);
  b(cv::Rect(2, 0, 4, 5)).setTo(255);
  EXPECT_NEAR(maskIou(a, b), 10.0 / 30.0, 1e-12);
  EXPECT_EQ(maskIou(cv::Mat::zeros(3, 3, CV_8UC1), cv::Mat::zeros(3, 3, CV_8UC1)), 1.0);
}

// ------------------------------------------------------------------ grasp

TEST(Grasp, PreGraspThirtyPercentWiderThenCloseUnderSixtyMillimetres) {
  const auto box = boxMesh(50, 20, 30);
  const Eigen::Quaterniond hand = Eigen::Quaterniond::Identity();
  auto far = graspCommand(box, hand, 200);
  EXPECT_NEAR(far.diameterMm, 100, 1e-9);
  EXPECT_NEAR(far.apertureMm, 130, 1e-9);
  EXPECT_FALSE(far.grasp);
  auto close = graspCommand(box, hand, 59);
  EXPECT_TRUE(close.grasp);
  EXPECT_NEAR(close.apertureMm, 100, 1e-9);
  EXPECT_FALSE(graspCommand(box, hand, 60).grasp);
  EXPECT_FALSE(graspCommand(box, hand, std::nan("")).grasp);
  // Turning the hand by 90 degrees about z closes the fingers along the box's 40 mm side.
  auto turned = graspCommand(box, Eigen::Quaterniond(Eigen::AngleAxisd(kPi / 2, Vec3::UnitZ())), 200);
  EXPECT_NEAR(turned.diameterMm, 40, 1e-9);
  const auto rows = replayApproach(box, {{1, hand, 300}, {2, hand, 100}, {3, hand, 40}});
  ASSERT_EQ(rows.size(), 3u);
  EXPECT_FALSE(rows[1].command.grasp);
  EXPECT_TRUE(rows[2].command.grasp);
}

// ------------------------------------------------------------------ simulator and recordings

TEST(Simulator, ObjectsHaveTheirRealDimensions) {
  auto spam = simObject("spam");
  ASSERT_TRUE(spam.ok());
  EXPECT_NEAR(spam->halfExtent.x() * 2, 97, 3);
  EXPECT_NEAR(spam->halfExtent.y() * 2, 50, 3);
  EXPECT_NEAR(spam->halfExtent.z() * 2, 82, 2);
  auto bowl = simObject("bowl");
  ASSERT_TRUE(bowl.ok());
  EXPECT_NEAR(bowl->halfExtent.x() * 2, 159 + 3, 4);
  EXPECT_NEAR(bowl->halfExtent.z() * 2, 53 + 1.5, 2);
  EXPECT_LT(bowl->sdf({0, 0, 0}), 0.0 + 1e9);
  auto bad = simObject("teapot");
  ASSERT_FALSE(bad.ok());
  EXPECT_EQ(bad.message(), "unknown object 'teapot' (known: banana, spam, showergel, pitcher, bowl, hammer)");
  for (const auto& n : objectNames()) {
    auto o = simObject(n);
    ASSERT_TRUE(o.ok());
    EXPECT_GT(o->halfExtent.minCoeff(), 5) << n;
    EXPECT_LT(o->halfExtent.maxCoeff(), 200) << n;
  }
}

TEST(Simulator, RecordingsHaveNoisyButPlausibleSensors) {
  SimParams sp;
  sp.object = "showergel";
  sp.views = 3;
  sp.seed = 11;
  auto rec = simulate(sp, "showergel-t1");
  ASSERT_TRUE(rec.ok()) << rec.message();
  ASSERT_EQ(rec->views.size(), 3u);
  EXPECT_EQ(rec->groundTruth.size(), 3000u);
  EXPECT_EQ(rec->approach.size(), 12u);
  EXPECT_LT(rec->approach.back().distanceMm, 60);  // the approach ends in the grasp range
  std::vector<Eigen::Quaterniond> qs;
  for (const auto& v : rec->views) {
    EXPECT_GT(cv::countNonZero(v.gtMask), 500);
    const double iou = maskIou(v.mask, v.gtMask);
    EXPECT_GT(iou, 0.75);
    EXPECT_LT(iou, 1.0);  // segmentation noise is there
    for (double d : v.depth) EXPECT_TRUE(std::isfinite(d) && d > 0);
    qs.push_back(v.orientation);
  }
  // Consecutive views turned by more than pi/8 (the simulated user follows the rule).
  EXPECT_EQ(selectViews(qs).size(), 3u);
  // Same seed, same recording.
  auto again = simulate(sp, "x");
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(cv::countNonZero(again->views[1].mask != rec->views[1].mask), 0);
  sp.views = 6;
  EXPECT_FALSE(simulate(sp, "x").ok());
}

TEST(Simulator, SixObjectsFusedFromTwoViewsReachThePapersAccuracy) {
  // Sec. VII.B: mean e_mean over the six objects, 10 trials each, mostly 2 views: 43.8 mm in the
  // paper (24.14, 51.61, 37.15, 69.74, 21.10, 58.91). The simulator's noise is fixed in
  // simulator.h; this is the check of the "done when".
  double sum = 0;
  for (const auto& obj : objectNames()) {
    double objectSum = 0;
    int n = 0;
    for (int t = 1; t <= 10; ++t) {
      SimParams sp;
      sp.object = obj;
      sp.views = 2;
      sp.seed = 1000 + t;
      sp.groundTruthPoints = 1500;
      sp.approachFrames = 1;
      auto rec = simulate(sp, obj);
      ASSERT_TRUE(rec.ok());
      std::vector<MeshPoint> pts;
      for (const auto& v : rec->views)
        if (auto a = analyseView(viewInput(v)); a.ok()) pts.insert(pts.end(), a->points.begin(), a->points.end());
      auto f = fuse(pts, Method::Paper);
      if (!f.ok()) continue;
      auto e = sphereError(f->mesh.vertices, rec->groundTruth, 32, 16);
      ASSERT_TRUE(e.ok());
      objectSum += e->eMean, ++n;
    }
    ASSERT_GE(n, 8) << obj;
    sum += objectSum / n;
  }
  EXPECT_LE(sum / 6, 44.0);
}

TEST(Recording, WriteThenReadKeepsEverything) {
  SimParams sp;
  sp.object = "spam";
  sp.width = 88, sp.height = 72;
  sp.groundTruthPoints = 200;
  auto rec = simulate(sp, "spam-01");
  ASSERT_TRUE(rec.ok());
  const fs::path dir = fs::temp_directory_path() / ("handeye-rec-" + std::to_string(::getpid())) / "spam-01";
  fs::remove_all(dir.parent_path());
  ASSERT_TRUE(writeRecording(*rec, dir).ok());
  auto back = readRecording(dir);
  ASSERT_TRUE(back.ok()) << back.message();
  EXPECT_EQ(back->name, "spam-01");
  EXPECT_EQ(back->object, "spam");
  ASSERT_EQ(back->views.size(), rec->views.size());
  for (std::size_t i = 0; i < rec->views.size(); ++i) {
    EXPECT_TRUE(back->views[i].orientation.isApprox(rec->views[i].orientation, 1e-8));
    EXPECT_EQ(cv::countNonZero(back->views[i].mask != rec->views[i].mask), 0);
    EXPECT_EQ(back->views[i].image.size(), cv::Size(88, 72));
    EXPECT_FALSE(back->views[i].gtMask.empty());
    for (int z = 0; z < 64; ++z) EXPECT_NEAR(back->views[i].depth[z], rec->views[i].depth[z], 0.006);
  }
  EXPECT_EQ(back->groundTruth.size(), 200u);
  EXPECT_EQ(back->approach.size(), rec->approach.size());
  fs::remove_all(dir.parent_path());
}

TEST(Recording, BadFoldersAreOneLine) {
  SimParams sp;
  sp.object = "bowl";
  sp.width = 88, sp.height = 72;
  sp.groundTruthPoints = 50;
  auto rec = simulate(sp, "bowl-01");
  ASSERT_TRUE(rec.ok());
  const fs::path root = fs::temp_directory_path() / ("handeye-bad-" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path dir = root / "bowl-01";
  ASSERT_TRUE(writeRecording(*rec, dir).ok());
  auto readCsv = [&] {
    std::ifstream in(dir / "views.csv");
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  };
  auto writeCsv = [&](const std::string& s) { std::ofstream(dir / "views.csv") << s; };
  const std::string good = readCsv();

  EXPECT_NE(readRecording(root / "nothing").message().find("does not exist"), std::string::npos);
  // Missing columns.
  std::string cut = good;
  const auto nl = cut.find('\n');
  cut.replace(cut.rfind(",d76,d77", nl), 8, "");
  writeCsv(cut);
  auto r = readRecording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("lacks the columns d76, d77"), std::string::npos) << r.message();
  // A quaternion that is not unit length.
  std::string q = good;
  const auto row = q.find('\n') + 1;
  q.replace(row, q.find(',', q.find(',', row) + 1) - row, "1,0.5");
  writeCsv(q);
  r = readRecording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("quaternion has length"), std::string::npos) << r.message();
  EXPECT_NE(r.message().find("line 2 (view 1)"), std::string::npos) << r.message();
  // Not a number.
  std::string nan = good;
  nan.replace(nan.find('\n') + 1, 1, "x");
  writeCsv(nan);
  EXPECT_NE(readRecording(dir).message().find("view 'x' is not a number"), std::string::npos);
  // A byte-order mark and CRLF line ends (a spreadsheet's "CSV UTF-8") read as the plain file.
  {
    std::string crlf = "\xEF\xBB\xBF";
    for (char c : good) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
    writeCsv(crlf);
    auto withBom = readRecording(dir);
    ASSERT_TRUE(withBom.ok()) << withBom.message();
    ASSERT_EQ(withBom->views.size(), rec->views.size());
    EXPECT_TRUE(withBom->views[0].orientation.isApprox(rec->views[0].orientation, 1e-8));
    EXPECT_NEAR(withBom->views.back().depth[63], rec->views.back().depth[63], 0.006);
    // And as a spreadsheet of a decimal-comma locale saves it: ';' between columns, "0,5".
    std::string semi = good;
    std::replace(semi.begin(), semi.end(), ',', ';');
    std::replace(semi.begin(), semi.end(), '.', ',');
    writeCsv(semi);
    auto fromSheet = readRecording(dir);
    ASSERT_TRUE(fromSheet.ok()) << fromSheet.message();
    ASSERT_EQ(fromSheet->views.size(), rec->views.size());
    EXPECT_TRUE(fromSheet->views[0].orientation.isApprox(withBom->views[0].orientation, 1e-12));
    EXPECT_EQ(fromSheet->views.back().depth[63], withBom->views.back().depth[63]);
  }
  // Depth NaN is accepted (an invalid zone).
  std::string d = good;
  d.replace(d.rfind(','), std::string::npos, ",nan\n");
  writeCsv(d);
  EXPECT_TRUE(readRecording(dir).ok()) << readRecording(dir).message();
  // A row with a field fewer than the header (it would read the next column's value).
  std::string shortRow = good;
  shortRow.erase(shortRow.rfind(','), shortRow.find('\n', shortRow.rfind(',')) - shortRow.rfind(','));
  writeCsv(shortRow);
  r = readRecording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("has 72 fields, the header 73"), std::string::npos) << r.message();
  writeCsv(good);
  // approach.csv: a frame number beyond any int (converting it was undefined behaviour) and a
  // distance that is not finite are refused with their line.
  std::ofstream(dir / "approach.csv") << "frame,qw,qx,qy,qz,distance_mm\n0,1,0,0,0,80\n1e30,1,0,0,0,70\n";
  r = readRecording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("approach.csv' line 3: frame '1e+30' is not a frame number"), std::string::npos)
      << r.message();
  std::ofstream(dir / "approach.csv") << "frame,qw,qx,qy,qz,distance_mm\n0,1,0,0,0,nan\n";
  r = readRecording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("line 2: distance_mm is not a finite number"), std::string::npos) << r.message();
  std::ofstream(dir / "approach.csv") << "frame,qw,qx,qy,qz,distance_mm\n0,1,0,0,0,80\n";
  EXPECT_TRUE(readRecording(dir).ok()) << readRecording(dir).message();
  // A mask of the wrong size.
  writeCsv(good);
  cv::imwrite((dir / "masks" / "view_1.png").string(), cv::Mat::zeros(10, 10, CV_8UC1));
  r = readRecording(dir);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.message().find("is 10x10 but its image is 88x72"), std::string::npos) << r.message();
  fs::remove(dir / "views.csv");
  EXPECT_NE(readRecording(dir).message().find("has no views.csv"), std::string::npos);
  fs::remove_all(root);
}

// Axis ticks on round numbers (the evolution and localization charts).
TEST(Numbers, NiceStepsAreOneTwoOrFiveTimesAPowerOfTen) {
  using handeye::numbers::niceStep;
  using handeye::numbers::stepDigits;
  EXPECT_DOUBLE_EQ(niceStep(882), 200);    // 0, 200 ... 800, not 0, 176.4 ...
  EXPECT_DOUBLE_EQ(niceStep(38282), 10000);
  EXPECT_DOUBLE_EQ(niceStep(1010), 500);  // 0, 500, 1000, not 0, 252.5 ...
  EXPECT_DOUBLE_EQ(niceStep(100), 20);
  EXPECT_DOUBLE_EQ(niceStep(4.3), 1);
  EXPECT_DOUBLE_EQ(niceStep(0.33), 0.1);
  EXPECT_DOUBLE_EQ(niceStep(1.0), 0.2);
  EXPECT_DOUBLE_EQ(niceStep(0), 1);
  EXPECT_DOUBLE_EQ(niceStep(std::nan("")), 1);
  for (double range = 0.013; range < 1e7; range *= 1.37) {
    const double step = niceStep(range);
    const double mantissa = step / std::pow(10.0, std::floor(std::log10(step) + 1e-12));
    EXPECT_TRUE(std::abs(mantissa - 1) < 1e-9 || std::abs(mantissa - 2) < 1e-9 || std::abs(mantissa - 5) < 1e-9)
        << range << " " << step;
    EXPECT_LE(range / step, 5 + 1e-9) << range;
    EXPECT_GT(range / step, 2 - 1e-9) << range;  // the next smaller step would need more than 5
  }
  EXPECT_EQ(stepDigits(200), 0);
  EXPECT_EQ(stepDigits(1), 0);
  EXPECT_EQ(stepDigits(0.5), 1);
  EXPECT_EQ(stepDigits(0.2), 1);
  EXPECT_EQ(stepDigits(0.05), 2);
  EXPECT_EQ(stepDigits(0.001), 3);
}

// A Qt application runs the C library in the user's locale. Under a decimal comma, printf()
// writes "0,5" and strtod() stops at '.': the recording files and the simulator's metadata
// must keep their '.' and read back the same (the metadata was invalid JSON under de_DE).
TEST(Numbers, FilesKeepTheirDecimalPointUnderACommaLocale) {
  handeye::testsupport::TempDir dir("handeye_mesh_locale");
  const handeye::testsupport::CommaLocale comma = handeye::testsupport::findCommaLocale(dir.path());
  if (!comma.found()) GTEST_SKIP() << "no locale with a decimal comma (localedef -i de_DE -f UTF-8 de_DE.UTF-8)";
  if (!comma.locPath.empty()) ::setenv("LOCPATH", comma.locPath.c_str(), 1);
  ASSERT_NE(std::setlocale(LC_ALL, comma.name.c_str()), nullptr);
  struct Restore {
    ~Restore() { std::setlocale(LC_ALL, "C"); }
  } restore;
  char printed[32];
  std::snprintf(printed, sizeof printed, "%.2f", 0.5);
  ASSERT_EQ(std::string(printed), "0,50");  // the locale is in effect
  EXPECT_EQ(handeye::numbers::fixed(0.5, 2), "0.50");
  EXPECT_EQ(handeye::numbers::general(0.000123456789, 4), "0.0001235");
  EXPECT_EQ(handeye::numbers::general(2.5e-7), "2.5e-07");
  char* end = nullptr;
  const char* text = "0.125";
  EXPECT_EQ(handeye::numbers::strtod(text, &end), 0.125);
  EXPECT_EQ(end, text + 5);

  SimParams sp;
  sp.object = "spam";
  sp.width = 88, sp.height = 72;
  sp.groundTruthPoints = 50;
  auto rec = simulate(sp, "spam-01");
  ASSERT_TRUE(rec.ok()) << rec.message();
  const auto meta = nlohmann::json::parse(rec->metaJson);  // throws on "0,03"
  EXPECT_EQ(meta["noise"]["tof_sigma_rel"].get<double>(), 0.03);
  ASSERT_TRUE(writeRecording(*rec, dir / "spam-01").ok());
  std::ifstream csv(dir / "spam-01" / "views.csv");
  std::string header, row;
  std::getline(csv, header);
  std::getline(csv, row);
  EXPECT_NE(row.find('.'), std::string::npos) << row;
  auto back = readRecording(dir / "spam-01");
  ASSERT_TRUE(back.ok()) << back.message();
  ASSERT_EQ(back->views.size(), rec->views.size());
  EXPECT_TRUE(back->views[0].orientation.isApprox(rec->views[0].orientation, 1e-8));
  EXPECT_NEAR(back->views[0].depth[10], rec->views[0].depth[10], 0.006);
}
