#include "exploration/graph/graph_trial.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "estimation/camnet/corner_model.h"
#include "estimation/geometry/error.h"

namespace sightline::exploration {

namespace {

constexpr double kSpeedMps = 0.5;
constexpr double kRadToDeg = 180.0 / M_PI;

// The simulator's control step: one odometry step of a straight drive at
// kSpeedMps; a turn on the spot of up to half a turn is one step too.
double ControlStepS(const GraphWorld& g) { return g.odometry_step_m / kSpeedMps; }

World TrialWorld(const GraphWorld& g) {
  World w = g.world;
  w.camera_rate_hz = 1.0 / ControlStepS(g);  // one frame per control step
  return w;
}

sim::SimulatorOptions TrialSimulatorOptions(const GraphWorld& g) {
  sim::SimulatorOptions o;
  o.dt_s = ControlStepS(g);
  o.max_speed_mps = kSpeedMps;
  o.max_turn_rate_radps = std::max(1.0, 1.01 * M_PI / o.dt_s);
  o.simulate_laser = false;
  return o;
}

std::vector<camnet::NetworkCamera> NetworkOf(const World& w) {
  std::vector<camnet::NetworkCamera> cameras;
  for (const CameraSpec& c : w.cameras)
    cameras.push_back({c.id, c.intrinsics, c.max_detection_range_m});
  return cameras;
}

}  // namespace

camnet::CameraNetworkEkfOptions GraphEkfOptions(const World& world) {
  camnet::CameraNetworkEkfOptions o;
  o.pixel_noise_stddev_px = world.pixel_noise_stddev_px;
  o.odometry_noise = world.odometry_noise;
  o.max_view_angle_rad = world.max_view_angle_rad;
  o.min_tag_size_px = world.min_tag_size_px;
  // One increment per path segment (the edges' paths hold a pose at every
  // odometry reading) and a detection check at the end of each, as the
  // trial's simulator reads odometry and takes frames.
  o.predicted_step_m = 1e3;
  o.predicted_step_rad = 1e3;
  o.predicted_detection_spacing_m = 1e-6;
  o.predicted_update_spacing_m = 1e-6;  // one update per detection, at full weight
  // No innovation gate: the simulator makes no outliers, and the gate (at
  // the prior's linearization) rejects the large innovations of a robot
  // that drove far between cameras, which the iterated update absorbs.
  o.gate_probability = 1.0;
  return o;
}

GraphTrial::GraphTrial(std::shared_ptr<const GraphWorld> world, uint64_t seed)
    : world_(std::move(world)),
      sim_(TrialWorld(*world_), TrialSimulatorOptions(*world_), seed),
      ekf_(GraphEkfOptions(world_->world), world_->world.target, NetworkOf(world_->world),
           sim_.odometry_pose()),
      last_odometry_(sim_.odometry_pose()),
      last_true_position_(sim_.true_pose().translation()) {
  ekf_.SetOcclusionMap(std::make_shared<const OccupancyMap>(world_->world.map));
  visited_.assign(static_cast<size_t>(graph().size()), false);
  visited_[0] = true;
  ConsumeLog();
  LogStep(true);
}

int GraphTrial::num_visited() const {
  return static_cast<int>(std::count(visited_.begin(), visited_.end(), true));
}

void GraphTrial::ConsumeLog() {
  RunLog& log = sim_.mutable_log();
  // Each control step writes ODOM, TRUEPOS, then the frame's detections. A
  // step whose true position did not change is a turn on the spot: it is
  // merged into the next increment (as EkfRouteUncertainty::Traverse starts
  // the first motion of a path from the robot's heading), and its frame is
  // not used (frames after drive steps only, the rate the planner predicts).
  Pose2 odometry = last_odometry_;
  double frame_time = std::numeric_limits<double>::quiet_NaN();
  std::vector<camnet::TagObservation> tags;
  std::string camera;
  const auto flush = [&]() {
    if (!tags.empty()) ekf_.Update(camera, tags);
    tags.clear();
  };
  for (const RunLog::MessageRef& ref : log.order) {
    switch (ref.type) {
      case RunLog::MessageType::kOdometry:
        flush();
        odometry = log.odometry[ref.index].pose_odom_robot;
        break;
      case RunLog::MessageType::kTruePose: {
        flush();
        const TruePose& truth = log.true_poses[ref.index];
        const Eigen::Vector2d position = truth.pose_map_robot.translation();
        const bool moved = first_frame_ || (position - last_true_position_).norm() > 1e-9;
        first_frame_ = false;
        last_true_position_ = position;
        frame_time = std::numeric_limits<double>::quiet_NaN();
        if (moved) {
          ekf_.Predict(last_odometry_, odometry);
          last_odometry_ = odometry;
          frame_time = truth.time_s;
        }
        break;
      }
      case RunLog::MessageType::kDetection: {
        const TargetDetection& d = log.detections[ref.index];
        if (d.time_s != frame_time) break;
        if (d.camera_id != camera) flush();
        camera = d.camera_id;
        tags.push_back({d.tag_id, d.corners_px});
        break;
      }
      case RunLog::MessageType::kLaser:
      case RunLog::MessageType::kImage:
        break;
    }
  }
  flush();
  // What was consumed is not kept (a trial drives thousands of metres).
  log.odometry.clear();
  log.detections.clear();
  log.true_poses.clear();
  log.scans.clear();
  log.order.clear();
}

void GraphTrial::DriveEdge(int to) {
  const PlaceGraph::Edge* edge = graph().FindEdge(node_, to);
  if (edge == nullptr) {
    throw InputError("graph trial: no edge from node " + std::to_string(node_) + " to node " +
                     std::to_string(to));
  }
  const Eigen::Vector2d goal = graph().nodes[static_cast<size_t>(to)];
  sim_.DrivePath({Waypoint{goal, std::nullopt}});
  ConsumeLog();
  distance_m_ += edge->length_m;
  ++edges_driven_;
  node_ = to;
  const bool new_node = !visited_[static_cast<size_t>(to)];
  visited_[static_cast<size_t>(to)] = true;
  LogStep(new_node);
}

void GraphTrial::DriveRoute(const std::vector<int>& route) {
  if (route.empty()) return;
  if (route.front() != node_) {
    throw InputError("graph trial: the route starts at node " + std::to_string(route.front()) +
                     ", the robot is at node " + std::to_string(node_));
  }
  for (size_t i = 1; i < route.size(); ++i) DriveEdge(route[i]);
}

double GraphTrial::RobotTrace() const { return ekf_.robot_covariance().trace(); }

double GraphTrial::MapSqrtTrace() const {
  double trace = 0.0;
  for (const std::string& id : ekf_.MappedCameraIds()) trace += ekf_.camera_covariance(id).trace();
  return std::sqrt(trace);
}

void GraphTrial::LogStep(bool new_node) {
  TrialStep s;
  s.step = static_cast<int>(steps_.size());
  s.node = node_;
  s.new_node = new_node;
  s.distance_m = distance_m_;
  s.robot_trace = RobotTrace();
  s.map_sqrt_trace = MapSqrtTrace();
  s.cameras_mapped = static_cast<int>(ekf_.MappedCameraIds().size());
  steps_.push_back(s);
}

TrialResult GraphTrial::Result() const {
  TrialResult r;
  r.distance_m = distance_m_;
  r.final_robot_trace = RobotTrace();
  r.final_map_sqrt_trace = MapSqrtTrace();
  r.nodes = graph().size();
  r.nodes_visited = num_visited();
  r.edges_driven = edges_driven_;
  r.ekf_updates = ekf_.num_updates();
  r.ekf_gated = ekf_.num_gated();
  double position_sum = 0.0, rotation_sum = 0.0;
  for (const CameraSpec& truth : world_->world.cameras) {
    CameraResult c;
    c.id = truth.id;
    c.mapped = ekf_.IsMapped(truth.id);
    if (c.mapped) {
      const camnet::Vector6d e =
          camnet::CameraPoseError(ekf_.camera_pose(truth.id), truth.pose_map_camera);
      c.position_error_m = e.head<3>().norm();
      c.rotation_error_deg = e.tail<3>().norm() * kRadToDeg;
      c.sqrt_trace = std::sqrt(ekf_.camera_covariance(truth.id).trace());
      ++r.cameras_mapped;
      position_sum += c.position_error_m;
      rotation_sum += c.rotation_error_deg;
      r.camera_position_error_max_m = std::max(r.camera_position_error_max_m, c.position_error_m);
    }
    r.cameras.push_back(c);
  }
  if (r.cameras_mapped > 0) {
    r.camera_position_error_mean_m = position_sum / r.cameras_mapped;
    r.camera_rotation_error_mean_deg = rotation_sum / r.cameras_mapped;
  }
  r.steps = steps_;
  return r;
}

}  // namespace sightline::exploration
