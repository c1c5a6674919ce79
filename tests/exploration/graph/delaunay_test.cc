// Bowyer-Watson output is a Delaunay triangulation: every triangle's
// circumcircle is empty, and the triangles tile the convex hull (the
// Euler count 2n - 2 - h and the hull's area).
#include "exploration/graph/delaunay.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "estimation/geometry/random.h"

namespace sightline::exploration {
namespace {

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

// Andrew's monotone chain: the hull's vertices, counter-clockwise.
std::vector<Eigen::Vector2d> ConvexHull(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  std::vector<Eigen::Vector2d> h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

double PolygonArea(const std::vector<Eigen::Vector2d>& p) {
  double a = 0.0;
  for (size_t i = 0; i < p.size(); ++i)
    a += Cross(Eigen::Vector2d::Zero(), p[i], p[(i + 1) % p.size()]);
  return 0.5 * a;
}

std::vector<Eigen::Vector2d> RandomPoints(int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Eigen::Vector2d> p;
  for (int i = 0; i < n; ++i) p.emplace_back(rng.Uniform(0.0, 40.0), rng.Uniform(0.0, 25.0));
  return p;
}

TEST(DelaunayTest, EveryCircumcircleIsEmptyAndTheTrianglesTileTheHull) {
  for (const int n : {3, 4, 5, 10, 35, 120}) {
    for (uint64_t seed = 1; seed <= 20; ++seed) {
      SCOPED_TRACE("n " + std::to_string(n) + " seed " + std::to_string(seed));
      const std::vector<Eigen::Vector2d> p = RandomPoints(n, seed);
      const auto triangles = DelaunayTriangles(p);
      double area = 0.0;
      for (const auto& t : triangles) {
        const double a = 0.5 * Cross(p[t[0]], p[t[1]], p[t[2]]);
        EXPECT_GT(a, 0.0) << "not counter-clockwise";
        area += a;
        for (int k = 0; k < n; ++k) {
          if (k == t[0] || k == t[1] || k == t[2]) continue;
          EXPECT_FALSE(InCircumcircle(p[t[0]], p[t[1]], p[t[2]], p[k]))
              << "point " << k << " inside the circumcircle of (" << t[0] << ", " << t[1] << ", "
              << t[2] << ")";
        }
      }
      const std::vector<Eigen::Vector2d> hull = ConvexHull(p);
      EXPECT_EQ(triangles.size(), 2 * p.size() - 2 - hull.size());
      EXPECT_NEAR(area, PolygonArea(hull), 1e-9 * PolygonArea(hull));
      // Edges: each once, each triangle's three among them; interior edges
      // are shared by two triangles: E = 3n - 3 - h.
      const auto edges = DelaunayEdges(p);
      EXPECT_EQ(edges.size(), 3 * p.size() - 3 - hull.size());
      for (const auto& [a, b] : edges) EXPECT_LT(a, b);
    }
  }
}

TEST(DelaunayTest, CollinearPointsAreChainedInOrder) {
  const std::vector<Eigen::Vector2d> p = {{0, 0}, {3, 3}, {1, 1}, {2, 2}};
  EXPECT_TRUE(DelaunayTriangles(p).empty());
  const auto edges = DelaunayEdges(p);
  const std::set<std::pair<int, int>> expected = {{0, 2}, {2, 3}, {1, 3}};
  const std::set<std::pair<int, int>> got(edges.begin(), edges.end());
  EXPECT_EQ(got, expected);
  EXPECT_TRUE(DelaunayEdges({{0, 0}}).empty());
  EXPECT_EQ(DelaunayEdges({{0, 0}, {1, 0}}).size(), 1u);
}

TEST(DelaunayTest, SquareGetsTwoTrianglesAndDuplicatesAreDropped) {
  const std::vector<Eigen::Vector2d> p = {{0, 0}, {1, 0}, {1, 1.1}, {0, 1}, {1, 0}};
  const auto triangles = DelaunayTriangles(p);
  EXPECT_EQ(triangles.size(), 2u);
  for (const auto& t : triangles) {
    for (int v : t) EXPECT_NE(v, 4) << "the duplicate of point 1 was used";
  }
}

}  // namespace
}  // namespace sightline::exploration
