#include "estimation/smoother/chordal.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace sightline::smoother {

namespace {

using Triplets = std::vector<Eigen::Triplet<double>>;

template <int D>
void AddBlock(int row, int col, const Eigen::Matrix<double, D, D>& m, Triplets* t) {
  for (int r = 0; r < D; ++r) {
    for (int c = 0; c < D; ++c) {
      if (m(r, c) != 0.0) t->emplace_back(row + r, col + c, m(r, c));
    }
  }
}

// Solves H X = B for symmetric positive definite H given by triplets.
bool SolveSpd(int n, const Triplets& triplets, const Eigen::MatrixXd& b, Eigen::MatrixXd* x) {
  Eigen::SparseMatrix<double> h(n, n);
  h.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(h);
  if (solver.info() != Eigen::Success) return false;
  *x = solver.solve(b);
  return solver.info() == Eigen::Success && x->allFinite();
}

}  // namespace

template <int D>
Eigen::Matrix<double, D, D> ProjectToRotation(const Eigen::Matrix<double, D, D>& m) {
  Eigen::JacobiSVD<Eigen::Matrix<double, D, D>> svd(m, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix<double, D, 1> s = Eigen::Matrix<double, D, 1>::Ones();
  s[D - 1] = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * s.asDiagonal() * svd.matrixV().transpose();
}

template <int D>
bool ChordalInitialization(int n, const std::vector<ChordalEdge<D>>& edges, int anchor,
                           std::vector<ChordalPose<D>>* poses) {
  using MatD = Eigen::Matrix<double, D, D>;
  poses->assign(n, ChordalPose<D>());
  if (n <= 1) return true;
  // Unknowns: every vertex but the anchor.
  std::vector<int> slot(n, -1);
  int m = 0;
  for (int v = 0; v < n; ++v) {
    if (v != anchor) slot[v] = m++;
  }

  // Stage 1: relaxed rotations. Residual of edge (i, j), right-hand side k:
  // x_j^k - A x_i^k with A = R_ij^T; x_anchor^k = e_k (R_anchor = I).
  Triplets h;
  h.reserve(edges.size() * 4 * D * D);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(D * m, D);
  for (const ChordalEdge<D>& e : edges) {
    const MatD a = e.rotation.transpose();
    const double w = e.kappa;
    const int si = slot[e.i], sj = slot[e.j];
    if (si >= 0) AddBlock<D>(D * si, D * si, w * MatD::Identity(), &h);  // A^T A = I
    if (sj >= 0) AddBlock<D>(D * sj, D * sj, w * MatD::Identity(), &h);
    if (si >= 0 && sj >= 0) {
      AddBlock<D>(D * si, D * sj, -w * a.transpose(), &h);
      AddBlock<D>(D * sj, D * si, -w * a, &h);
    } else if (si < 0 && sj >= 0) {
      b.block<D, D>(D * sj, 0) += w * a;  // A x_anchor for the D columns e_k
    } else if (sj < 0 && si >= 0) {
      b.block<D, D>(D * si, 0) += w * a.transpose();
    }
  }
  Eigen::MatrixXd x;
  if (!SolveSpd(D * m, h, b, &x)) return false;
  for (int v = 0; v < n; ++v) {
    if (slot[v] < 0) continue;
    // Column k of the block is x_v^k, the k-th row of R_v.
    const MatD rows = x.block<D, D>(D * slot[v], 0).transpose();
    (*poses)[v].rotation = ProjectToRotation<D>(rows);
  }

  // Stage 2: translations given the rotations; t_anchor = 0.
  h.clear();
  Eigen::MatrixXd bt = Eigen::MatrixXd::Zero(m, D);
  for (const ChordalEdge<D>& e : edges) {
    const Eigen::Matrix<double, 1, D> g = ((*poses)[e.i].rotation * e.translation).transpose();
    const double w = e.tau;
    const int si = slot[e.i], sj = slot[e.j];
    if (si >= 0) {
      h.emplace_back(si, si, w);
      bt.row(si) -= w * g;
    }
    if (sj >= 0) {
      h.emplace_back(sj, sj, w);
      bt.row(sj) += w * g;
    }
    if (si >= 0 && sj >= 0) {
      h.emplace_back(si, sj, -w);
      h.emplace_back(sj, si, -w);
    }
  }
  if (!SolveSpd(m, h, bt, &x)) return false;
  for (int v = 0; v < n; ++v) {
    if (slot[v] >= 0) (*poses)[v].translation = x.row(slot[v]).transpose();
  }
  return true;
}

template Eigen::Matrix<double, 2, 2> ProjectToRotation<2>(const Eigen::Matrix<double, 2, 2>&);
template Eigen::Matrix<double, 3, 3> ProjectToRotation<3>(const Eigen::Matrix<double, 3, 3>&);
template bool ChordalInitialization<2>(int, const std::vector<ChordalEdge<2>>&, int,
                                       std::vector<ChordalPose<2>>*);
template bool ChordalInitialization<3>(int, const std::vector<ChordalEdge<3>>&, int,
                                       std::vector<ChordalPose<3>>*);

}  // namespace sightline::smoother
