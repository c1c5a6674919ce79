// Candidate actions of one decision (Stachniss et al. 2005, Sec. VI; Meger
// et al. 2008, Sec. IV), each a planned path on the best particle's map:
//  - exploration: to every reachable frontier cluster (Yamauchi 1997);
//  - place re-visiting: back to places of the robot's trajectory ("turn the
//    robot around and move it back along its previously taken path"), at
//    trajectory distances growing geometrically, and to the start;
//  - loop closing: places whose distance through the map is much shorter
//    than along the trajectory (Stachniss, Hähnel, Burgard 2004, "Exploration
//    with active loop-closing for FastSLAM": the robot knows two places are
//    close although its trajectory only joins them by a long detour);
//  - camera re-visit: into the view of a camera already in the network map.
// Goals the planner cannot reach on the current map are dropped; goals the
// robot set out for and failed to reach are remembered (UnreachableGoals)
// and never offered again, so the robot never oscillates between two
// unreachable frontiers.
#ifndef SIGHTLINE_EXPLORATION_EXPLORER_CANDIDATES_H_
#define SIGHTLINE_EXPLORATION_EXPLORER_CANDIDATES_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "estimation/belief/belief.h"
#include "estimation/geometry/pose2.h"
#include "estimation/geometry/pose3.h"
#include "estimation/rbpf/rbpf.h"
#include "exploration/explorer/information_gain.h"
#include "exploration/planning/costmap.h"
#include "exploration/planning/frontiers.h"
#include "exploration/planning/grid_planner.h"
#include "exploration/planning/unreachable_goals.h"

namespace sightline::exploration {

enum class ActionKind { kExploration, kPlaceRevisit, kLoopClosing, kCameraRevisit, kOrigin };
const char* ActionKindName(ActionKind kind);

struct CandidateAction {
  ActionKind kind = ActionKind::kExploration;
  std::string label;  // e.g. "frontier 3", "camera cam04"
  Eigen::Vector2d goal = Eigen::Vector2d::Zero();
  PlannedPath path;  // from the robot's (best particle's) pose
  double length_m = 0.0;
  double cost = 0.0;     // occupancy-weighted path cost (costmap units ~ metres)
  int frontier_id = -1;  // exploration actions: FrontierCluster::id
  double frontier_size_m = 0.0;
  std::string camera_id;  // camera re-visits
  // Filled by strategies that evaluate them.
  std::optional<GainEstimate> gain;
  double utility = 0.0;
};

// A mapped camera as candidate generation sees it.
struct MappedCameraView {
  std::string id;
  Pose3 pose_map_camera = Pose3::Identity();
  double max_range_m = 8.0;
  int detections = 0;
};

struct CandidateOptions {
  double path_spacing_m = 0.25;  // PlannedPath pose spacing
  // Compute bounds: frontier goals closer than frontier_merge_m to a larger
  // cluster's goal are the same action; at most max_exploration (the
  // cheapest) exploration and max_camera_revisits camera actions.
  double frontier_merge_m = 2.0;
  int max_exploration = 15;
  int max_camera_revisits = 5;
  // Place re-visits: trajectory distances back from the robot, growing by
  // 'revisit_growth' from 'revisit_first_m'; places within min_goal_distance_m
  // of the robot are skipped.
  double revisit_first_m = 4.0;
  double revisit_growth = 2.0;
  double min_goal_distance_m = 1.5;
  // Loop closing: trajectory distance > loop_ratio * map distance + loop_margin_m,
  // map distance <= loop_max_distance_m; one candidate per loop_cluster_m.
  double loop_ratio = 3.0;
  double loop_margin_m = 6.0;
  double loop_max_distance_m = 20.0;
  double loop_cluster_m = 4.0;
  int max_loop_candidates = 3;
  double trajectory_graph_step_m = 1.0;  // places of the trajectory graph
  double target_height_m = 0.6;          // where camera views aim
  double camera_view_distance_m = 2.5;   // fallback view distance along the optical axis
  bool place_revisits = true;
  bool loop_closing = true;
  bool camera_revisits = true;
  bool origin = true;
};

// What one decision knows.
struct ExplorationState {
  const grid::OccupancyGrid* map = nullptr;  // the best particle's
  Pose2 robot;                               // the best particle's pose
  Pose2 start;                               // where exploration began
  std::vector<Pose2> trajectory;             // the best particle's, oldest first
  std::vector<MappedCameraView> cameras;
  const planning::CostMap* costmap = nullptr;
  const planning::CostField* field = nullptr;  // from 'robot'
  std::vector<planning::FrontierCluster> frontiers;
};

// All candidate actions, in a deterministic order. Goals without a path are
// skipped; frontiers near a goal in 'unreachable' are not offered.
std::vector<CandidateAction> GenerateCandidates(const ExplorationState& state,
                                                const CandidateOptions& options,
                                                planning::UnreachableGoals* unreachable);

// A path to 'goal' along 'field' as a PlannedPath starting at 'robot'.
std::optional<CandidateAction> MakeAction(const ExplorationState& state, ActionKind kind,
                                          const std::string& label, const Eigen::Vector2d& goal,
                                          const CandidateOptions& options);

// Where the robot should stand to be seen by a camera: the optical axis meets
// the target's height (or 'camera_view_distance_m' along the axis projected
// on the floor when it does not, within range).
Eigen::Vector2d CameraViewPoint(const MappedCameraView& camera, const CandidateOptions& options);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_EXPLORER_CANDIDATES_H_
