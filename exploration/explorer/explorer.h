// The exploration decision step as a library: feed it what the robot senses
// (odometry, laser scans, camera detections of its target), ask it where to
// drive next. The simulator loop (exploration_loop.h) is one driver; a real
// robot is another (DESIGN.md: the simulator feeds the same sensor types a
// robot driver would).
//
//   Explorer explorer(options, target, cameras, initial_pose, seed);
//   explorer.AddOdometry(odom);  explorer.AddScan(scan);  explorer.AddDetection(d);
//   Decision d = explorer.Decide();           // d.choice()->path, or d.done
//   explorer.ReportUnreachable(goal);         // when the robot could not get there
//
// Internally: the RBPF grid mapper (estimation/rbpf) on the scans, the
// camera-network EKF (estimation/camnet) on odometry and detections, the
// costmap / planner / frontiers (exploration/planning) on the best particle's
// map, candidate actions (candidates.h) and the strategy (strategies.h).
#ifndef SIGHTLINE_EXPLORATION_EXPLORER_EXPLORER_H_
#define SIGHTLINE_EXPLORATION_EXPLORER_EXPLORER_H_

#include <array>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "estimation/camnet/camera_network_ekf.h"
#include "estimation/rbpf/rbpf.h"
#include "exploration/explorer/candidates.h"
#include "exploration/explorer/strategies.h"
#include "exploration/planning/costmap.h"
#include "exploration/planning/frontiers.h"
#include "frontends/sensors/robot_model.h"
#include "frontends/sensors/run_log.h"
#include "frontends/sensors/sensor_data.h"
#include "frontends/sensors/world.h"

namespace sightline::exploration {

// The EKF as exploration uses it: its Belief entropy is the camera map's
// (the RBPF's trajectory entropy carries the robot's pose uncertainty), and
// predicted detections keep clear of the visibility limits. Without the
// margins the planner exploits them: in the hospital (infogain, alpha 0.2,
// seed 1) twelve place revisits in a row each predicted 2.5 nats from a
// camera that never saw the robot there; with them, cameras 6 cm / 0.16 deg
// median instead of 17 cm / 0.42 deg and map error 0.47 % instead of 1.0 %.
inline camnet::CameraNetworkEkfOptions ExplorationEkfOptions() {
  camnet::CameraNetworkEkfOptions o;
  o.belief_entropy = camnet::CameraNetworkEkfOptions::BeliefEntropy::kCameraMap;
  o.predicted_range_margin_m = 0.5;
  o.predicted_view_angle_margin_rad = 10.0 * M_PI / 180.0;
  o.predicted_image_margin_px = 20.0;
  o.predicted_tag_size_factor = 1.5;
  o.predicted_acceptance_from_gate_record = true;
  return o;
}

// Exploration plans keep a robot radius from unknown space too.
inline planning::CostMapOptions ExplorationCostMapOptions() {
  planning::CostMapOptions o;
  o.inflate_unknown = true;
  return o;
}

inline planning::FrontierOptions ExplorationFrontierOptions() {
  planning::FrontierOptions o;
  o.goal_search_margin_m = 2.0;
  return o;
}

// Exploration's RBPF uses the Laplace proposal (RbpfOptions::Proposal): the
// MAP pose with the odometry prior keeps the motion model's spread along
// the directions a scan cannot see. Grisetti's K samples within +-2 cm of a
// prior-free match let the particles slide together along the hospital's
// long halls: on the true path of an infogain run (seed 2, 1879 m, replayed
// with `sightline simulate` + `sightline slam`) the sampled proposal ended
// 2.25 m off (first > 0.5 m at 335 m, in the bottom hall), the Laplace one
// 0.03 m off with a maximum of 0.40 m (tools/bench/results/exploration.md).
// `sightline slam` keeps the sampled proposal, which is better on the real
// MIT CSAIL log.
inline rbpf::RbpfOptions ExplorationRbpfOptions() {
  rbpf::RbpfOptions o;
  o.proposal = rbpf::RbpfOptions::Proposal::kLaplace;
  return o;
}

struct ExplorerOptions {
  rbpf::RbpfOptions rbpf = ExplorationRbpfOptions();
  camnet::CameraNetworkEkfOptions ekf = ExplorationEkfOptions();
  planning::CostMapOptions costmap = ExplorationCostMapOptions();
  // Goals up to 2 m from their frontier: where the robot stopped, cells seen
  // once (p = 0.4, not yet free) form a band the planner does not enter.
  planning::FrontierOptions frontiers = ExplorationFrontierOptions();
  CandidateOptions candidates;
  StrategyOptions strategy;
  std::string strategy_name = "infogain";
  double unreachable_radius_m = 1.0;  // goals within this of a failed one are not offered
  // When the robot's own planning cell is lethal, or the cost field from it
  // reaches fewer than min_cells_reached cells, plan with this radius
  // instead (the bare robot, without the costmap's margin; 0: never).
  double recovery_robot_radius_m = 0.0;
  int min_cells_reached = 100;
  // How the EKF learns where the robot is between camera detections:
  //  - kRbpfFix (default): wheel odometry as the motion input (the world's
  //    odometry noise), and after every RBPF update an absolute fix of the
  //    robot's pose, the particles' weighted mean with their weighted
  //    covariance plus rbpf_fix_floor_m / rbpf_fix_floor_rad in quadrature
  //    (CameraNetworkEkf::UpdateRobotPose; a collapsed particle set is not
  //    centimetre-exact). Predicted paths get one such fix per RBPF update. The EKF's robot
  //    covariance then follows the RBPF's spread instead of shrinking to what a near-exact motion
  //    input claims: with kRbpfCorrected about half of all real detections failed the gate
  //    (hospital runs; the RBPF's pose is a few centimetres off and jumps when the best particle
  //    changes).
  //  - kRbpfCorrected: the RBPF's corrected pose (best particle at its last
  //    update plus the odometry since; what `sightline calibrate
  //    --trajectory` does offline) as the motion input, with its own small
  //    noise (Table 5.6 alphas per odometry increment).
  //  - kOdometry: wheel odometry alone; it drifts by metres over a
  //    building, and every camera mapped from a drifted pose inherits it.
  enum class EkfMotion { kOdometry, kRbpfCorrected, kRbpfFix };
  EkfMotion ekf_motion = EkfMotion::kRbpfFix;
  // The fixes' errors are correlated in time (the RBPF drifts as a whole and
  // keeps a slip for tens of metres), and the EKF takes them as independent,
  // so each fix must claim less than the RBPF's per-fix error: inflating
  // the covariance of measurements with unmodelled correlation is the usual
  // conservative treatment (what covariance intersection does in general,
  // Julier & Uhlmann, ACC 1997). 0.3 m, several times the
  // RBPF's median true error, brings the camera NEES in the hospital from
  // 15 to 1.7 per dof (41 instead of 1 of 50 cameras inside their 95 %
  // ellipsoid) at the same camera accuracy (nearest-frontier seeds 9-13,
  // 4.4 against 4.3 cm; tools/bench/results/exploration.md, session 7).
  double rbpf_fix_floor_m = 0.3;
  double rbpf_fix_floor_rad = 1.0 * M_PI / 180.0;
  std::array<double, 4> corrected_motion_alphas{1e-5, 1e-7, 1e-4, 1e-6};
  // Mapped cameras fix the RBPF (RbpfMapper::AddPoseFix): each detection
  // of an already mapped camera that the EKF accepts gives the robot pose
  // its pixels imply with the camera held at its estimate before the
  // detection (camnet::RobotPoseFromCamera, the camera's covariance
  // propagated), with that covariance times camera_fix_inflation (the
  // camera estimates are built from earlier RBPF fixes and are correlated
  // with the particles; the same conservative inflation as rbpf_fix_floor_m).
  // The camera network is then a set of landmarks the RBPF re-observes: a
  // camera re-visit can correct drift the laser cannot see (along
  // corridors), which is what Meger et al. 2008 use the network for.
  // Off by default: in the hospital (seeds 1-5, 9 and 16 of both
  // strategies, tools/bench/results/exploration.md, session 8) it made
  // neither strategy more accurate (map error +0.02 +- 0.29 points for
  // nearest-frontier, -0.12 +- 0.57 for infogain), and infogain no better
  // against nearest-frontier (+0.29 +- 0.21 points at comparable distance).
  // The cameras are mapped from the RBPF's own poses and are no more
  // accurate than the particles (4-5 cm): they add little but their error.
  bool camera_fixes_rbpf = false;
  double camera_fix_inflation = 4.0;  // covariance factor (2x the standard deviation)
  // Fixes whose implied robot pose lies farther than this from the
  // particles' mean (Mahalanobis over their spread plus the fix's
  // covariance, 3 dof) are dropped.
  double camera_fix_gate_chi2 = 16.27;  // chi^2(3) 99.9 %
};

// The filters' sensor models and the costmap's robot radius (plus a 5 cm
// margin; the bare radius for recovery) from a world's description.
void ConfigureForWorld(const World& world, ExplorerOptions* options);
// The world's cameras as the network EKF knows them (ids, intrinsics,
// detection range; their poses are what it estimates).
std::vector<camnet::NetworkCamera> NetworkCamerasOf(const World& world);

// One fix of the EKF's robot pose by the RBPF: at the update on the scan
// stamped time_s, the particles' mean pose 'pose_map_robot' and its
// covariance (with the floor) when the odometry read 'odometry'; the EKF
// takes it moved by the odometry since (Explorer::FixEkfPose).
struct EkfPoseFix {
  double time_s = 0.0;
  Pose2 odometry;
  Pose2 pose_map_robot;
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
};

// The tags one camera saw at one time, one EKF update: how Explorer and
// ReplayCameraEkf group the detections they are fed (camnet::FilterRunLog
// groups a log's the same way, keeping indices into it).
struct PendingDetections {
  std::string camera_id;
  double time_s = 0.0;
  std::vector<camnet::TagObservation> tags;
  // Whether 'd' belongs to another update than the pending tags.
  bool EndedBy(const TargetDetection& d) const {
    return !tags.empty() && (d.camera_id != camera_id || d.time_s != time_s);
  }
  void Add(const TargetDetection& d) {
    camera_id = d.camera_id;
    time_s = d.time_s;
    tags.push_back({d.tag_id, d.corners_px});
  }
};

class Explorer {
 public:
  // 'initial_pose_map_robot' is where the robot starts in the map; the
  // odometry must start there too (the RBPF works in the odometry's frame
  // and its pose fixes the EKF's map-frame robot). Throws InputError for
  // invalid options, an unknown strategy or cameras
  // the EKF rejects.
  Explorer(const ExplorerOptions& options, const TargetModel& target,
           const std::vector<camnet::NetworkCamera>& cameras, const Pose2& initial_pose_map_robot,
           uint64_t seed);

  void AddOdometry(const OdometryReading& odometry);
  void AddScan(const LaserScan& scan);
  // Consecutive detections of one camera at one time form one EKF update.
  void AddDetection(const TargetDetection& detection);

  // The next action (or done). Never throws for an empty or tiny map: it
  // answers done with the reason.
  Decision Decide();
  // The robot could not reach this goal: it is not offered again.
  void ReportUnreachable(const Eigen::Vector2d& goal);

  // The best particle's pose now (its last update plus the odometry since).
  Pose2 EstimatedPose() const;
  const grid::OccupancyGrid& BestMap() const;
  const rbpf::RbpfMapper& rbpf() const { return rbpf_; }
  const camnet::CameraNetworkEkf& ekf() const { return ekf_; }
  const ExplorerOptions& options() const { return options_; }
  int num_decisions() const { return decisions_; }
  // How many EKF updates were rejected (gated or invalid), by outcome name.
  const std::map<std::string, int>& detection_outcomes() const { return outcomes_; }
  // The camera detections that fixed the RBPF (ExplorerOptions::camera_fixes_rbpf):
  // the robot pose each implied and its covariance (before the inflation).
  struct CameraFix {
    double time_s = 0.0;
    std::string camera_id;
    Pose2 z_map_robot;
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  };
  const std::vector<CameraFix>& camera_fixes() const { return camera_fixes_; }
  // The RBPF's fixes of the EKF's robot pose (ExplorerOptions::EkfMotion::kRbpfFix),
  // one per RBPF update: what ReplayCameraEkf needs to run the EKF again
  // with corrected fixes.
  const std::vector<EkfPoseFix>& ekf_pose_fixes() const { return ekf_pose_fixes_; }

 private:
  void FlushDetections();
  void FixEkfPose();  // ExplorerOptions::EkfMotion::kRbpfFix
  void FixRbpfFromCamera(const Pose3& camera_pose, const camnet::Matrix6d& camera_cov);

  ExplorerOptions options_;
  rbpf::RbpfMapper rbpf_;
  camnet::CameraNetworkEkf ekf_;
  std::unique_ptr<Strategy> strategy_;
  planning::UnreachableGoals unreachable_;
  Rng rng_;
  Pose2 start_;
  bool have_odometry_ = false;
  Pose2 last_odometry_;
  Pose2 last_ekf_motion_;      // the pose the EKF last predicted to
  PendingDetections pending_;  // the detections of the EKF's next update
  std::map<std::string, int> outcomes_;
  int decisions_ = 0;
  std::vector<CameraFix> camera_fixes_;
  std::vector<EkfPoseFix> ekf_pose_fixes_;
  std::map<int, std::array<Eigen::Vector3d, 4>> target_corners_;  // by tag id, robot frame
};

// The camera-network EKF of an Explorer (kRbpfFix) run again over its
// run log, the messages in file order up to 'until_s', fed as Explorer
// feeds them (odometry predicts, detections of one camera at one time are
// one update), with 'fixes' in place of the RBPF's: each fix is applied
// after the scan it is stamped with. With the run's own
// Explorer::ekf_pose_fixes() it gives that run's EKF again; with fixes
// moved onto a re-estimated trajectory (the laser pose-graph back end), the
// cameras that trajectory implies. Throws InputError when the options'
// ekf_motion is not kRbpfFix or a fix's time matches no scan.
camnet::CameraNetworkEkf ReplayCameraEkf(const ExplorerOptions& options, const TargetModel& target,
                                         const std::vector<camnet::NetworkCamera>& cameras,
                                         const Pose2& initial_pose_map_robot, const RunLog& log,
                                         const std::vector<EkfPoseFix>& fixes, double until_s);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_EXPLORER_EXPLORER_H_
