// g2o pose-graph files (the format of g2o, SE-Sync and the Carlone/Kümmerle
// benchmark collections):
//   VERTEX_SE2 id x y theta
//   EDGE_SE2 i j dx dy dtheta  I11 I12 I13 I22 I23 I33          (upper triangle of Omega)
//   VERTEX_SE3:QUAT id x y z qx qy qz qw
//   EDGE_SE3:QUAT i j x y z qx qy qz qw  I11 I12 .. I16 I22 .. I66 (21 values, upper triangle)
//   FIX id [id ...]
// The measurement of edge i->j is T_i^-1 T_j. Information matrices must be
// symmetric positive definite.
#ifndef SIGHTLINE_FRONTENDS_IO_G2O_H_
#define SIGHTLINE_FRONTENDS_IO_G2O_H_

#include <Eigen/Core>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "estimation/geometry/pose3.h"

namespace sightline::io {

struct G2oEdge2 {
  int from = 0, to = 0;
  Pose2 measurement;
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  // order x, y, theta
  int line = 0;                                               // source line, for messages
};

struct G2oEdge3 {
  int from = 0, to = 0;
  Pose3 measurement = Pose3::Identity();
  // Order x y z then rotation (g2o: the vector part of the unit quaternion).
  Eigen::Matrix<double, 6, 6> information = Eigen::Matrix<double, 6, 6>::Identity();
  int line = 0;
};

struct G2oGraph {
  int dimension = 0;  // 2 or 3 (0 for an empty graph)
  std::map<int, Pose2> vertices2;
  std::map<int, Pose3> vertices3;
  std::vector<G2oEdge2> edges2;
  std::vector<G2oEdge3> edges3;
  std::set<int> fixed;

  size_t num_vertices() const { return dimension == 3 ? vertices3.size() : vertices2.size(); }
  size_t num_edges() const { return dimension == 3 ? edges3.size() : edges2.size(); }
};

struct G2oReadOptions {
  // Edges may reference vertices the file does not list (edge-only files);
  // those vertices are then created at the identity and reported.
  bool allow_missing_vertices = true;
};

struct G2oReadReport {
  int created_vertices = 0;  // ids only seen in edges
  std::map<std::string, int> skipped_types;
};

// Throws InputError (file:line: problem) on malformed lines, NaN/inf, a
// non-positive-definite or asymmetric information matrix, a duplicate vertex
// id, a self-loop edge, a dangling edge (when allow_missing_vertices is
// false), a FIX of an unknown vertex, mixing 2D and 3D records, or an empty file.
G2oGraph ReadG2o(const std::string& path, const G2oReadOptions& options = {},
                 G2oReadReport* report = nullptr);
// Round trip exact (doubles printed shortest-exact).
void WriteG2o(const G2oGraph& graph, const std::string& path);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_G2O_H_
