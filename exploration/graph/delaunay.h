// Delaunay triangulation of points in the plane by the Bowyer-Watson
// algorithm (Bowyer 1981, "Computing Dirichlet tessellations"; Watson 1981,
// "Computing the n-dimensional Delaunay tessellation"): points are inserted
// one at a time into a triangulation of a large enclosing triangle; the
// triangles whose circumcircle contains the new point are removed and the
// cavity is re-triangulated from the point. O(n^2) here (a linear scan for the
// cavity), which is plenty for the few dozen camera nodes of a graph world.
// Used for the triangulated graphs of Meger et al. 2008, Sec. V-B, Fig. 5(b).
#ifndef SIGHTLINE_EXPLORATION_GRAPH_DELAUNAY_H_
#define SIGHTLINE_EXPLORATION_GRAPH_DELAUNAY_H_

#include <Eigen/Core>
#include <array>
#include <utility>
#include <vector>

namespace sightline::exploration {

// Triangles as indices into 'points', counter-clockwise. Coincident points
// are triangulated as one (the later copy is left out); for fewer than three
// points, or all of them on one line, there are no triangles.
std::vector<std::array<int, 3>> DelaunayTriangles(const std::vector<Eigen::Vector2d>& points);

// The undirected edges (i < j, sorted) of the triangulation. Without
// triangles (collinear points, fewer than three), the points are joined in
// their order along the line, so the edge set is connected whenever the
// points are distinct.
std::vector<std::pair<int, int>> DelaunayEdges(const std::vector<Eigen::Vector2d>& points);

// True when 'p' lies strictly inside the circumcircle of the triangle
// (a, b, c), given counter-clockwise (the incircle determinant of Guibas &
// Stolfi 1985, relative to p).
bool InCircumcircle(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const Eigen::Vector2d& c,
                    const Eigen::Vector2d& p);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_GRAPH_DELAUNAY_H_
