// g2o benchmark mode of the smoother: initialise and optimise a g2o pose
// graph (2D or 3D) under one of two objectives (factors.h):
//   kMahalanobis: sum e^T Omega e, g2o's error convention;
//   kSeSync:      SE-Sync's sum kappa ||R_j - R_i R_ij||_F^2 + tau ||t_j - t_i - R_i t_ij||^2,
//                 whose global optimum SE-Sync certifies (Rosen et al. 2019).
// Costs are full sums of squares (no 1/2), comparable with SE-Sync's f* and
// with g2o's chi2.
#ifndef SIGHTLINE_ESTIMATION_SMOOTHER_G2O_MODE_H_
#define SIGHTLINE_ESTIMATION_SMOOTHER_G2O_MODE_H_

#include <string>
#include <vector>

#include "estimation/smoother/pose_graph.h"
#include "frontends/io/g2o.h"

namespace sightline::smoother {

enum class G2oInit {
  kFile,      // the file's VERTEX values (identity for vertices only edges name)
  kOdometry,  // compose edge measurements along a breadth-first spanning tree
  kChordal,   // chordal relaxation, rotations then translations (chordal.h)
};
enum class G2oCost { kMahalanobis, kSeSync };

const char* G2oInitName(G2oInit init);
const char* G2oCostName(G2oCost cost);
// "file"/"odometry"/"chordal", "mahalanobis"/"sesync"; false if unknown.
bool ParseG2oInit(const std::string& name, G2oInit* init);
bool ParseG2oCost(const std::string& name, G2oCost* cost);

struct G2oSolveOptions {
  G2oInit init = G2oInit::kChordal;
  G2oCost cost = G2oCost::kMahalanobis;
  RobustLoss loss;  // on every edge
  SmootherOptions solver;
};

struct G2oSolveResult {
  SmootherSummary summary;
  double init_time_s = 0.0;
  // The gauge: FIX vertices if the file has any, else the lowest id. The
  // initialisations keep the anchor at its file pose.
  std::vector<int> fixed_ids;
};

// Replaces the vertices of 'graph' by the initial guess 'init'. Throws
// InputError naming 'source' when the graph is not connected (a pose graph
// with two components has no unique solution) or a linear system fails.
void InitializeG2oGraph(io::G2oGraph* graph, G2oInit init, const std::string& source);

// Initialises, optimises and writes the optimised poses into 'graph'.
G2oSolveResult SolveG2oGraph(io::G2oGraph* graph, const G2oSolveOptions& options,
                             const std::string& source);

// The objective at the graph's current vertices (full sum of squares).
double EvaluateG2oCost(const io::G2oGraph& graph, G2oCost cost);

}  // namespace sightline::smoother

#endif  // SIGHTLINE_ESTIMATION_SMOOTHER_G2O_MODE_H_
