// One robot in a graph world: the project's simulator drives it along the
// graph's edges and the camera-network EKF (estimation/camnet, the filter of
// `sightline calibrate`) estimates its pose and the cameras from the
// simulator's odometry and tag-corner detections.
//
// Rates. The EKF's prediction and update cost grows with the cube of its
// state (3 + 6 per camera: 213 numbers at 35 cameras), and a planner
// propagates clones of it along many candidate routes, so the graph world
// uses the graph abstraction of Meger et al. (Sec. IV, "nodes corresponding
// to sensor positions connected by edges") with coarse sensor rates: the
// simulator's control step is one turn on the spot or one odometry step of
// a straight drive (GraphWorldOptions::odometry_step_m, 5 m by default), so
// odometry is read once per step (one Table 5.6 increment each; the turn is
// fed to the EKF together with the first drive step), and the cameras take
// one frame per drive step, the last one when the robot arrives at the node:
// the "reduced detection rate" of a robot that stops at each node. The
// planner's clones (EkfRouteUncertainty) predict with exactly these rates:
// the edges' paths hold a pose at every reading and GraphEkfOptions makes
// one increment and one detection check per path segment.
#ifndef SIGHTLINE_EXPLORATION_GRAPH_GRAPH_TRIAL_H_
#define SIGHTLINE_EXPLORATION_GRAPH_GRAPH_TRIAL_H_

#include <memory>
#include <string>
#include <vector>

#include "estimation/camnet/camera_network_ekf.h"
#include "exploration/graph/graph_world.h"
#include "frontends/sim/simulator.h"

namespace sightline::exploration {

// The EKF's options for a graph world: its noise models (pixel noise,
// odometry alphas, viewing limits) and predictions at the trial's rates.
camnet::CameraNetworkEkfOptions GraphEkfOptions(const World& world);

// One line of the per-step log: after the robot arrived at 'node'.
struct TrialStep {
  int step = 0;
  int node = -1;
  bool new_node = false;  // first visit
  double distance_m = 0.0;
  double robot_trace = 0.0;     // trace of robot_covariance(), m^2 + rad^2
  double map_sqrt_trace = 0.0;  // sqrt of the trace of the camera-map covariance
  int cameras_mapped = 0;
};

struct CameraResult {
  std::string id;
  bool mapped = false;
  double position_error_m = 0.0;  // against the simulator's truth
  double rotation_error_deg = 0.0;
  double sqrt_trace = 0.0;  // of its 6x6 covariance (m, rad)
};

struct TrialResult {
  double distance_m = 0.0;
  double final_robot_trace = 0.0;
  // sqrt of the trace of the covariance of all mapped camera poses, over
  // each camera's (dp, dtheta) of camera_covariance() (m^2 + rad^2): Meger et
  // al.'s "square root of trace of map covariance" (Fig. 7b).
  double final_map_sqrt_trace = 0.0;
  int nodes = 0;
  int nodes_visited = 0;
  int cameras_mapped = 0;
  double camera_position_error_mean_m = 0.0;
  double camera_position_error_max_m = 0.0;
  double camera_rotation_error_mean_deg = 0.0;
  int edges_driven = 0;
  int ekf_updates = 0;
  int ekf_gated = 0;
  std::vector<CameraResult> cameras;
  std::vector<TrialStep> steps;
};

class GraphTrial {
 public:
  // The robot starts at node 0 (the world's start pose) and takes its first
  // camera frame there. Throws InputError for an unusable world.
  GraphTrial(std::shared_ptr<const GraphWorld> world, uint64_t seed);

  const GraphWorld& world() const { return *world_; }
  const PlaceGraph& graph() const { return world_->graph; }
  int current_node() const { return node_; }
  double distance_m() const { return distance_m_; }
  const std::vector<bool>& visited() const { return visited_; }
  int num_visited() const;
  bool AllVisited() const { return num_visited() == graph().size(); }
  const camnet::CameraNetworkEkf& ekf() const { return ekf_; }

  // Drives the edge from the current node to 'to' (InputError if there is
  // none), then feeds the odometry and the arrival frame to the EKF.
  void DriveEdge(int to);
  // route.front() must be the current node.
  void DriveRoute(const std::vector<int>& route);

  double RobotTrace() const;
  double MapSqrtTrace() const;
  TrialResult Result() const;

 private:
  // Feeds the simulator's new messages to the EKF: one prediction over all
  // odometry since the last call, then the detections of the last frame.
  void ConsumeLog();
  void LogStep(bool new_node);

  std::shared_ptr<const GraphWorld> world_;
  sim::Simulator sim_;
  camnet::CameraNetworkEkf ekf_;
  Pose2 last_odometry_;
  Eigen::Vector2d last_true_position_;
  bool first_frame_ = true;
  int node_ = 0;
  double distance_m_ = 0.0;
  int edges_driven_ = 0;
  std::vector<bool> visited_;
  std::vector<TrialStep> steps_;
};

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_GRAPH_GRAPH_TRIAL_H_
