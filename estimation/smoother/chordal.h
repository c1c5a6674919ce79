// Chordal initialization of a pose graph (Carlone, Tron, Daniilidis &
// Dellaert, "Initialization Techniques for 3D SLAM: a Survey on Rotation
// Estimation and its Use in Pose Graph Optimization", ICRA 2015, Sec. IV-A and
// the two-stage scheme of Sec. V): rotations first, then translations.
//
// 1. Relax SO(d) to all d x d matrices and solve the linear least squares
//      min sum_e kappa_e ||R_j - R_i R_ij||_F^2,   R_anchor = I.
//    Row k of R_j - R_i R_ij is (x_j^k - R_ij^T x_i^k)^T with x_v^k the k-th
//    row of R_v, so the d rows decouple: one sparse (d(n-1))^2 system with d
//    right-hand sides. Each estimate is projected back onto SO(d) by SVD.
// 2. With the rotations fixed, solve the linear least squares
//      min sum_e tau_e ||t_j - t_i - R_i t_ij||^2,   t_anchor = 0
//    (a weighted graph Laplacian, d right-hand sides).
// The weights are SE-Sync's (factors.h: SeSyncWeights), so the initial
// guess is the one SE-Sync and the PDL-GN baseline of Rosen et al. 2019 use.
#ifndef SIGHTLINE_ESTIMATION_SMOOTHER_CHORDAL_H_
#define SIGHTLINE_ESTIMATION_SMOOTHER_CHORDAL_H_

#include <Eigen/Core>
#include <vector>

namespace sightline::smoother {

template <int D>
struct ChordalEdge {
  int i = 0, j = 0;  // vertex indices in [0, n)
  Eigen::Matrix<double, D, D> rotation = Eigen::Matrix<double, D, D>::Identity();  // R_ij
  Eigen::Matrix<double, D, 1> translation = Eigen::Matrix<double, D, 1>::Zero();   // t_ij
  double kappa = 1.0;
  double tau = 1.0;
};

template <int D>
struct ChordalPose {
  Eigen::Matrix<double, D, D> rotation = Eigen::Matrix<double, D, D>::Identity();
  Eigen::Matrix<double, D, 1> translation = Eigen::Matrix<double, D, 1>::Zero();
};

// Nearest rotation (Frobenius norm) to 'm': U diag(1, .., det(U V^T)) V^T.
template <int D>
Eigen::Matrix<double, D, D> ProjectToRotation(const Eigen::Matrix<double, D, D>& m);

// Poses of vertices 0..n-1 with vertex 'anchor' at the identity. The graph
// must be connected (the caller checks, to name the offending vertex);
// returns false if a linear system could not be factored.
template <int D>
bool ChordalInitialization(int n, const std::vector<ChordalEdge<D>>& edges, int anchor,
                           std::vector<ChordalPose<D>>* poses);

}  // namespace sightline::smoother

#endif  // SIGHTLINE_ESTIMATION_SMOOTHER_CHORDAL_H_
