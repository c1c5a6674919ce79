#include "exploration/explorer/strategies.h"

#include <algorithm>
#include <limits>

#include "estimation/geometry/error.h"
#include "estimation/geometry/parallel.h"
#include "exploration/graph/meger_astar.h"

namespace sightline::exploration {

void EvaluateCandidates(DecisionContext& context, const StrategyOptions& options,
                        std::vector<CandidateAction>* candidates) {
  std::vector<double> now;
  for (const Belief* b : context.beliefs) now.push_back(b->Entropy());
  const Rng base = context.rng.Fork(0x9a1);
  ParallelFor(static_cast<int>(candidates->size()), options.threads, [&](int i) {
    CandidateAction& a = (*candidates)[static_cast<size_t>(i)];
    a.gain = ExpectedInformationGain(context.beliefs, now, a.path, options.gain_samples,
                                     base.Fork(static_cast<uint64_t>(i)));
    a.utility = a.gain->total_nats - options.alpha * a.cost;
  });
}

namespace {

int Cheapest(const std::vector<CandidateAction>& c, ActionKind kind) {
  int best = -1;
  for (size_t i = 0; i < c.size(); ++i) {
    if (c[i].kind != kind) continue;
    if (best < 0 || c[i].cost < c[static_cast<size_t>(best)].cost) best = static_cast<int>(i);
  }
  return best;
}

bool HasKind(const std::vector<CandidateAction>& c, ActionKind kind) {
  return std::any_of(c.begin(), c.end(), [&](const CandidateAction& a) { return a.kind == kind; });
}

Decision Done(DecisionContext& ctx, const std::string& why) {
  Decision d;
  d.done = true;
  d.reason = why;
  d.candidates = std::move(ctx.candidates);
  return d;
}

Decision Choose(DecisionContext& ctx, int index, const std::string& why) {
  Decision d;
  d.candidates = std::move(ctx.candidates);
  d.chosen = index;
  d.reason = why;
  return d;
}

// Remembers the order in which frontiers were first seen (a frontier keeps
// its birth while some cluster stays within 'match_m' of where it was).
class FrontierOrder {
 public:
  explicit FrontierOrder(double match_m) : match_m_(match_m) {}
  // Birth index of each exploration candidate (-1 for other kinds).
  std::vector<int64_t> Update(const std::vector<CandidateAction>& c) {
    std::vector<Known> next;
    std::vector<int64_t> birth(c.size(), -1);
    for (size_t i = 0; i < c.size(); ++i) {
      if (c[i].kind != ActionKind::kExploration) continue;
      int64_t b = -1;
      double best = match_m_;
      for (const Known& k : known_) {
        const double d = (k.where - c[i].goal).norm();
        if (d < best) {
          best = d;
          b = k.birth;
        }
      }
      if (b < 0) b = next_birth_++;
      birth[i] = b;
      next.push_back({c[i].goal, b});
    }
    known_ = std::move(next);
    return birth;
  }

 private:
  struct Known {
    Eigen::Vector2d where;
    int64_t birth;
  };
  double match_m_;
  std::vector<Known> known_;
  int64_t next_birth_ = 0;
};

// The exploration candidate discovered last (ties: the cheapest), or -1.
int NewestFrontier(const std::vector<CandidateAction>& c, const std::vector<int64_t>& birth) {
  int best = -1;
  for (size_t i = 0; i < c.size(); ++i) {
    if (birth[i] < 0) continue;
    const size_t b = static_cast<size_t>(best);
    if (best < 0 || birth[i] > birth[b] || (birth[i] == birth[b] && c[i].cost < c[b].cost)) {
      best = static_cast<int>(i);
    }
  }
  return best;
}

class InfoGainStrategy final : public Strategy {
 public:
  explicit InfoGainStrategy(const StrategyOptions& o) : options_(o) {}
  std::string Name() const override { return "infogain"; }
  Decision Decide(DecisionContext& ctx) override {
    if (ctx.candidates.empty()) return Done(ctx, "no reachable action");
    if (!HasKind(ctx.candidates, ActionKind::kExploration) &&
        final_actions_ >= options_.max_final_actions) {
      return Done(ctx, "no reachable unknown area left; " + std::to_string(final_actions_) +
                           " relocalization actions done");
    }
    EvaluateCandidates(ctx, options_, &ctx.candidates);
    const std::vector<CandidateAction>& c = ctx.candidates;
    // The best action overall, the best exploration action (reachable
    // unknown area, Sec. V; optionally only one expecting at least
    // min_exploration_gain_nats) and the best of the others.
    int best = -1, best_exploration = -1, cheapest_exploration = -1, best_final = -1;
    for (size_t i = 0; i < c.size(); ++i) {
      const int k = static_cast<int>(i);
      const auto better = [&](int other) {
        return other < 0 || c[i].utility > c[static_cast<size_t>(other)].utility;
      };
      const bool exploration = c[i].kind == ActionKind::kExploration;
      if (exploration && c[i].gain->total_nats < options_.min_exploration_gain_nats) continue;
      if (better(best)) best = k;
      if (exploration && better(best_exploration)) best_exploration = k;
      if (exploration && (cheapest_exploration < 0 ||
                          c[i].cost < c[static_cast<size_t>(cheapest_exploration)].cost)) {
        cheapest_exploration = k;
      }
      if (!exploration && better(best_final)) best_final = k;
    }
    if (best_exploration >= 0) {
      const CandidateAction& b = c[static_cast<size_t>(best)];
      const bool worth_it = b.utility > 0.0;
      const bool relocalization = b.kind != ActionKind::kExploration;
      if (worth_it &&
          (!relocalization || consecutive_revisits_ < options_.max_consecutive_revisits)) {
        consecutive_revisits_ = relocalization ? consecutive_revisits_ + 1 : 0;
        return Choose(ctx, best, "highest expected utility");
      }
      consecutive_revisits_ = 0;
      if (worth_it) {
        // Too many relocalization actions in a row: the exploration action
        // with the highest expected utility (its gain is worth its cost or
        // nearly so).
        return Choose(ctx, best_exploration,
                      std::to_string(options_.max_consecutive_revisits) +
                          " relocalization actions in a row while unknown area is left: the "
                          "best exploration action");
      }
      // Nothing is worth its cost at this alpha, but unknown area is left.
      // Stachniss et al. adapt the weight of the cost to trigger exploration
      // (Sec. V, below Eq. 21) without saying which way. Here: the cheapest
      // exploration action, the limit of Eq. 21 as the cost weight grows
      // (Yamauchi's nearest frontier). Once no gain covers its cost, the
      // largest predicted gains were the least reliable: taking the highest
      // utility at this alpha drove the hospital runs (session 5, seed 1) on
      // 30-40 m trips that predicted 10-30 nats, realized 0.2-0.7 nats of map
      // entropy and 0.01-0.1 % of the area, in a tail of 800 m for the last
      // 5 % of the area.
      return Choose(ctx, cheapest_exploration,
                    "no action worth its cost (best expected utility " + std::to_string(b.utility) +
                        "); unknown area left: the nearest frontier");
    }
    // Sec. V: with the map complete only the pose uncertainty can still
    // improve; those actions compete, and a bounded number of them run.
    if (final_actions_ >= options_.max_final_actions) {
      return Done(ctx, "no reachable unknown area left; " + std::to_string(final_actions_) +
                           " relocalization actions done");
    }
    if (best_final < 0 || c[static_cast<size_t>(best_final)].utility <= 0.0) {
      return Done(
          ctx,
          "no reachable unknown area left and no action improves the pose uncertainty "
          "(best expected utility " +
              std::to_string(best_final < 0 ? 0.0 : c[static_cast<size_t>(best_final)].utility) +
              ")");
    }
    ++final_actions_;
    return Choose(ctx, best_final, "no reachable unknown area left: highest expected utility");
  }

 private:
  StrategyOptions options_;
  int final_actions_ = 0;
  int consecutive_revisits_ = 0;  // non-exploration choices since the last exploration one
};

class NearestFrontierStrategy final : public Strategy {
 public:
  std::string Name() const override { return "nearest-frontier"; }
  Decision Decide(DecisionContext& ctx) override {
    const int i = Cheapest(ctx.candidates, ActionKind::kExploration);
    if (i < 0) return Done(ctx, "no reachable frontier left");
    return Choose(ctx, i, "nearest frontier");
  }
};

class DepthFirstStrategy final : public Strategy {
 public:
  explicit DepthFirstStrategy(const StrategyOptions& o) : order_(o.frontier_match_m) {}
  std::string Name() const override { return "dfs"; }
  Decision Decide(DecisionContext& ctx) override {
    const std::vector<int64_t> birth = order_.Update(ctx.candidates);
    const int best = NewestFrontier(ctx.candidates, birth);
    if (best < 0) return Done(ctx, "no reachable frontier left");
    return Choose(ctx, best, "most recently discovered frontier (depth first)");
  }

 private:
  FrontierOrder order_;
};

// Exploration, then a relocalization trip, alternately.
class ReturnStrategy final : public Strategy {
 public:
  ReturnStrategy(bool to_origin, const StrategyOptions& o)
      : to_origin_(to_origin), order_(o.frontier_match_m) {}
  std::string Name() const override {
    return to_origin_ ? "return-to-origin" : "return-to-nearest";
  }
  Decision Decide(DecisionContext& ctx) override {
    const std::vector<int64_t> birth = order_.Update(ctx.candidates);
    if (!returning_) {
      const int best = NewestFrontier(ctx.candidates, birth);
      if (best < 0) return Done(ctx, "no reachable frontier left");
      returning_ = true;
      return Choose(ctx, best, "next frontier (depth first)");
    }
    returning_ = false;
    const int back = to_origin_ ? Cheapest(ctx.candidates, ActionKind::kOrigin)
                                : Cheapest(ctx.candidates, ActionKind::kCameraRevisit);
    if (back < 0) return Decide(ctx);  // already there (or no camera mapped yet)
    return Choose(ctx, back, to_origin_ ? "return to the origin" : "return to the nearest camera");
  }

 private:
  bool to_origin_;
  bool returning_ = false;
  FrontierOrder order_;
};

// Meger et al. 2008, Sec. IV on a grid map: the next frontier in
// breadth-first (discovery) order, and the route to it through the views of
// the mapped cameras that minimizes alpha*length/maxdist +
// (1-alpha)*trace(P)/maxuncert (MegerAStar over a place graph whose edges
// are grid paths). maxdist and maxuncert normalize by the direct route: its
// length (x2, the longest detour considered sensible) and the robot
// covariance trace at its end.
class MegerAStarStrategy final : public Strategy {
 public:
  explicit MegerAStarStrategy(const StrategyOptions& o) : options_(o), order_(o.frontier_match_m) {}
  std::string Name() const override { return "astar"; }
  Decision Decide(DecisionContext& ctx) override {
    const std::vector<int64_t> birth = order_.Update(ctx.candidates);
    int target = -1;
    for (size_t i = 0; i < ctx.candidates.size(); ++i) {
      if (birth[i] < 0) continue;
      if (target < 0 || birth[i] < birth[static_cast<size_t>(target)]) target = static_cast<int>(i);
    }
    if (target < 0) return Done(ctx, "no reachable frontier left");
    const CandidateAction& goal = ctx.candidates[static_cast<size_t>(target)];
    if (ctx.ekf == nullptr || ctx.state == nullptr || ctx.state->cameras.empty()) {
      return Choose(ctx, target, "oldest frontier (breadth first), direct: no camera mapped yet");
    }
    const ExplorationState& st = *ctx.state;
    // Place graph: 0 = robot, 1 = the frontier goal, 2.. = camera views.
    PlaceGraph graph;
    graph.nodes = {st.robot.translation(), goal.goal};
    CandidateOptions copt;
    for (const MappedCameraView& c : st.cameras) {
      const Eigen::Vector2d v = CameraViewPoint(c, copt);
      const auto cell = st.costmap->NearestTraversable(v, 1.0);
      if (!cell || !st.field->Reachable(st.costmap->CellCenter(*cell))) continue;
      graph.nodes.push_back(st.costmap->CellCenter(*cell));
    }
    const int n = graph.size();
    graph.edges.assign(static_cast<size_t>(n), {});
    const auto add = [&](int a, int b, const planning::GridPath& gp) {
      PlaceGraph::Edge e;
      e.to = b;
      e.length_m = gp.length_m;
      e.path = planning::ToPlannedPath(gp, 0.25, 0.0);
      graph.edges[static_cast<size_t>(a)].push_back(e);
      planning::GridPath back = gp;
      std::reverse(back.points.begin(), back.points.end());
      PlaceGraph::Edge r;
      r.to = a;
      r.length_m = gp.length_m;
      r.path = planning::ToPlannedPath(back, 0.25, 0.0);
      graph.edges[static_cast<size_t>(b)].push_back(r);
    };
    for (int a = 0; a < n; ++a) {
      for (int b = a + 1; b < n; ++b) {
        std::optional<planning::GridPath> gp;
        if (a == 0) {
          gp = st.field->PathTo(graph.nodes[static_cast<size_t>(b)]);
        } else {
          gp = planning::PlanPath(*st.costmap, graph.nodes[static_cast<size_t>(a)],
                                  graph.nodes[static_cast<size_t>(b)]);
        }
        if (gp) add(a, b, planning::SmoothPath(*st.costmap, *gp));
      }
    }
    const EkfRouteUncertainty initial(*ctx.ekf);
    const Route direct = ShortestRoute(graph, 0, 1);
    if (!direct.found) return Choose(ctx, target, "oldest frontier (breadth first), direct");
    MegerCostOptions cost;
    cost.alpha = std::clamp(options_.alpha, 0.0, 1.0);
    cost.max_distance_m = std::max(1.0, 2.0 * direct.length_m);
    cost.max_uncertainty = std::max(1e-6, TraceAlongRoute(graph, direct.nodes, initial));
    MegerSearchOptions search;
    search.max_traversals = 200;
    const Route route = MegerAStar(graph, 0, 1, initial, cost, search);
    if (!route.found || route.nodes.size() <= 2) {
      return Choose(ctx, target, "oldest frontier (breadth first), direct route is the best");
    }
    // The composed route as one action.
    CandidateAction a = goal;
    a.kind = ActionKind::kExploration;
    a.path.poses_map_robot.clear();
    for (size_t k = 0; k + 1 < route.nodes.size(); ++k) {
      const PlaceGraph::Edge* e = graph.FindEdge(route.nodes[k], route.nodes[k + 1]);
      if (e == nullptr) return Choose(ctx, target, "oldest frontier (breadth first), direct");
      auto& poses = a.path.poses_map_robot;
      poses.insert(poses.end(), e->path.poses_map_robot.begin() + (poses.empty() ? 0 : 1),
                   e->path.poses_map_robot.end());
    }
    a.path.poses_map_robot.front() = st.robot;
    a.length_m = a.path.LengthM();
    a.cost = route.length_m;
    a.label = goal.label + " via " + std::to_string(route.nodes.size() - 2) + " camera view(s)";
    ctx.candidates.push_back(a);
    return Choose(ctx, static_cast<int>(ctx.candidates.size()) - 1,
                  "oldest frontier (breadth first) by Meger's A* route");
  }

 private:
  StrategyOptions options_;
  FrontierOrder order_;
};

}  // namespace

std::vector<std::string> StrategyNames() {
  return {"infogain", "astar", "dfs", "return-to-origin", "return-to-nearest", "nearest-frontier"};
}

double DefaultAlpha(const std::string& strategy) { return strategy == "infogain" ? 0.25 : 0.5; }

std::unique_ptr<Strategy> MakeStrategy(const std::string& name, const StrategyOptions& options) {
  if (name == "infogain") return std::make_unique<InfoGainStrategy>(options);
  if (name == "nearest-frontier") return std::make_unique<NearestFrontierStrategy>();
  if (name == "astar") return std::make_unique<MegerAStarStrategy>(options);
  if (name == "dfs") return std::make_unique<DepthFirstStrategy>(options);
  if (name == "return-to-origin") return std::make_unique<ReturnStrategy>(true, options);
  if (name == "return-to-nearest") return std::make_unique<ReturnStrategy>(false, options);
  std::string valid;
  for (const std::string& n : StrategyNames()) valid += (valid.empty() ? "" : ", ") + n;
  throw InputError("unknown strategy '" + name + "' (valid: " + valid + ")");
}

}  // namespace sightline::exploration
