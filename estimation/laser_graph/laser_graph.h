// A pose-graph back end over the RBPF's laser keyframes: it closes the loops
// the particle filter could not close.
//
// Why: a particle filter can only close a loop if some particle's history is
// right when the loop closes. On the hospital runs of issue 6 the RBPF
// sometimes slips in one update (a scan that fits two places along a
// corridor), the wrong lineage takes over, and every particle then agrees on
// a map that is 0.3-0.8 m off (tools/bench/results/exploration.md, session
// 9). A pose graph keeps the whole trajectory adjustable: this is the
// graph-based SLAM back end of Lu & Milios 1997 and Konolige et al. 2010
// ("Efficient sparse pose adjustment for 2D mapping", the Karto back end),
// with loop closures found by correlative scan matching against submaps
// (Olson 2009, "Real-time correlative scan matching"; Hess et al. 2016,
// Cartographer's constraint builder).
//
// Slips first. The filter can also slip without a loop: on the hospital
// runs of issue 6 (infogain seed 28) the scan matches of six updates along
// a corridor pulled every particle back against the odometry (steps of
// 0.1-0.4 m where the wheels said 0.5-0.6 m; 1.9 m in all), and the rest of
// the run was mapped 2 m off, consistently, so no closure within the
// search could bridge it and the graph spread the error over the whole
// loop instead. Along the direction of travel such a step is 4-8 standard
// deviations of the odometry motion model's translation noise, where the
// 3632 updates of the same seed's nearest-frontier run stay within 3, so
// the step's translation is replaced by the odometry's (options slip_*):
// the choice a graph with odometry edges and a robust kernel on the
// filter's would make (Sunderhauf & Protzel 2012, switchable constraints;
// Agarwal et al. 2013, dynamic covariance scaling), without their cost.
// But a filter that closes a loop itself by pulling its particles onto the
// old map in one update leaves the same kind of step, and that one is
// right (nearest-frontier seed 4: 0.25 m short of the odometry, onto the
// truth). So each run of such steps is a hypothesis, undone only if the
// map rendered with it undone has fewer beams through its own walls (the
// double walls a misplaced stretch leaves where it revisits mapped
// ground); on the hospital runs this kept seed 4's step and undid seed
// 28's.
//
// The graph:
//   * nodes: the keyframes, the best particle's trajectory at its filter
//     updates (each with the scan the filter integrated there);
//   * sequential edges: the best particle's relative motion between
//     consecutive keyframes. It already contains every correction the
//     filter's scan matching made against its whole map (the small loops it
//     did close), so without loop closures the graph's solution is the
//     filter's trajectory and the rendered map is its map. Its noise comes
//     from matching the keyframe's scan against the few keyframes before it
//     (options below): the filter's own spread is no guide, since it is
//     overconfident by a factor 2-3 on those runs;
//   * loop-closure edges: keyframe i matched against a submap rendered from
//     the keyframes around an earlier keyframe j (at least
//     min_loop_separation_m before i along the trajectory, within
//     max_loop_distance_m of it by the current estimate). The search is
//     exhaustive over +-search_m, +-search_rad on a likelihood field of the
//     submap's walls (a beam that passed through a submap wall to reach its
//     end point, GMapping's rule, scores -through_wall_penalty), so a loop
//     the filter missed by most of a metre is found; the result is polished
//     by the point-to-line matcher (rbpf::ScanMatcher::MapRefine).
//   * camera frames (stage 2, only once the graph closes a loop the filter
//     missed, and only with a CameraSource): the camera network's
//     detections of the robot's target, each camera an SE(3) node, so that a
//     camera seen on both sides of the loop says which side drifted (see
//     CameraConstraints below).
// A match becomes an edge only if it is good and unique: enough of the scan
// on the submap's walls (min_score, min_matched_fraction), and the offsets
// that fit nearly as well as the best (near_best of its score) all within a
// small blob around it (max_sigma_m in every direction; the spread of that
// set, from the search's own cost surface as in Olson 2009, Sec. IV-C, is
// also the edge's translation uncertainty, plus loop_sigma_m). A corridor
// seen without features fits all along itself and is refused: that is
// exactly the match that slipped in the filter. A match must also agree with
// the reciprocal one, the earlier keyframe's scan in the submap around the
// later (max_reciprocal_*): a scan that sees what its submap does not contain
// (a 180 deg laser facing the other way, the room behind a wall) fits at some
// offset one way and at another the other way. A closure the filter's
// trajectory already satisfies (chi-square < min_novel_chi2) is a loop the
// filter closed itself; it holds the filter's relative pose, which is better
// than its own measurement, so only the loops the filter missed bend the
// graph, and the ones it closed stay closed. Where the solution then moves
// away from the filter's trajectory, an agreed closure there may have agreed
// only within its bound with a relative pose that contains the filter's
// error: after each solve, an agreed closure whose own measurement fits the
// solution better than the filter's relative pose takes its own, and the
// graph is solved again (an alternation between the solution and the
// choice of each closure's measurement, as in EM-style data association).
// The graph is then solved
// (Ceres, SuiteSparse), each loop edge's residual tested against the
// chi-square bound, the worst outlier removed and the graph solved again
// until every remaining loop edge is consistent with the rest (iterative
// outlier rejection as in Olson's and Latif et al. 2013's consistency checks,
// kept simple: one edge at a time).
#ifndef SIGHTLINE_ESTIMATION_LASER_GRAPH_LASER_GRAPH_H_
#define SIGHTLINE_ESTIMATION_LASER_GRAPH_LASER_GRAPH_H_

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "estimation/geometry/camera_model.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"
#include "estimation/grid/occupancy_grid.h"
#include "estimation/rbpf/scan_matcher.h"
#include "estimation/smoother/pose_graph.h"
#include "frontends/sensors/robot_model.h"
#include "frontends/sensors/run_log.h"
#include "frontends/sensors/sensor_data.h"

namespace sightline::laser_graph {

struct Keyframe {
  double time_s = 0.0;
  Pose2 pose_map_robot;
  const LaserScan* scan = nullptr;  // not owned; outlives the call
};

struct LaserGraphOptions {
  // Sequential edge noise. kMatched (default): the information of matching
  // keyframe k+1's scan against the submap of the sequential_submap_keyframes
  // before it (rbpf::ScanMatcher::MapRefine's Laplace approximation, the
  // scan's residuals counted at sequential_information_scale as the
  // filter's proposal counts them, with a weak prior at the filter's relative
  // pose, sequential_prior_sigma_*), plus a floor (sequential_floor_sigma_*):
  // tight where the scan pins the motion down, loose along a featureless
  // corridor, which is where the filter slips (Konolige et al. 2010 and
  // Hess et al. 2016 weigh their sequential constraints by the matcher
  // likewise). kUniform: sigma_t = sigma_m + sigma_per_m * |dt|,
  // sigma_yaw = sigma_rad + sigma_rad_per_m * |dt| + sigma_rad_per_rad * |dyaw|.
  enum class Sequential { kMatched, kUniform };
  Sequential sequential = Sequential::kMatched;
  int sequential_submap_keyframes = 5;
  // The sequential measurement: the filter's relative motion (false), or
  // the match of k+1's scan against that submap (true; then the graph is
  // scan-matching odometry plus loop closures, Karto-style).
  bool sequential_from_matcher = false;
  double sequential_information_scale = 0.1;
  double sequential_prior_sigma_m = 0.1;
  double sequential_prior_sigma_rad = 0.05;
  double sequential_floor_sigma_m = 0.002;
  double sequential_floor_sigma_rad = 0.0005;
  double sequential_sigma_m = 0.01;
  double sequential_sigma_per_m = 0.03;
  double sequential_sigma_rad = 0.002;
  double sequential_sigma_rad_per_m = 0.004;
  double sequential_sigma_rad_per_rad = 0.03;

  // Slips: a filter update whose step from the previous keyframe differs
  // from the wheel odometry's between their scans along the direction of
  // travel by more than sqrt(slip_gate_chi2) standard deviations of the
  // odometry motion model's translation noise (rbpf::OdometryMotionModel
  // with slip_motion_alphas; give the RBPF's), on steps of at least
  // slip_min_step_m, is taken for a slip of the filter: that step's
  // translation is replaced by the odometry's, its turn stays the filter's
  // (the scans fix the heading better than the wheels: one step's odometry
  // heading error, ~0.01-0.03 rad, would bend the rest of the trajectory
  // more than the slip), and everything after it moves with it, before the
  // loop-closure search (see SmoothLaserGraph). <= 0: off.
  double slip_gate_chi2 = 15.14;  // chi^2(1) at 1 - 1e-4
  double slip_min_step_m = 0.2;
  // Slipped steps at most this many keyframes apart are one run, undone or
  // kept together: undone only if the map then has fewer beams through its
  // walls (see SmoothLaserGraph); every slip_beam_step-th beam counts.
  int slip_merge_keyframes = 5;
  int slip_beam_step = 4;
  std::array<double, 4> slip_motion_alphas{0.01, 0.0025, 0.01, 0.0025};

  // Loop-closure candidates.
  double min_loop_separation_m = 10.0;  // along the trajectory
  double max_loop_distance_m = 5.0;     // between the estimated poses
  double attempt_spacing_m = 2.0;       // along the trajectory, between attempts
  int submap_keyframes = 10;            // keyframes either side of j in its submap
  // Earlier visits searched per attempt: 1, the nearest keyframe; more, also
  // the nearest keyframes of other visits of the place (each at least
  // min_loop_separation_m along the trajectory from the others). With only
  // the nearest, a closure ties the late visit to the one drifted stretch
  // next to it, and the graph cannot tell which of the two chains drifted; a
  // closure to a third, older visit ties it to the rest of the map too
  // (the multi-candidate constraint search of Hess et al. 2016 and Olson
  // 2009 likewise matches against every submap in range, not only the
  // nearest). 3 is the default: tools/bench/results/exploration.md,
  // session 12, for what it changes on the hospital runs.
  int max_visits_per_attempt = 3;

  // Correlative search and acceptance.
  double search_m = 1.0;
  double search_rad = 0.25;
  double search_step_rad = 0.01;
  int search_beam_step = 3;
  double field_sigma_m = 0.1;  // likelihood field exp(-d^2 / 2 sigma^2) of the submap's walls
  double through_wall_penalty = 0.5;  // score of a beam through a submap wall
  double min_score = 0.55;            // mean field value over the scan's used beams
  // The match's uncertainty: the spread of the offsets scoring at least
  // near_best of the peak; refused when it is wider than max_sigma_m in any
  // direction (the scan fits along a line or in several places).
  double near_best = 0.9;
  double max_sigma_m = 0.1;
  double min_matched_fraction = 0.6;  // after the refinement (ScanMatcher::Evaluate)
  // The reciprocal match (j's scan in i's submap) must give the same
  // relative pose within these.
  double max_reciprocal_m = 0.08;
  double max_reciprocal_rad = 0.02;

  // Loop edge noise, and the consistency test after the solve.
  double loop_sigma_m = 0.05;
  double loop_sigma_rad = 0.01;
  double max_loop_chi2 = 11.34;  // chi-square 99 %, 3 dof
  // A found closure is novel (a loop the filter missed) when the filter's
  // trajectory violates it: its chi-square there at least this; the others
  // hold the filter's own relative pose (see the .cc).
  double min_novel_chi2 = 11.34;
  // A novel closure needs this many other novel closures with both ends
  // within support_radius_m of its own along the trajectory and a
  // correction of the filter's relative pose within support_max_m /
  // support_max_rad of its own; else it is refused (see the .cc). 0: off.
  int min_novel_support = 1;
  double support_radius_m = 10.0;
  double support_max_m = 0.1;
  double support_max_rad = 0.02;
  // After each solve, an agreed closure whose own measurement fits the
  // solution better than the filter's relative pose takes its own (and
  // counts as novel); see the .cc.
  bool reconsider_agreed = true;
  int max_rejection_rounds = 50;

  rbpf::ScanMatcherOptions matcher;
  smoother::SmootherOptions solver;
  int threads = 1;  // loop-closure searches in parallel

  LaserGraphOptions();
  bool IsValid(std::string* why) const;
};

// Camera detections of the robot's target as constraints of the graph
// (stage 2 of SmoothLaserGraph, given a CameraSource). A camera of the network
// is a fixed landmark: when the robot sees it again after its trajectory has
// drifted, the detections disagree with where the earlier visits put the
// camera, so the graph can tell the drifted side of a missed loop from the
// right one, which the scan closures alone cannot (they only say the two
// ends must meet; the correction then spreads along the loop). Each frame is
// one camera's detections at one time, at a robot pose of its own tied to the
// last keyframe before it by the wheel odometry; each corner a reprojection
// factor (smoother::CornerReprojectionError, Huber-robust) on that pose and
// the camera's SE(3) pose: the batch counterpart of the camera EKF, as in the
// run-log smoother, but on the laser graph's trajectory (poses and
// landmarks in one graph, as in Thrun & Montemerlo 2006, "The GraphSLAM
// algorithm with applications to large-scale mapping of urban structures").
struct CameraFrame {
  int keyframe = 0;             // the robot was at pose(keyframe) * from_keyframe
  Pose2 from_keyframe;          // wheel odometry from the keyframe's scan to the frame
  Eigen::Matrix3d information;  // of from_keyframe, g2o's error convention
  int camera = 0;               // index into CameraConstraints::intrinsics
  // The target's corners on the robot (robot frame) and where they were seen.
  std::vector<std::pair<Eigen::Vector3d, Eigen::Vector2d>> corners;
};
struct CameraConstraints {
  std::vector<CameraIntrinsics> intrinsics;
  std::vector<Pose3> initial_pose_map_camera;  // e.g. the camera EKF's
  std::vector<CameraFrame> frames;
  double pixel_sigma_px = 0.5;
  smoother::RobustLoss loss{smoother::RobustLoss::Type::kHuber, 3.0};
};

// A camera of the network for CameraConstraintsFromLog.
struct CameraStart {
  std::string id;
  CameraIntrinsics intrinsics;
  Pose3 initial_pose_map_camera;  // e.g. the camera EKF's estimate
};

// The camera frames of a run log (up to until_s) for SmoothLaserGraph: one
// per camera and time (the camera EKF's grouping of detections), at the wheel
// odometry of the last ODOM message before it ('initial_odometry' before any),
// tied to the last keyframe at or before it by that odometry (Probabilistic
// Robotics Table 5.6 on the increment, smoother::ComposeOdometry, plus 1 mm /
// 1 mrad). Detections of cameras not in 'cameras', of unknown tags, before
// the first keyframe, or with a corner behind the camera at the initial
// values (the solver could not start there) are left out. The constraints'
// cameras are 'cameras', in order.
CameraConstraints CameraConstraintsFromLog(
    const RunLog& log, const std::vector<Keyframe>& keyframes, const TargetModel& target,
    const std::vector<CameraStart>& cameras, const OdometryNoise& odometry_noise,
    double pixel_sigma_px, const Pose2& initial_odometry, double until_s);

struct LoopClosure {
  int from = 0;       // the earlier keyframe (j)
  int to = 0;         // the later keyframe (i)
  Pose2 measurement;  // pose_j^-1 pose_i, as the graph holds it (see novel)
  Pose2 matched;      // pose_j^-1 pose_i as the search found it
  // g2o's (dx, dy, dyaw) error in the frame of the measurement: the search's
  // near-best spread plus loop_sigma_m, and loop_sigma_rad.
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();
  double score = 0.0;
  double sigma_across_m = 0.0;  // the near-best set's narrowest and widest spread
  double sigma_along_m = 0.0;
  double matched_fraction = 0.0;
  double correction_m = 0.0;  // how far the match moved keyframe i from its estimate
  double initial_chi2 = 0.0;  // the edge's residual on the filter's trajectory
  bool novel = false;         // else its measurement is the filter's relative pose
  double chi2 = 0.0;          // the edge's residual at the final solution
  double reciprocal_m = 0.0;  // disagreement of the two ways' relative poses
  double reciprocal_rad = 0.0;
  bool accepted = false;  // survived the consistency test
};

struct LaserGraphResult {
  std::vector<Pose2> poses;  // per keyframe, the solution
  std::vector<int> slips;    // keyframes k whose step from k-1 was the odometry's
  int slips_kept = 0;        // steps that looked like slips, kept: undoing them made the map worse
  int64_t slip_through_wall_before = 0;  // beams through walls, the filter's trajectory
  int64_t slip_through_wall_after = 0;   // ... with the slips undone (0: no slip candidate)
  std::vector<LoopClosure> closures;     // found closures (accepted or rejected by the test)
  int attempts = 0;                      // loop-closure candidates searched
  int refused_score = 0;                 // refused by the matcher: score or matched fraction
  int refused_ambiguous = 0;             // refused by the matcher: not unique
  int refused_reciprocal = 0;            // the two ways disagreed
  int refused_unsupported = 0;           // novel, but no nearby novel closure agreed
  int agreed = 0;  // found, and the filter's trajectory already satisfied them
  int accepted = 0;
  int rejected_inconsistent = 0;
  smoother::SmootherSummary solve;
  double seconds = 0.0;
  // With CameraConstraints: each camera's pose at the solution (the initial
  // one if the graph was not solved).
  std::vector<Pose3> camera_poses;
  bool cameras_used = false;  // the camera frames were in the solved graph
};

// Solves the graph. Throws InputError when the options are invalid, a
// keyframe has no scan, or the keyframes are not in time order.
// With 'cameras' (stage 2): once the graph has closed a loop the filter
// missed, the camera frames it returns for that solution join the graph (see
// the .cc); never called otherwise.
using CameraSource = std::function<CameraConstraints(const std::vector<Pose2>& solution)>;
LaserGraphResult SmoothLaserGraph(const std::vector<Keyframe>& keyframes,
                                  const grid::GridOptions& grid, const LaserGraphOptions& options,
                                  const CameraSource& cameras = {});

// The occupancy grid of all keyframes' scans at the given poses.
grid::OccupancyGrid RenderMap(const std::vector<Keyframe>& keyframes,
                              const std::vector<Pose2>& poses, const grid::GridOptions& grid);

}  // namespace sightline::laser_graph

#endif  // SIGHTLINE_ESTIMATION_LASER_GRAPH_LASER_GRAPH_H_
