// The camera-network EKF of Meger, Rekleitis & Dudek 2008 (Sec. III; Rekleitis,
// Meger & Dudek 2006): one extended Kalman filter over the robot's planar
// pose and the 6-DoF pose of every camera that has seen the robot's target.
//
// State and perturbations. The filter's covariance (covariance()) is over
// invariant (left, map-frame) errors: every state is moved by a rigid motion
// of the map, truth = G(xi) * estimate, G(xi): p -> Exp(theta) (p - c) + c +
// rho, turning about a centre c that follows the robot (Recentre in the .cc;
// below, positions are relative to c),
//   robot   xi = (rho_x, rho_y, phi): yaw = yaw_hat + phi,
//           (x, y) = R(phi) (x_hat, y_hat) + rho
//   camera  xi = (rho, theta) in R^6: R = Exp(theta) R_hat,
//           t = Exp(theta) t_hat + rho
// laid out as [robot (3) | camera 1 (6) | camera 2 (6) | ...] in the order the
// cameras were first seen. (The accessors robot_covariance() and
// camera_covariance() convert to the conventional perturbations: robot
// additive (dx, dy, dyaw); camera t = t_hat + dp, R = R_hat Exp(dtheta), the
// right perturbation of corner_model.h and cameras.yaml.)
//
// Why invariant errors (the invariant EKF of Barrau & Bonnabel 2017, applied
// to SLAM in Barrau & Bonnabel 2015, "An EKF-SLAM algorithm with consistency
// properties"): the detections are blind to moving the robot and every camera
// by one rigid motion of the map (an unobservable direction the start prior
// only weakly pins), and in these coordinates that direction is the same
// constant vector (xi_robot = xi_camera) whatever the estimate, so the
// Jacobians of every update annihilate it exactly. With additive errors it
// depends on the estimate, each update relinearizes somewhere slightly
// different, and the filter gains spurious heading information (Huang,
// Mourikis & Roumeliotis 2008): measured on the hospital world (heading sigma
// ~0.1 rad when the first camera is met, 0.5 px corners) robot NEES 45 and
// camera NEES 100 per dof over 30 runs. First-estimates Jacobians (Huang et
// al.) fixed the robot NEES but not the cameras': with a 0.1 rad common
// heading error, additive errors of two cameras 8 m apart are curved by
// 0.1^2 / 2 * 8 m = 4 cm against centimetre relative precision; invariant
// errors are exactly common, without curvature.
//
// Prediction: every odometry increment through the odometry motion model of
// the simulator (Probabilistic Robotics Sec. 5.4, estimation/rbpf/motion_model.h).
// With invariant errors the noise-free propagation leaves the error
// unchanged (F = I); the increment's noise enters as Q mapped into map-frame
// invariant coordinates.
//
// Update: the tag corners' pixels themselves, z = pi(T_map_camera^-1 *
// T_map_robot * p_robot_corner) + n, n ~ N(0, sigma^2 I). Corners rather than
// the tag pose estimated from them because this is the exact noise model of
// the detector (the simulator adds iid Gaussian pixel noise per corner; an
// AprilTag detector's corner error is close to that), it needs no second
// linearization through a PnP solve and its covariance, a single tag seen
// nearly head-on (whose pose is ambiguous and badly non-Gaussian) still
// contributes what it does determine, and the tags seen at one time stack into
// one measurement. Iterated EKF (Bell & Cathey 1993) updates relinearize
// around the posterior mean, which matters while a new camera's pose is still
// uncertain by decimetres; the covariance is updated in Joseph form (Bucy &
// Joseph 1968) so it stays symmetric positive definite. A chi-square gate on
// the innovation (Bar-Shalom et al. 2001, Sec. 5.4) rejects outliers and
// counts them.
//
// A camera enters the state at its first detection: its pose in the robot
// frame from a PnP solve of that detection (pose_solver.h), composed with the
// robot pose, T_map_camera = T_map_robot * T_robot_camera, with covariance
// G_r P_rr G_r^T + G_m Sigma_pnp G_m^T and cross-covariance G_r P_r* (the
// Jacobians of the composition; Smith, Self & Cheeseman 1990).
#ifndef SIGHTLINE_ESTIMATION_CAMNET_CAMERA_NETWORK_EKF_H_
#define SIGHTLINE_ESTIMATION_CAMNET_CAMERA_NETWORK_EKF_H_

#include <Eigen/Core>
#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "estimation/belief/belief.h"
#include "estimation/camnet/corner_model.h"
#include "estimation/camnet/pose_solver.h"
#include "estimation/geometry/occupancy_map.h"
#include "frontends/sensors/robot_model.h"

namespace sightline::camnet {

struct CameraNetworkEkfOptions {
  // Measurement noise: standard deviation of each corner coordinate.
  double pixel_noise_stddev_px = 0.5;
  // Odometry noise per increment (robot_model.h OdometryNoise).
  OdometryNoise odometry_noise;
  // Floor of each of the three increment variances (rad^2 / m^2), so that a
  // standing robot keeps a proper density.
  double min_increment_variance = 1e-12;
  // The prior of the start pose, which defines the map frame.
  double initial_robot_stddev_m = 1e-3;
  double initial_robot_stddev_rad = 1e-3;
  // Innovation gate: a detection whose squared Mahalanobis innovation exceeds
  // the chi-square quantile of this probability is rejected. 1 = no gate.
  double gate_probability = 0.9999;
  // Iterated-EKF relinearizations per update (1 = the plain EKF update).
  int max_iterations = 8;
  double iteration_tolerance = 1e-10;
  // Corners may lie this far outside the image (pixel noise near the border).
  double corner_outside_tolerance_px = 3.0;
  // CornersDegenerate's minimum spread.
  double min_corner_spread_px = 1.0;
  PoseSolverOptions pose_solver;
  // A camera is added only when its PnP solution is unambiguous: the next
  // distinct local minimum must cost at least this many times more (see
  // PoseSolution::ambiguity_ratio); earlier detections are deferred. Poses
  // with the camera below the floor (z < 0 in the robot frame) are never
  // admissible: that is where the mirror solution of a tag seen from above lies.
  double min_ambiguity_ratio = 5.0;
  // ... and only when that solution is well determined: the largest standard
  // deviation of its position (m) and rotation (rad) in the robot frame below
  // these. A single small tag seen head-on leaves its tilt (and so the camera's
  // place on a sphere around it) almost free, a posterior no linearization
  // represents; a view of two faces of the target pins it down.
  // The PnP covariance of one noisy view is itself noisy: picking the first
  // single-tag view that happens to look precise biases the initialization
  // (measured: NEES far above its bounds), so by default a camera is added
  // only from a view of at least this many tags.
  int min_tags_for_initialization = 2;
  // Delayed initialization from several views (cameras that only ever see one
  // tag at a time): while a camera waits, the robot pose of each of its views
  // (at least 'view_spacing_m' / 'view_spacing_rad' apart, at most
  // 'max_initialization_views', the oldest dropped) is cloned into the state
  // (stochastic cloning, Roumeliotis & Burdick 2002), so the views stay
  // correctly correlated with the robot. From 'min_initialization_views' on,
  // a joint PnP over all views (robot poses at the clones' means) initializes
  // the camera, with covariance and cross-covariance from the implicit
  // function theorem at the solution, dc = -M^-1 sum_k H_ck^T H_rk dr_k +
  // M^-1 sum_k H_ck^T dz_k, M = sum_k H_ck^T H_ck; then the clones are
  // marginalized out (their rows and columns dropped).
  // 8: with 4 views 0.2 m apart a camera far down a corridor that sees one
  // tag was added with a biased pose and, behind an accurate trajectory,
  // every later detection was gated (measured on the demo drive: cam10, 192
  // of its 214 detections).
  int min_initialization_views = 8;
  int max_initialization_views = 12;
  double view_spacing_m = 0.2;
  double view_spacing_rad = 0.1;
  double max_initial_position_stddev_m = 0.3;
  double max_initial_rotation_stddev_rad = 0.1;

  // Predicted observations along planned paths (IntegratePredictedObservations):
  // the path is cut into odometry steps of at most this length / turn (the
  // noise model is per increment: the simulator's control step at 0.5 m/s,
  // 1 rad/s and 0.1 s), and each camera that would see the target predicts a
  // detection every 'predicted_detection_spacing_m' of travel.
  double predicted_step_m = 0.05;
  double predicted_step_rad = 0.1;
  double predicted_detection_spacing_m = 0.05;
  // The predicted detections are fused in batches: one update every
  // predicted_update_spacing_m with the pixel variance divided by the number
  // of detections it stands for (for a linear Gaussian model, k updates with
  // variance s^2 carry the information of one with s^2 / k), 2x cheaper than
  // one update per detection at the defaults (a few percent more gain than
  // single updates, which see fresh odometry noise between detections; 14%
  // at 0.2 m: camnet_test BeliefPredictsGainOnlyWherePathsCrossACameraView).
  double predicted_update_spacing_m = 0.1;
  // Predicted detections may be required to lie inside every visibility
  // limit by these margins (range, view angle, image border; tag size times
  // the factor). The prediction places the cameras at their estimates and
  // the robot on the plan, both off by decimetres, so near a limit a
  // detection is a coin toss that a planner learns to exploit (the values
  // exploration uses: exploration/explorer/explorer.h). Off by default:
  // the filter's own model, as Meger's graph trials use it.
  double predicted_range_margin_m = 0.0;
  double predicted_view_angle_margin_rad = 0.0;
  double predicted_image_margin_px = 0.0;
  double predicted_tag_size_factor = 1.0;
  // Predicted detections may count with the probability that the real
  // filter accepts the camera's detections (its record of updates and gate
  // rejections, Laplace's rule: (updates + 1) / (updates + gated + 2), so a
  // new camera's predictions count 2/3 at first), as the expected
  // information of a detection that is fused or gated. Exploration turns it on: in the hospital
  // (infogain, seed 1) 64 % of the real detections were gated and camera
  // revisits brought a quarter of the information predicted for them.
  bool predicted_acceptance_from_gate_record = false;
  // When another estimator fixes the robot's pose online (UpdateRobotPose
  // after every RBPF update, exploration's default), predictions along a
  // path apply the same kind of fix every predicted_fix_spacing_m of travel
  // (zero innovation: the plan is the mean) with standard deviations
  // predicted_fix_stddev_m / _rad; otherwise the predicted robot covariance
  // would grow like dead reckoning, which the real filter never does.
  // 0: no fixes (the filter's own model).
  double predicted_fix_spacing_m = 0.0;
  double predicted_fix_stddev_m = 0.05;
  double predicted_fix_stddev_rad = 1.0 * M_PI / 180.0;
  double max_view_angle_rad = 75.0 * M_PI / 180.0;
  double min_tag_size_px = 12.0;

  // What Entropy() (the Belief interface) measures: the joint entropy of
  // robot and cameras, or that of the camera map alone. Exploration uses the
  // camera map: the RBPF's trajectory entropy already carries the robot's
  // pose uncertainty (Stachniss et al. 2005, Eq. 11), so adding the EKF's
  // robot block would count it twice.
  enum class BeliefEntropy { kJoint, kCameraMap };
  BeliefEntropy belief_entropy = BeliefEntropy::kJoint;

  bool IsValid(std::string* why) const;
};

// A camera the filter may add: its id and (known) intrinsics.
struct NetworkCamera {
  std::string id;
  CameraIntrinsics intrinsics;
  double max_detection_range_m = 8.0;
};

// One tag of the target seen by a camera: corners in AprilTag order.
struct TagObservation {
  int tag_id = -1;
  std::array<Eigen::Vector2d, 4> corners_px;
};

enum class DetectionOutcome {
  kUpdated,                 // used in an update
  kInitialized,             // added the camera to the state
  kGated,                   // innovation outside the chi-square gate
  kUnknownCamera,           // no such camera in the network
  kUnknownTag,              // no such tag on the target
  kCornerOutsideImage,      // a corner outside the image (or not finite)
  kDegenerateCorners,       // coincident or collinear corners
  kInitializationFailed,    // the PnP solve found no pose
  kInitializationDeferred,  // the first view of a camera is ambiguous: wait for a better one
};
const char* OutcomeName(DetectionOutcome outcome);

struct TagRejection {
  size_t tag_index = 0;  // into the 'tags' passed to Update
  DetectionOutcome reason = DetectionOutcome::kUnknownTag;
  std::string message;
};

struct UpdateReport {
  // kUpdated / kInitialized when the tags that passed the checks were used;
  // otherwise why nothing was used.
  DetectionOutcome outcome = DetectionOutcome::kUpdated;
  std::vector<TagRejection> rejected_tags;  // tags dropped before the update
  int tags_used = 0;
  double innovation_mahalanobis_sq = 0.0;  // at the prior mean
  int innovation_dof = 0;
  int iterations = 0;
  std::string message;
};

// Size of a Gaussian's uncertainty: trace, log-determinant and differential
// entropy H = 1/2 ln((2 pi e)^n det P) in nats (Cover & Thomas 2006, Thm.
// 8.4.1); Meger et al. 2008 Sec. II use trace and determinant.
struct Uncertainty {
  int dim = 0;
  double trace = 0.0;
  double log_det = 0.0;
  double entropy_nats = 0.0;
};
Uncertainty GaussianUncertainty(const Eigen::MatrixXd& covariance);

class CameraNetworkEkf : public Belief {
 public:
  // 'initial_pose_map_robot' defines the map frame (for a run log: the first
  // odometry pose). Throws InputError for invalid options or cameras.
  CameraNetworkEkf(const CameraNetworkEkfOptions& options, const TargetModel& target,
                   const std::vector<NetworkCamera>& cameras, const Pose2& initial_pose_map_robot);

  // Walls that occlude predicted detections (optional; shared, immutable).
  void SetOcclusionMap(std::shared_ptr<const OccupancyMap> map);

  // One odometry increment: the robot moved while odometry went from
  // 'odom_from' to 'odom_to'.
  void Predict(const Pose2& odom_from, const Pose2& odom_to);
  // An absolute fix of the robot's pose from another estimator (the RBPF's
  // pose with its particle spread, for one): z = truth + n, n ~ N(0, R)
  // over the additive (dx, dy, dyaw). A linear Kalman update of the whole
  // state (the cameras move with their correlation to the robot); no gate:
  // the other estimator is the authority on the robot's pose. Throws
  // InputError for a non-finite z or an R that is not symmetric positive
  // definite.
  void UpdateRobotPose(const Pose2& z, const Eigen::Matrix3d& r_additive);
  // The tags one camera saw at one time (the current time of the filter).
  UpdateReport Update(const std::string& camera_id, const std::vector<TagObservation>& tags);

  const Pose2& pose_map_robot() const { return robot_; }
  // Over the additive (dx, dy, dyaw).
  Eigen::Matrix3d robot_covariance() const;
  // Over the invariant errors (top of this file).
  const Eigen::MatrixXd& covariance() const { return covariance_; }
  // Robot, cameras and the robot-pose clones of cameras waiting to be added.
  int state_dim() const { return static_cast<int>(covariance_.rows()); }

  const std::vector<NetworkCamera>& network() const { return config_->cameras; }
  bool IsMapped(const std::string& camera_id) const;
  // Ids of the cameras in the state, in the order they were added.
  std::vector<std::string> MappedCameraIds() const;
  // For a mapped camera (asserted). The covariance is over the right
  // perturbation (dp, dtheta) of corner_model.h, as cameras.yaml stores it.
  Pose3 camera_pose(const std::string& camera_id) const;
  Matrix6d camera_covariance(const std::string& camera_id) const;
  // Detection groups used for a camera (its initialization included).
  int num_detections(const std::string& camera_id) const;

  Uncertainty RobotUncertainty() const;
  Uncertainty CameraMapUncertainty() const;

  // Normalized estimation error squared e^T P^-1 e (Bar-Shalom et al. 2001,
  // Eq. 5.4.2-1) against ground truth, with e the filter's own (invariant)
  // error, log of truth * estimate^-1.
  double RobotNees(const Pose2& truth_map_robot) const;
  double CameraNees(const std::string& camera_id, const Pose3& truth_map_camera) const;
  // Joint NEES of every mapped camera found in 'truth' (and its dof).
  double CameraMapNees(const std::map<std::string, Pose3>& truth, int* dof) const;
  // The same with the conventional errors and covariances (robot additive,
  // camera right perturbation): equal to first order; they differ by the
  // curvature of those coordinates (see the top of this file).
  double RobotNeesAdditive(const Pose2& truth_map_robot) const;
  double CameraNeesRight(const std::string& camera_id, const Pose3& truth_map_camera) const;

  int num_updates() const { return num_updates_; }
  int num_gated() const { return num_gated_; }

  // Belief: the joint entropy of robot and cameras, or of the camera map
  // alone (options().belief_entropy), nats; 0 for an empty camera map.
  std::string Name() const override { return "camera_network_ekf"; }
  double Entropy() const override;
  std::unique_ptr<Belief> Clone() const override;
  // Follows 'path' with odometry prediction and, at each camera in the state
  // whose view (range, facing, image, and walls when an occlusion map is
  // set) the path crosses, covariance-only updates with the predicted
  // Jacobians at the current mean. The robot mean follows the path. Cameras
  // not yet in the state predict nothing (there is no pose to predict from).
  // 'rng' is not needed: the prediction is deterministic.
  void IntegratePredictedObservations(const PlannedPath& path, Rng& rng) override;

 private:
  struct Config {
    CameraNetworkEkfOptions options;
    TargetModel target;
    std::vector<NetworkCamera> cameras;
    std::map<std::string, int> camera_index;
    std::map<int, std::array<Eigen::Vector3d, 4>> corners_in_robot;  // by tag id
    std::vector<double> gate_threshold;  // by number of tags: quantile of chi^2(8 n)
    std::shared_ptr<const OccupancyMap> occlusion_map;
  };
  struct MappedCamera {
    int network_index = -1;
    int offset = 0;  // into the state
    Pose3 pose_map_camera = Pose3::Identity();
    int detections = 0;
    int gated = 0;  // detections rejected by the gate (innovation, or target behind the camera)
  };
  // The stacked corner measurement of some tags of one camera.
  struct Measurement {
    std::vector<Eigen::Vector3d> points_robot;
    std::vector<Eigen::Vector2d> pixels;
  };

  // A view of a camera not yet in the state: the robot pose clone it was seen
  // from (a 3-block of the state) and what it saw.
  struct PendingView {
    int clone_offset = 0;
    Pose2 pose_map_robot;  // the clone's mean
    Measurement m;
  };

  const MappedCamera* FindMapped(const std::string& camera_id) const;
  void Recentre(const Eigen::Vector2d& centre);
  // Adds the view to the camera's pending views (cloning the robot pose) and
  // tries the multi-view initialization.
  UpdateReport AddPendingView(int network_index, const Measurement& m, UpdateReport deferred);
  UpdateReport InitializeFromViews(int network_index);
  // Appends a camera (mean and its covariance rows) to the state.
  void AppendCamera(int network_index, const Pose3& pose_map_camera, const Matrix6d& covariance,
                    const Eigen::MatrixXd& cross, int detections);
  // Drops state rows/columns [offset, offset + size) (marginalization).
  void RemoveStateBlock(int offset, int size);
  void DropPendingViews(int network_index);
  // The state indices of the robot and the mapped cameras (not the clones).
  std::vector<int> FilterIndices(bool with_robot) const;
  UpdateReport Initialize(int network_index, const Measurement& m, const std::vector<int>& tag_ids,
                          const std::vector<TagObservation>& tags);
  void JosephUpdate(const Eigen::MatrixXd& h_full, const Eigen::MatrixXd& gain, double variance);
  // Moves the pending views' robot clones and the mapped cameras (all but
  // 'skip') by their parts of the correction 'delta'.
  void RetractOtherStates(const Eigen::VectorXd& delta, const MappedCamera* skip);
  // The tags of the target camera 'mapped' would see from 'robot', with
  // their corners as the estimated camera predicts them.
  Measurement PredictedMeasurement(const MappedCamera& mapped, const Pose2& robot) const;

  std::shared_ptr<const Config> config_;  // shared by clones (copied on write)
  Pose2 robot_;
  Eigen::Vector2d centre_;  // of the rigid motions of the invariant errors
  std::vector<MappedCamera> mapped_;
  std::vector<int> slot_of_;                       // network index -> index into mapped_, or -1
  std::vector<std::vector<PendingView>> pending_;  // by network index
  Eigen::MatrixXd covariance_;
  int num_updates_ = 0;
  int num_gated_ = 0;
};

}  // namespace sightline::camnet

#endif  // SIGHTLINE_ESTIMATION_CAMNET_CAMERA_NETWORK_EKF_H_
