// The infogain strategy's choice rules on candidates with known gains (a
// belief whose predicted gain depends only on where a path ends).
#include "exploration/explorer/strategies.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

namespace sightline::exploration {
namespace {

// Entropy drops by gains[x of the path's end] when a path is integrated.
class EndPointBelief final : public Belief {
 public:
  EndPointBelief(double entropy, std::map<int, double> gains)
      : entropy_(entropy), gains_(std::move(gains)) {}
  std::string Name() const override { return "end point"; }
  double Entropy() const override { return entropy_; }
  std::unique_ptr<Belief> Clone() const override { return std::make_unique<EndPointBelief>(*this); }
  void IntegratePredictedObservations(const PlannedPath& path, Rng&) override {
    const int x = static_cast<int>(std::lround(path.poses_map_robot.back().x));
    entropy_ -= gains_.at(x);
  }

 private:
  double entropy_;
  std::map<int, double> gains_;
};

CandidateAction Action(ActionKind kind, int x, double cost) {
  CandidateAction a;
  a.kind = kind;
  a.label = "to x " + std::to_string(x);
  a.goal = Eigen::Vector2d(x, 0.0);
  a.path.poses_map_robot = {Pose2(0.0, 0.0, 0.0), Pose2(x, 0.0, 0.0)};
  a.length_m = x;
  a.cost = cost;
  return a;
}

Decision Decide(const EndPointBelief& belief, std::vector<CandidateAction> candidates,
                Strategy* strategy) {
  DecisionContext ctx;
  ctx.candidates = std::move(candidates);
  ctx.beliefs = {&belief};
  return strategy->Decide(ctx);
}

TEST(InfoGainStrategy, TakesTheHighestUtilityAndTheNearestFrontierWhenNothingIsWorthIt) {
  StrategyOptions o;
  o.alpha = 0.5;
  o.threads = 1;
  std::unique_ptr<Strategy> s = MakeStrategy("infogain", o);
  // Worth it: gain 10 for cost 4 (utility 8) beats gain 1 for cost 1 (0.5).
  const EndPointBelief worth(100.0, {{1, 1.0}, {4, 10.0}, {60, 20.0}});
  Decision d =
      Decide(worth,
             {Action(ActionKind::kExploration, 1, 1.0), Action(ActionKind::kExploration, 4, 4.0),
              Action(ActionKind::kExploration, 60, 60.0)},
             s.get());
  ASSERT_FALSE(d.done);
  EXPECT_EQ(d.choice()->goal.x(), 4.0);
  EXPECT_NEAR(d.choice()->utility, 8.0, 1e-12);
  // Nothing worth its cost: the far frontier has the highest utility
  // (29.8 - 30 = -0.2, against 0.1 - 1 = -0.9 and 0.2 - 2 = -1.8), but the
  // nearest is taken.
  const EndPointBelief none(100.0, {{2, 0.1}, {3, 0.2}, {60, 29.8}});
  d = Decide(none,
             {Action(ActionKind::kExploration, 3, 4.0), Action(ActionKind::kExploration, 2, 2.0),
              Action(ActionKind::kExploration, 60, 60.0)},
             s.get());
  ASSERT_FALSE(d.done);
  EXPECT_EQ(d.choice()->goal.x(), 2.0);
  EXPECT_NEAR(d.candidates[2].utility, -0.2, 1e-12);
  EXPECT_NE(d.reason.find("nearest frontier"), std::string::npos) << d.reason;
  // No exploration action left and no revisit worth its cost: done.
  const EndPointBelief revisit(100.0, {{5, 1.0}});
  d = Decide(revisit, {Action(ActionKind::kPlaceRevisit, 5, 5.0)}, s.get());
  EXPECT_TRUE(d.done);
}

}  // namespace
}  // namespace sightline::exploration
