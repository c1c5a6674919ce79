#include "exploration/explorer/candidates.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>

namespace sightline::exploration {

const char* ActionKindName(ActionKind kind) {
  switch (kind) {
    case ActionKind::kExploration:
      return "exploration";
    case ActionKind::kPlaceRevisit:
      return "place_revisit";
    case ActionKind::kLoopClosing:
      return "loop_closing";
    case ActionKind::kCameraRevisit:
      return "camera_revisit";
    case ActionKind::kOrigin:
      return "origin";
  }
  return "?";
}

namespace {

// The reachable point closest to 'p' within 'radius_m' (on a grid of the
// costmap's resolution), if any.
std::optional<Eigen::Vector2d> NearestReachable(const ExplorationState& s, const Eigen::Vector2d& p,
                                                double radius_m) {
  if (s.field->Reachable(p)) return p;
  const double step = s.costmap->resolution_m();
  const int n = static_cast<int>(std::ceil(radius_m / step));
  std::optional<Eigen::Vector2d> best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int iy = -n; iy <= n; ++iy) {
    for (int ix = -n; ix <= n; ++ix) {
      const Eigen::Vector2d q = p + step * Eigen::Vector2d(ix, iy);
      const double d2 = (q - p).squaredNorm();
      if (d2 > radius_m * radius_m || d2 >= best_d2) continue;
      if (s.field->Reachable(q)) {
        best = q;
        best_d2 = d2;
      }
    }
  }
  return best;
}

}  // namespace

std::optional<CandidateAction> MakeAction(const ExplorationState& state, ActionKind kind,
                                          const std::string& label, const Eigen::Vector2d& goal,
                                          const CandidateOptions& options) {
  if (!state.field->Reachable(goal)) return std::nullopt;
  const std::optional<planning::GridPath> raw = state.field->PathTo(goal);
  if (!raw || raw->points.empty()) return std::nullopt;
  const planning::GridPath grid_path = planning::SmoothPath(*state.costmap, *raw);
  CandidateAction a;
  a.kind = kind;
  a.label = label;
  a.goal = goal;
  a.path = planning::ToPlannedPath(grid_path, options.path_spacing_m, state.robot.yaw);
  if (a.path.poses_map_robot.empty()) return std::nullopt;
  // The plan starts at the robot's estimated pose, not at its cell centre.
  a.path.poses_map_robot.front() = state.robot;
  a.length_m = a.path.LengthM();
  a.cost = state.field->CostTo(goal);
  return a;
}

Eigen::Vector2d CameraViewPoint(const MappedCameraView& camera, const CandidateOptions& options) {
  const Eigen::Vector3d c = camera.pose_map_camera.translation();
  const Eigen::Vector3d axis = camera.pose_map_camera.linear().col(2);  // optical axis (z forward)
  if (axis.z() < -1e-3) {
    const double t = (options.target_height_m - c.z()) / axis.z();
    const Eigen::Vector3d hit = c + t * axis;
    if (t > 0 && (hit - c).norm() < 0.8 * camera.max_range_m) return hit.head<2>();
  }
  Eigen::Vector2d dir = axis.head<2>();
  if (dir.norm() < 1e-6) return c.head<2>();
  return c.head<2>() + options.camera_view_distance_m * dir.normalized();
}

std::vector<CandidateAction> GenerateCandidates(const ExplorationState& state,
                                                const CandidateOptions& options,
                                                planning::UnreachableGoals* unreachable) {
  std::vector<CandidateAction> out;
  const Eigen::Vector2d robot = state.robot.translation();
  const auto far_enough = [&](const Eigen::Vector2d& g) {
    return (g - robot).norm() >= options.min_goal_distance_m;
  };

  // Exploration actions: larger frontiers first, so a small cluster next to
  // a larger one merges into it; then the cheapest max_exploration.
  std::vector<const planning::FrontierCluster*> fronts;
  for (const planning::FrontierCluster& f : state.frontiers) fronts.push_back(&f);
  std::stable_sort(fronts.begin(), fronts.end(),
                   [](const auto* a, const auto* b) { return a->size_m > b->size_m; });
  std::vector<CandidateAction> exploration;
  for (const planning::FrontierCluster* f : fronts) {
    if (unreachable != nullptr && unreachable->Contains(f->goal)) continue;
    if (std::any_of(exploration.begin(), exploration.end(), [&](const CandidateAction& a) {
          return (a.goal - f->goal).norm() < options.frontier_merge_m;
        })) {
      continue;
    }
    std::optional<CandidateAction> a = MakeAction(
        state, ActionKind::kExploration, "frontier " + std::to_string(f->id), f->goal, options);
    // No path on today's map is not remembered: the map grows (a door seen
    // from afar becomes free), and a frontier that is not offered cannot
    // make the robot oscillate. Goals the robot set out for and failed to
    // reach are remembered (Explorer::ReportUnreachable).
    if (!a) continue;
    a->frontier_id = f->id;
    a->frontier_size_m = f->size_m;
    // Arrive facing the frontier, so the laser looks into the unknown.
    const Eigen::Vector2d to = f->centroid - a->goal;
    if (to.norm() > 1e-3) {
      Pose2 face = a->path.poses_map_robot.back();
      face.yaw = std::atan2(to.y(), to.x());
      a->path.poses_map_robot.push_back(face);
    }
    exploration.push_back(std::move(*a));
  }
  std::stable_sort(
      exploration.begin(), exploration.end(),
      [](const CandidateAction& a, const CandidateAction& b) { return a.cost < b.cost; });
  if (static_cast<int>(exploration.size()) > options.max_exploration) {
    exploration.resize(static_cast<size_t>(std::max(0, options.max_exploration)));
  }
  for (CandidateAction& a : exploration) out.push_back(std::move(a));

  // Place re-visits along the trajectory, newest first.
  const std::vector<Pose2>& traj = state.trajectory;
  if (options.place_revisits && traj.size() >= 2) {
    double along = 0.0, next = options.revisit_first_m;
    for (size_t k = traj.size() - 1; k-- > 0;) {
      along += (traj[k + 1].translation() - traj[k].translation()).norm();
      if (along < next) continue;
      next *= std::max(1.1, options.revisit_growth);
      const Eigen::Vector2d g = traj[k].translation();
      if (!far_enough(g)) continue;
      const std::optional<Eigen::Vector2d> reach = NearestReachable(state, g, 0.5);
      if (!reach) continue;
      std::optional<CandidateAction> a = MakeAction(
          state, ActionKind::kPlaceRevisit,
          "revisit " + std::to_string(static_cast<int>(along)) + " m back", *reach, options);
      if (a) out.push_back(std::move(*a));
    }
  }

  // Loop closing: the trajectory graph (places every trajectory_graph_step_m,
  // joined in order and wherever two places lie within one step of each
  // other: the robot has been at both) against the map distance.
  if (options.loop_closing && traj.size() >= 2) {
    std::vector<Eigen::Vector2d> places{traj.front().translation()};
    for (const Pose2& p : traj) {
      if ((p.translation() - places.back()).norm() >= options.trajectory_graph_step_m) {
        places.push_back(p.translation());
      }
    }
    if ((robot - places.back()).norm() > 1e-9) places.push_back(robot);
    const size_t n = places.size();
    std::vector<std::vector<std::pair<size_t, double>>> adj(n);
    for (size_t i = 0; i + 1 < n; ++i) {
      const double d = (places[i + 1] - places[i]).norm();
      adj[i].push_back({i + 1, d});
      adj[i + 1].push_back({i, d});
    }
    const double join = 1.01 * options.trajectory_graph_step_m;
    for (size_t i = 0; i < n; ++i) {
      for (size_t j = i + 2; j < n; ++j) {
        const double d = (places[j] - places[i]).norm();
        if (d <= join) {
          adj[i].push_back({j, d});
          adj[j].push_back({i, d});
        }
      }
    }
    std::vector<double> dist(n, std::numeric_limits<double>::infinity());
    using Item = std::pair<double, size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
    dist[n - 1] = 0.0;
    open.push({0.0, n - 1});
    while (!open.empty()) {
      const auto [d, u] = open.top();
      open.pop();
      if (d > dist[u]) continue;
      for (const auto& [v, w] : adj[u]) {
        if (d + w < dist[v]) {
          dist[v] = d + w;
          open.push({dist[v], v});
        }
      }
    }
    struct Loop {
      double score;
      size_t place;
    };
    std::vector<Loop> loops;
    for (size_t i = 0; i + 1 < n; ++i) {
      if (!state.field->Reachable(places[i])) continue;
      const double map_d = state.field->LengthTo(places[i]);
      if (map_d > options.loop_max_distance_m || !far_enough(places[i])) continue;
      if (dist[i] > options.loop_ratio * map_d + options.loop_margin_m) {
        loops.push_back({dist[i] - map_d, i});
      }
    }
    std::sort(loops.begin(), loops.end(),
              [](const Loop& a, const Loop& b) { return a.score > b.score; });
    std::vector<Eigen::Vector2d> taken;
    for (const Loop& l : loops) {
      if (static_cast<int>(taken.size()) >= options.max_loop_candidates) break;
      const Eigen::Vector2d g = places[l.place];
      if (std::any_of(taken.begin(), taken.end(), [&](const Eigen::Vector2d& t) {
            return (t - g).norm() < options.loop_cluster_m;
          })) {
        continue;
      }
      std::optional<CandidateAction> a =
          MakeAction(state, ActionKind::kLoopClosing,
                     "loop closure (" + std::to_string(static_cast<int>(dist[l.place])) +
                         " m along the trajectory)",
                     g, options);
      if (a) {
        taken.push_back(g);
        out.push_back(std::move(*a));
      }
    }
  }

  // Camera re-visits, the cheapest max_camera_revisits.
  if (options.camera_revisits) {
    std::vector<CandidateAction> cams;
    for (const MappedCameraView& c : state.cameras) {
      const Eigen::Vector2d view = CameraViewPoint(c, options);
      if (!far_enough(view)) continue;
      const std::optional<Eigen::Vector2d> reach = NearestReachable(state, view, 1.0);
      if (!reach) continue;
      std::optional<CandidateAction> a =
          MakeAction(state, ActionKind::kCameraRevisit, "camera " + c.id, *reach, options);
      if (a) {
        a->camera_id = c.id;
        cams.push_back(std::move(*a));
      }
    }
    std::stable_sort(
        cams.begin(), cams.end(),
        [](const CandidateAction& a, const CandidateAction& b) { return a.cost < b.cost; });
    if (static_cast<int>(cams.size()) > options.max_camera_revisits) {
      cams.resize(static_cast<size_t>(std::max(0, options.max_camera_revisits)));
    }
    for (CandidateAction& a : cams) out.push_back(std::move(a));
  }

  if (options.origin && far_enough(state.start.translation())) {
    const std::optional<Eigen::Vector2d> reach =
        NearestReachable(state, state.start.translation(), 0.5);
    if (reach) {
      std::optional<CandidateAction> a =
          MakeAction(state, ActionKind::kOrigin, "origin", *reach, options);
      if (a) out.push_back(std::move(*a));
    }
  }
  return out;
}

}  // namespace sightline::exploration
