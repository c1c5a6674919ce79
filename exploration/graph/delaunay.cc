#include "exploration/graph/delaunay.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <numeric>

namespace sightline::exploration {

namespace {

double Cross(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  return (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
}

}  // namespace

bool InCircumcircle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    const Eigen::Vector2d& p) {
  const Eigen::Vector2d da = a - p, db = b - p, dc = c - p;
  const double det = (da.squaredNorm()) * (db.x() * dc.y() - dc.x() * db.y()) -
                     (db.squaredNorm()) * (da.x() * dc.y() - dc.x() * da.y()) +
                     (dc.squaredNorm()) * (da.x() * db.y() - db.x() * da.y());
  return det > 0.0;
}

std::vector<std::array<int, 3>> DelaunayTriangles(const std::vector<Eigen::Vector2d>& points) {
  const int n = static_cast<int>(points.size());
  if (n < 3) return {};
  Eigen::Vector2d lo = points[0], hi = points[0];
  for (const Eigen::Vector2d& p : points) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double span = std::max({(hi - lo).maxCoeff(), 1e-9});
  const Eigen::Vector2d mid = 0.5 * (lo + hi);
  // The enclosing triangle (indices n, n+1, n+2). Its corners stand in for
  // points at infinity: a circle through two hull points and a corner
  // differs from the half-plane beyond their edge by about
  // span^2 / (8 * distance), so the corners are far enough out (1e5 spans)
  // that no hull triangle is lost to that difference, and near enough that
  // the incircle determinant keeps ~1e-11 relative precision.
  constexpr double kFar = 1e5;
  std::vector<Eigen::Vector2d> v = points;
  v.push_back(mid + Eigen::Vector2d(-kFar * span, -kFar * span));
  v.push_back(mid + Eigen::Vector2d(kFar * span, -kFar * span));
  v.push_back(mid + Eigen::Vector2d(0.0, kFar * span));
  std::vector<std::array<int, 3>> triangles = {{n, n + 1, n + 2}};
  const double coincident = 1e-12 * span;
  for (int i = 0; i < n; ++i) {
    bool duplicate = false;
    for (int j = 0; j < i && !duplicate; ++j) {
      duplicate = (points[j] - points[i]).norm() <= coincident;
    }
    if (duplicate) continue;
    // The cavity: every triangle whose circumcircle contains the point; its
    // boundary is the edges that belong to exactly one cavity triangle.
    std::map<std::pair<int, int>, int> edge_count;
    std::vector<std::array<int, 3>> kept;
    std::vector<std::pair<int, int>> cavity_edges;
    for (const auto& t : triangles) {
      if (InCircumcircle(v[t[0]], v[t[1]], v[t[2]], v[i])) {
        for (int k = 0; k < 3; ++k) {
          const int a = t[k], b = t[(k + 1) % 3];
          cavity_edges.emplace_back(a, b);
          ++edge_count[{std::min(a, b), std::max(a, b)}];
        }
      } else {
        kept.push_back(t);
      }
    }
    for (const auto& [a, b] : cavity_edges) {
      if (edge_count[{std::min(a, b), std::max(a, b)}] != 1) continue;
      // (a, b) runs counter-clockwise around the cavity, so (a, b, i) is
      // counter-clockwise too.
      kept.push_back({a, b, i});
    }
    triangles = std::move(kept);
  }
  std::vector<std::array<int, 3>> out;
  for (const auto& t : triangles) {
    if (t[0] >= n || t[1] >= n || t[2] >= n) continue;
    if (std::abs(Cross(v[t[0]], v[t[1]], v[t[2]])) <= 1e-12 * span * span) continue;
    out.push_back(t);
  }
  return out;
}

std::vector<std::pair<int, int>> DelaunayEdges(const std::vector<Eigen::Vector2d>& points) {
  std::vector<std::pair<int, int>> edges;
  for (const auto& t : DelaunayTriangles(points)) {
    for (int k = 0; k < 3; ++k) {
      edges.emplace_back(std::min(t[k], t[(k + 1) % 3]), std::max(t[k], t[(k + 1) % 3]));
    }
  }
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
  if (edges.empty() && points.size() >= 2) {
    // Collinear (or two) points: a chain along the line.
    const Eigen::Vector2d direction = points.back() - points.front();
    std::vector<int> order(points.size());
    std::iota(order.begin(), order.end(), 0);
    std::sort(order.begin(), order.end(), [&](int a, int b) {
      return points[static_cast<size_t>(a)].dot(direction) <
             points[static_cast<size_t>(b)].dot(direction);
    });
    for (size_t k = 1; k < order.size(); ++k) {
      edges.emplace_back(std::min(order[k - 1], order[k]), std::max(order[k - 1], order[k]));
    }
    std::sort(edges.begin(), edges.end());
  }
  return edges;
}

}  // namespace sightline::exploration
