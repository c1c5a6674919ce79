#include <gtest/gtest.h>

#include <opencv2/calib3d.hpp>
#include <set>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/occupancy_map.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"
#include "estimation/geometry/random.h"
#include "estimation/geometry/statistics.h"
#include "tests/support/test_support.h"

namespace sightline {
namespace {

using testing::Pose2Near;
using testing::Pose3Near;

TEST(NormalizeAngle, WrapsIntoHalfOpenInterval) {
  EXPECT_NEAR(NormalizeAngle(3 * M_PI), -M_PI, 1e-12);
  EXPECT_NEAR(NormalizeAngle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_NEAR(NormalizeAngle(0.25), 0.25, 1e-15);
  EXPECT_NEAR(NormalizeAngle(2 * M_PI + 0.1), 0.1, 1e-12);
  EXPECT_TRUE(std::isnan(NormalizeAngle(NAN)));
}

TEST(Median, MiddleValueOrMeanOfTheTwoMiddleValues) {
  EXPECT_EQ(Median({}), 0.0);
  EXPECT_EQ(Median({4.0}), 4.0);
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({10.0, 1.0, 4.0, 2.0}), 3.0);  // (2 + 4) / 2, whatever the order
  EXPECT_EQ(Median({5.0, 5.0, -1.0, 7.0, 5.0, 0.0}), 5.0);
}

TEST(Pose2, ComposeInverseBetween) {
  const Pose2 a(1.0, 2.0, M_PI / 2);
  const Pose2 b(0.5, 0.0, 0.1);
  // a * b: b's translation rotated by 90 degrees.
  EXPECT_TRUE(Pose2Near(Pose2(1.0, 2.5, M_PI / 2 + 0.1), a * b, 1e-12, 1e-12));
  EXPECT_TRUE(Pose2Near(Pose2(), a * a.Inverse(), 1e-12, 1e-12));
  EXPECT_TRUE(Pose2Near(b, Between(a, a * b), 1e-12, 1e-12));
  const Eigen::Vector2d p = a * Eigen::Vector2d(1, 0);
  EXPECT_NEAR(p.x(), 1.0, 1e-12);
  EXPECT_NEAR(p.y(), 3.0, 1e-12);
}

TEST(Pose3, RpyRoundTripAndPlanarLift) {
  const Eigen::Matrix3d r = RotationFromRpy(0.1, -0.2, 2.5);
  const Eigen::Vector3d rpy = RpyFromRotation(r);
  EXPECT_NEAR(rpy[0], 0.1, 1e-12);
  EXPECT_NEAR(rpy[1], -0.2, 1e-12);
  EXPECT_NEAR(rpy[2], 2.5, 1e-12);
  const Pose2 p(3.0, -1.0, -2.0);
  EXPECT_TRUE(Pose2Near(p, Pose2FromPose3(Pose3FromPose2(p, 0.7)), 1e-12, 1e-12));
}

TEST(Pose3, LookAtFollowsOpenCvConvention) {
  // A camera at 2.5 m looking along +x and slightly down.
  const Pose3 t_map_camera = LookAt({0, 0, 2.5}, {4, 0, 1.0});
  const Eigen::Matrix3d r = t_map_camera.linear();
  EXPECT_NEAR(r.determinant(), 1.0, 1e-12);
  EXPECT_GT(r.col(2).x(), 0.9);            // z forward
  EXPECT_LT(r.col(2).z(), 0.0);            // looking down
  EXPECT_NEAR(r.col(0).y(), -1.0, 1e-12);  // x right = world -y
  EXPECT_LT(r.col(1).z(), 0.0);            // y down
  // The target projects onto the optical axis.
  const Eigen::Vector3d p = t_map_camera.inverse() * Eigen::Vector3d(4, 0, 1.0);
  EXPECT_NEAR(p.x(), 0.0, 1e-12);
  EXPECT_NEAR(p.y(), 0.0, 1e-12);
  EXPECT_GT(p.z(), 0.0);
}

GridGeometry TenByTen() {
  GridGeometry g;
  g.resolution_m = 0.1;
  g.origin_m = Eigen::Vector2d(-0.5, -0.5);
  g.width = 10;
  g.height = 10;
  return g;
}

TEST(TraverseSegment, VisitsFourConnectedCellsFromStartToEnd) {
  const GridGeometry g = TenByTen();
  std::vector<CellIndex> cells;
  TraverseSegment(g, {-0.43, -0.41}, {0.37, 0.12}, [&](const CellIndex& c) {
    cells.push_back(c);
    return true;
  });
  ASSERT_FALSE(cells.empty());
  EXPECT_EQ(cells.front(), g.WorldToCell({-0.43, -0.41}));
  EXPECT_EQ(cells.back(), g.WorldToCell({0.37, 0.12}));
  for (size_t i = 1; i < cells.size(); ++i) {
    EXPECT_EQ(std::abs(cells[i].x - cells[i - 1].x) + std::abs(cells[i].y - cells[i - 1].y), 1);
  }
  // Manhattan length of the cell walk.
  const CellIndex a = cells.front(), b = cells.back();
  EXPECT_EQ(cells.size(), static_cast<size_t>(std::abs(b.x - a.x) + std::abs(b.y - a.y) + 1));
}

// Each cell's span is the part of the segment inside that cell's square
// (computed here by clipping against the square), and the spans tile [0, 1].
TEST(TraverseSegmentSpans, SpansAreThePartOfTheSegmentInEachCell) {
  const GridGeometry g = TenByTen();
  const Eigen::Vector2d from(-0.43, -0.41), to(0.37, 0.12);
  const Eigen::Vector2d d = to - from;
  double t_prev = 0.0;
  int cells = 0;
  TraverseSegmentSpans(g, from, to, [&](const CellIndex& c, double t_in, double t_out) {
    ++cells;
    EXPECT_DOUBLE_EQ(t_in, t_prev);
    EXPECT_LE(t_in, t_out);
    const Eigen::Vector2d lo = g.origin_m + g.resolution_m * Eigen::Vector2d(c.x, c.y);
    const Eigen::Vector2d hi = lo + Eigen::Vector2d::Constant(g.resolution_m);
    double t0 = 0.0, t1 = 1.0;
    for (int axis = 0; axis < 2; ++axis) {
      double ta = (lo[axis] - from[axis]) / d[axis], tb = (hi[axis] - from[axis]) / d[axis];
      if (ta > tb) std::swap(ta, tb);
      t0 = std::max(t0, ta);
      t1 = std::min(t1, tb);
    }
    EXPECT_NEAR(t_in, t0, 1e-12) << c.x << " " << c.y;
    EXPECT_NEAR(t_out, t1, 1e-12) << c.x << " " << c.y;
    t_prev = t_out;
    return true;
  });
  EXPECT_EQ(cells, 8 + 6 + 1);  // x from cell 0 to 8, y from 0 to 6
  EXPECT_DOUBLE_EQ(t_prev, 1.0);
  // Stopping early: only the cells up to the one that said stop.
  int visited = 0;
  TraverseSegmentSpans(g, from, to,
                       [&](const CellIndex&, double, double) { return ++visited < 3; });
  EXPECT_EQ(visited, 3);
}

TEST(OccupancyMap, CastRayHitsWallAtExactDistance) {
  OccupancyMap map(TenByTen(), 0);
  for (int y = 0; y < 10; ++y) map.set({8, y}, 100);  // wall at x in [0.3, 0.4)
  EXPECT_NEAR(map.CastRay({-0.2, 0.03}, 0.0, 5.0), 0.5, 1e-9);
  // 45 degrees: the wall face x = 0.3 is reached after 0.5 * sqrt(2).
  EXPECT_NEAR(map.CastRay({-0.2, -0.45}, M_PI / 4, 5.0), 0.5 * std::sqrt(2.0), 1e-9);
  // Away from the wall: leaves the map, returns max range.
  EXPECT_DOUBLE_EQ(map.CastRay({0.0, 0.0}, M_PI, 3.0), 3.0);
  EXPECT_FALSE(map.LineOfSight({-0.2, 0.0}, {0.45, 0.0}));
  EXPECT_TRUE(map.LineOfSight({-0.2, 0.0}, {0.25, 0.3}));
  EXPECT_EQ(map.CountFree(), 90u);
  EXPECT_EQ(map.ValueAt({5.0, 5.0}), OccupancyMap::kUnknown);
}

TEST(OccupancyMap, CastRayCanTreatUnknownAndTheEdgeAsWalls) {
  OccupancyMap map(TenByTen(), 0);
  for (int y = 0; y < 10; ++y) map.set({6, y}, OccupancyMap::kUnknown);  // x in [0.1, 0.2)
  // Unknown cells are transparent by default, walls when asked.
  EXPECT_DOUBLE_EQ(map.CastRay({-0.2, 0.03}, 0.0, 5.0), 5.0);
  EXPECT_NEAR(map.CastRay({-0.2, 0.03}, 0.0, 5.0, true), 0.3, 1e-9);
  // Leaving the map stops the ray at the edge (x = -0.5) when asked.
  EXPECT_NEAR(map.CastRay({-0.2, 0.03}, M_PI, 5.0, true), 0.3, 1e-9);
  EXPECT_DOUBLE_EQ(map.CastRay({-0.2, 0.03}, M_PI, 5.0), 5.0);
}

TEST(Rng, DeterministicForSeedAndForksIndependent) {
  Rng a(42), b(42), c(43);
  for (int i = 0; i < 100; ++i) EXPECT_EQ(a.NextU64(), b.NextU64());
  EXPECT_NE(Rng(42).NextU64(), c.NextU64());
  Rng f1 = a.Fork(1), f1b = b.Fork(1), f2 = a.Fork(2);
  EXPECT_EQ(f1.NextU64(), f1b.NextU64());
  EXPECT_NE(Rng(42).Fork(1).NextU64(), f2.NextU64());
  // Forks depend on the seed only, not on how much the parent has drawn.
  Rng fresh(42);
  EXPECT_EQ(fresh.Fork(7).NextU64(), a.Fork(7).NextU64());
}

TEST(Rng, GaussianMomentsAndUniformRange) {
  Rng rng(7);
  const int n = 200000;
  double sum = 0, sum2 = 0, sum4 = 0;
  for (int i = 0; i < n; ++i) {
    const double g = rng.Gaussian();
    sum += g;
    sum2 += g * g;
    sum4 += g * g * g * g;
  }
  EXPECT_NEAR(sum / n, 0.0, 0.01);
  EXPECT_NEAR(sum2 / n, 1.0, 0.01);
  EXPECT_NEAR(sum4 / n, 3.0, 0.05);  // kurtosis of a normal
  std::set<uint64_t> seen;
  for (int i = 0; i < 1000; ++i) {
    const double u = rng.Uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    seen.insert(rng.UniformIndex(5));
  }
  EXPECT_EQ(seen.size(), 5u);
}

TEST(CameraModel, MatchesOpenCvProjectPoints) {
  CameraIntrinsics k;
  k.width = 640;
  k.height = 480;
  k.fx = 520.0;
  k.fy = 515.0;
  k.cx = 321.5;
  k.cy = 238.0;
  k.distortion = {-0.28, 0.09, 0.001, -0.0005, -0.01};
  const cv::Matx33d cv_k(k.fx, 0, k.cx, 0, k.fy, k.cy, 0, 0, 1);
  const std::vector<double> dist(k.distortion.begin(), k.distortion.end());
  std::vector<cv::Point3d> pts;
  for (double x = -1.0; x <= 1.0; x += 0.5)
    for (double y = -0.6; y <= 0.6; y += 0.3) pts.emplace_back(x, y, 2.0 + 0.1 * x);
  std::vector<cv::Point2d> expected;
  cv::projectPoints(pts, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), cv_k, dist, expected);
  for (size_t i = 0; i < pts.size(); ++i) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(Project(k, {pts[i].x, pts[i].y, pts[i].z}, &uv));
    EXPECT_NEAR(uv.x(), expected[i].x, 1e-9);
    EXPECT_NEAR(uv.y(), expected[i].y, 1e-9);
  }
  Eigen::Vector2d uv;
  EXPECT_FALSE(Project(k, {0.0, 0.0, -1.0}, &uv));
  EXPECT_NEAR(k.HorizontalFov(), 2 * std::atan(320.0 / 520.0), 1e-12);
}

}  // namespace
}  // namespace sightline
