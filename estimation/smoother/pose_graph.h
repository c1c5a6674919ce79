// PoseGraphSmoother: a Ceres problem builder over SE(2) robot poses, SE(3)
// poses (cameras, the target-on-robot mount, or the nodes of a 3D graph) and
// the factors of factors.h: relative poses (odometry, scan matching, loop
// closures), priors, and target-corner reprojections. Solved with a sparse
// Cholesky (SuiteSparse CHOLMOD) trust-region method.
//
// Usage:
//   PoseGraphSmoother s;
//   s.AddPose2(0, Pose2());  s.AddPose2(1, guess);
//   s.AddRelativePose2(0, 1, odometry, information);
//   s.SetConstant(0);                       // the gauge, explicitly
//   SmootherSummary summary = s.Solve(SmootherOptions());
//   Pose2 p = s.pose2(1);
// Ids are one namespace for SE(2) and SE(3) blocks. Referencing an unknown id,
// adding an id twice or mixing block kinds throws InputError (the caller
// names the file and line the id came from).
#ifndef SIGHTLINE_ESTIMATION_SMOOTHER_POSE_GRAPH_H_
#define SIGHTLINE_ESTIMATION_SMOOTHER_POSE_GRAPH_H_

#include <ceres/problem.h>

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"
#include "estimation/smoother/factors.h"

namespace sightline::smoother {

// Robust loss on one factor: rho(s) with s the squared residual norm
// (Ceres' HuberLoss / CauchyLoss with parameter 'scale', in residual units).
struct RobustLoss {
  enum class Type { kNone, kHuber, kCauchy };
  Type type = Type::kNone;
  double scale = 1.0;
};

struct SmootherOptions {
  enum class TrustRegion { kLevenbergMarquardt, kDogleg };
  // Powell's dogleg with a Gauss-Newton model converges in fewer linear
  // solves than LM on well-initialised pose graphs (the PDL-GN baseline of
  // Rosen et al. 2019).
  TrustRegion trust_region = TrustRegion::kDogleg;
  int max_iterations = 100;
  int num_threads = 1;
  // Stop when the relative cost decrease of a step is below this (Ceres'
  // function_tolerance); 1e-6 is the stopping rule of the SE-Sync and PDL-GN
  // runs of Rosen et al. 2019, Sec. 6.
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-12;
  double parameter_tolerance = 1e-10;
  // If no block is constant and no prior anchors the graph, the first SE(2)
  // (else SE(3)) pose is held constant; the Summary names it. If false, an
  // unanchored graph is solved as it is (its gauge freedom then makes the
  // normal equations singular).
  bool fix_gauge_if_free = true;
  // Ceres' non-monotonic trust region (accepts steps that raise the cost a
  // little): on a long, curved valley of the cost, such as a dead-reckoned
  // chain whose heading only the cameras pin down, where monotonic
  // Levenberg-Marquardt crawls with many small steps.
  bool use_nonmonotonic_steps = false;
  bool verbose = false;  // Ceres' per-iteration log on stdout

  // Returns false and says why in 'error' when an option is out of range.
  bool IsValid(std::string* error) const;
};

struct SmootherSummary {
  // Full sums of squared (robustified) residuals, without Ceres' factor 1/2.
  double initial_cost = 0.0;
  double final_cost = 0.0;
  int iterations = 0;         // trust-region iterations (successful + unsuccessful)
  double solve_time_s = 0.0;  // wall time of ceres::Solve (problem construction excluded)
  std::string termination;    // "CONVERGENCE", "NO_CONVERGENCE", "FAILURE", ...
  std::string message;        // Ceres' explanation
  std::string full_report;    // ceres::Solver::Summary::FullReport()
  bool usable = false;        // the solution can be used (converged or ran out of iterations)
  int gauge_fixed_id = -1;    // the id fix_gauge_if_free held constant, or -1
  int num_residual_blocks = 0;
  int num_parameters = 0;  // tangent-space dimension of the free blocks
};

class PoseGraphSmoother {
 public:
  PoseGraphSmoother();
  ~PoseGraphSmoother();
  PoseGraphSmoother(const PoseGraphSmoother&) = delete;
  PoseGraphSmoother& operator=(const PoseGraphSmoother&) = delete;

  void AddPose2(int id, const Pose2& initial);
  void AddPose3(int id, const Pose3& initial);
  bool HasPose(int id) const { return blocks_.count(id) != 0; }
  // Holds a pose fixed (the gauge, a surveyed camera, a known target mount).
  void SetConstant(int id);

  // Mahalanobis relative-pose edge in g2o's convention (factors.h); odometry,
  // scan-match and loop-closure constraints of the RBPF are of this kind.
  void AddRelativePose2(int from, int to, const Pose2& measurement,
                        const Eigen::Matrix3d& information, const RobustLoss& loss = {});
  void AddRelativePose3(int from, int to, const Pose3& measurement,
                        const Eigen::Matrix<double, 6, 6>& information,
                        const RobustLoss& loss = {});
  // SE-Sync's chordal edge cost (factors.h).
  void AddSeSyncRelativePose2(int from, int to, const Pose2& measurement,
                              const SeSyncWeights& weights, const RobustLoss& loss = {});
  void AddSeSyncRelativePose3(int from, int to, const Pose3& measurement,
                              const SeSyncWeights& weights, const RobustLoss& loss = {});
  void AddPose2Prior(int id, const Pose2& prior, const Eigen::Matrix3d& information,
                     const RobustLoss& loss = {});
  void AddPose3Prior(int id, const Pose3& prior, const Eigen::Matrix<double, 6, 6>& information,
                     const RobustLoss& loss = {});
  // One target corner 'p_target' seen at pixel 'uv' by camera 'camera_id'
  // (SE3, T_map_camera) while the robot was at 'robot_pose_id' (SE2) carrying
  // the target at 'target_id' (SE3, T_robot_target).
  void AddCornerObservation(int robot_pose_id, int camera_id, int target_id,
                            const CameraIntrinsics& intrinsics, const Eigen::Vector3d& p_target,
                            const Eigen::Vector2d& uv, double sigma_px,
                            const RobustLoss& loss = {});

  SmootherSummary Solve(const SmootherOptions& options);

  // Sum of squared residuals (no 1/2) at the current values.
  double Cost() const;

  Pose2 pose2(int id) const;
  Pose3 pose3(int id) const;
  std::vector<int> ids() const;

  // Marginal covariances of the listed poses in their tangent spaces
  // (manifolds.h): [x, y, yaw] for SE(2); for SE(3) [dt, dw] with the
  // rotation R = Exp(dw) R^, dw a world-frame rotation vector (the Ceres
  // tangent scaled by 2, see manifolds.h),
  // by ceres::Covariance (SuiteSparse QR, so rank deficiency is detected).
  // Returns false and says why in 'error' (e.g. an unanchored graph).
  bool ComputeCovariances(const std::vector<int>& ids, std::map<int, Eigen::MatrixXd>* covariances,
                          std::string* error);

  ceres::Problem& problem() { return *problem_; }

 private:
  struct Block {
    bool is_se3 = false;
    std::array<double, 7> x{};
  };
  double* Se2Block(int id, const char* what);
  double* Se3Block(int id, const char* what);
  Block& AddBlock(int id, bool is_se3);

  std::unique_ptr<ceres::Problem> problem_;
  std::map<int, Block> blocks_;  // node-based: block addresses stay valid
  bool has_prior_ = false;
};

}  // namespace sightline::smoother

#endif  // SIGHTLINE_ESTIMATION_SMOOTHER_POSE_GRAPH_H_
