// Exploration strategies behind one interface. Each decision gets the
// candidate actions (candidates.h) and the beliefs; a strategy picks one or
// says exploration is done.
//  - infogain: E[U(a)] = E[I(a)] - alpha * cost(a), argmax (Stachniss et al.
//    2005, Eq. 21-22), E[I] summed over both filters through the Belief
//    interface (information_gain.h). While reachable unknown area is left
//    (an exploration action, optionally one expecting at least
//    min_exploration_gain_nats) and no action has a positive utility, the cheapest exploration
//    action (the cost weight adapted to trigger exploration, their Sec. V: its limit as the
//    weight grows); after max_consecutive_revisits non-exploration actions in a row, the
//    exploration action with the highest utility. Termination (Sec. V): once no
//    reachable unknown area is left, only pose-improving actions compete, and exploration ends when
//    none has a positive expected utility (or after max_final_actions of them).
//  - nearest-frontier: the cheapest exploration action (Yamauchi 1997).
//  - dfs: the most recently discovered frontier (depth first; Meger et al.
//    2008's depth-first baseline on a grid map).
//  - return-to-origin / return-to-nearest: an exploration action, then back to
//    the start / to the nearest mapped camera's view, alternately (Meger's
//    baselines that relocalize after every new place).
//  - astar: Meger's adaptive heuristic: the next frontier in breadth-first
//    (discovery) order, reached by the route through mapped camera views that
//    minimizes alpha*length/maxdist + (1-alpha)*trace(P)/maxuncert.
#ifndef SIGHTLINE_EXPLORATION_EXPLORER_STRATEGIES_H_
#define SIGHTLINE_EXPLORATION_EXPLORER_STRATEGIES_H_

#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "estimation/belief/belief.h"
#include "estimation/camnet/camera_network_ekf.h"
#include "estimation/geometry/random.h"
#include "exploration/explorer/candidates.h"

namespace sightline::exploration {

struct StrategyOptions {
  double alpha = 0.5;  // infogain: nats per unit of path cost; astar: Meger's alpha in [0, 1]
  int gain_samples = 1;
  int threads = 0;  // candidate evaluation; <= 0: all cores
  int max_final_actions = 3;
  // infogain: while unknown area is left, at most this many non-exploration
  // actions in a row; then the best exploration action. Predicted
  // relocalization gains need not come true (a filter that lost track
  // predicts a gain for every revisit): hospital, seed 2, the robot drove
  // 1000 m of 8 m place revisits after its RBPF diverged.
  int max_consecutive_revisits = 3;
  // infogain: an exploration action counts as reachable unknown area when
  // it expects at least this much information (nats). Default: every
  // reachable frontier does (Sec. V); one whose unknown cells cannot be seen
  // is dropped once the robot stood at its goal without moving (the loop
  // reports it unreachable).
  double min_exploration_gain_nats = -std::numeric_limits<double>::infinity();
  double frontier_match_m = 1.5;  // a frontier keeps its discovery order within this
};

struct Decision {
  bool done = false;
  // Done because the robot is boxed in (no action reachable from where it
  // stands, even planned with the bare robot radius), not because the
  // strategy finished.
  bool stuck = false;
  // Planned with less than the robot's radius (a recovery: the estimate put
  // the robot next to a wall). The plan may graze what the robot cannot
  // pass, so a failure to follow it says nothing about its goal.
  bool below_robot_radius = false;
  std::string reason;  // why this action, or why exploration ended
  std::vector<CandidateAction> candidates;
  int chosen = -1;  // index into candidates
  double seconds = 0.0;
  const CandidateAction* choice() const {
    return chosen >= 0 ? &candidates[static_cast<size_t>(chosen)] : nullptr;
  }
};

struct DecisionContext {
  const ExplorationState* state = nullptr;
  std::vector<CandidateAction> candidates;
  std::vector<const Belief*> beliefs;             // the filters, for E[I]
  const camnet::CameraNetworkEkf* ekf = nullptr;  // astar's route uncertainty
  Rng rng{1};
};

class Strategy {
 public:
  virtual ~Strategy() = default;
  virtual std::string Name() const = 0;
  virtual Decision Decide(DecisionContext& context) = 0;
};

// Throws InputError for an unknown name (the message lists the valid ones).
std::unique_ptr<Strategy> MakeStrategy(const std::string& name, const StrategyOptions& options);
std::vector<std::string> StrategyNames();
// The alpha a strategy runs with when none is given. infogain: 0.25 nats per
// metre; over eight hospital seeds it ended with a lower mean map and camera
// error than nearest-frontier at comparable distance, where 0.5 was worse on
// every seed (tools/bench/results/exploration.md), and the paper's scenarios
// choose as the paper does at 0.25, not at 0.5 (scenarios_test.cc). astar:
// Meger's middle alpha, 0.5. The others ignore it.
double DefaultAlpha(const std::string& strategy);

// E[I] and utility (gain - alpha * cost) of every candidate, in parallel;
// deterministic for the context's rng whatever the thread count.
void EvaluateCandidates(DecisionContext& context, const StrategyOptions& options,
                        std::vector<CandidateAction>* candidates);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_EXPLORER_STRATEGIES_H_
