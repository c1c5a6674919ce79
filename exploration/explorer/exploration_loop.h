// The online loop in simulation: simulator -> filters -> strategy -> path ->
// simulator, until the strategy says done or a limit is hit. The chosen path
// is planned in the estimated map frame; the simulated robot follows it
// relative to where it believes it is (each waypoint is moved by the
// estimate error when the robot sets out for it, as a path-following
// controller on the estimate would), so a wrong estimate can drive it into a
// wall: the simulator refuses that segment, the goal is reported unreachable
// and the loop decides again.
#ifndef SIGHTLINE_EXPLORATION_EXPLORER_EXPLORATION_LOOP_H_
#define SIGHTLINE_EXPLORATION_EXPLORER_EXPLORATION_LOOP_H_

#include <atomic>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "exploration/explorer/explorer.h"
#include "frontends/sensors/world.h"
#include "frontends/sim/simulator.h"

namespace sightline::exploration {

// Map and camera quality against the world's ground truth.
struct GroundTruthScore {
  double explored_fraction = 0.0;  // of the free area reachable from the start, known free
  double explored_area_m2 = 0.0;
  // ... observed at all (known, whatever the estimate says it is): the
  // coverage in the narrow sense; the cells of it that the estimate gets
  // wrong (e.g. free cells next to a wall drawn one cell thick) count in
  // map_error.
  double observed_fraction = 0.0;
  double reachable_area_m2 = 0.0;
  double map_error = 0.0;  // fraction of known cells classified against the truth
  int known_cells = 0;
  double pose_error_m = 0.0;  // best particle vs true pose now
  double pose_error_rad = 0.0;
  int cameras_mapped = 0;
  double camera_median_error_m = 0.0;
  double camera_median_error_rad = 0.0;
  // The camera EKF's honesty: the joint NEES of the mapped cameras per
  // degree of freedom (1 when consistent; Bar-Shalom, Li & Kirubarajan 2001,
  // Sec. 5.4.2) and how many cameras' true poses lie inside their own 95 %
  // covariance ellipsoid (NEES below the chi^2(6) 95 % quantile).
  double camera_nees_per_dof = 0.0;
  int cameras_inside_95 = 0;
};

// The reachable free area of the world (flood fill from the start pose over
// the true map's free cells, 4-connected; narrow gaps the robot cannot pass
// count, so the fraction is conservative), computed once per world.
class TruthScorer {
 public:
  explicit TruthScorer(const World& world);
  GroundTruthScore Score(const Explorer& explorer, const Pose2& true_pose) const;
  // The map part of Score for any grid (e.g. the laser graph's re-rendered
  // map): explored and observed fractions, map error, known cells.
  void ScoreMap(const grid::OccupancyGrid& map, GroundTruthScore* s) const;
  // The camera part of Score for any camera EKF (e.g. one run again by
  // ReplayCameraEkf): cameras mapped, median errors, NEES.
  void ScoreCameras(const camnet::CameraNetworkEkf& ekf, GroundTruthScore* s) const;
  // The median errors for camera poses from elsewhere (e.g. the laser
  // graph's own camera nodes), by id; ids the world lacks are skipped. Sets
  // cameras_mapped and the medians.
  void ScoreCameraPoses(const std::map<std::string, Pose3>& cameras, GroundTruthScore* s) const;
  double reachable_area_m2() const { return reachable_area_m2_; }

 private:
  const World& world_;
  std::vector<uint8_t> reachable_;  // per cell of world.map
  double reachable_area_m2_ = 0.0;
};

struct DecisionRecord {
  int index = 0;
  double time_s = 0.0;
  double distance_m = 0.0;
  Pose2 estimated_pose;  // best particle, at the decision
  Pose2 true_pose;
  double map_entropy = 0.0;
  double trajectory_entropy = 0.0;
  // The particles' position spread at the last update: their weighted RMS
  // distance from the best particle, whose pose is the estimate (so it is
  // what the RBPF believes that estimate's error to be, to hold against
  // truth.pose_error_m).
  double pose_stddev_m = 0.0;
  double camera_trace = 0.0;
  double camera_entropy = 0.0;
  GroundTruthScore truth;
  Decision decision;
  // What executing the choice did: metres driven, and why it stopped short
  // (empty when the plan was followed to its end or nothing was chosen).
  double driven_m = 0.0;
  std::string execution_error;
};

struct LoopOptions {
  double max_distance_m = 2000.0;
  int max_decisions = 400;
  // Drive at most this much of a plan before deciding again. Default: the
  // whole plan, as Stachniss et al. execute the chosen action; re-deciding
  // half way lets a greedy strategy flip between two far goals.
  double max_execution_m = 1e9;
  int max_consecutive_failures = 20;
  // The simulated robot drives straight between waypoints that follow the
  // plan this closely (a chord that cuts a corner can touch a wall the plan
  // kept clear of), at most waypoint_spacing_m apart (each is moved by the
  // estimate error when the robot sets out for it, so a heading error swings
  // the far end of a long chord sideways: short chords fail late and leave
  // progress).
  double waypoint_tolerance_m = 0.02;
  double waypoint_spacing_m = 1.0;
  // When the simulator refuses a plan's first segment (the map puts a wall
  // a few centimetres off, and the robot stands where every plan's first
  // chord grazes a real obstacle), the robot backs up this far along the
  // way it came, which it drove without touching anything (a controller
  // retracing its odometry); 0: never.
  double retreat_m = 1.0;
  const std::atomic<bool>* stop = nullptr;  // Ctrl-C
  // Called once per decision, after its choice was executed (progress, CSV rows).
  std::function<void(const DecisionRecord&)> on_decision;
};

struct LoopResult {
  std::vector<DecisionRecord> records;
  std::string stop_reason;
  bool finished = false;  // the strategy said done (not: the robot was boxed in)
  GroundTruthScore final_score;
  double distance_m = 0.0;
  double time_s = 0.0;
};

// The poses of 'poses' (a planned path, its first max_length_m) that a robot
// driving straight from one to the next follows within tolerance_m of every
// path pose, at most max_spacing_m apart (two consecutive plan poses
// further apart stay one chord); the first pose (where the robot is) is not
// included, the last one (of the first max_length_m, at least one step) is.
std::vector<Pose2> PathWaypoints(const std::vector<Pose2>& poses, double max_length_m,
                                 double tolerance_m, double max_spacing_m);

// Drives 'plan' (waypoints in the estimated map frame, PathWaypoints) as a
// path-following controller on the estimate: before each waypoint it asks
// 'estimate' for the robot's estimated pose now (the loop feeds the filters
// everything sensed so far there) and drives to the waypoint moved by the
// estimate error then, true pose * estimate^-1, so the robot follows the
// map where it is rather than the map where it set out (moving the whole
// plan by the error at its start drove the far end of long hospital plans
// by the map's inconsistency along them: 16 refused segments per run, most
// after 5-40 m of progress). With final_yaw the last waypoint's heading is
// driven to as well. Throws what Simulator::DriveToWaypoint throws; what was
// driven stays driven.
void FollowPlan(const std::vector<Pose2>& plan, bool final_yaw,
                const std::function<Pose2()>& estimate, sim::Simulator* sim);

LoopResult RunExploration(const World& world, sim::Simulator* simulator, Explorer* explorer,
                          const LoopOptions& options);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_EXPLORER_EXPLORATION_LOOP_H_
