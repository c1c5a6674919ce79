// Goals the robot failed to reach: it set out for them and gave up on the
// way (or did not move at all). An explorer that skips goals within radius_m of one of
// these never oscillates between two unreachable frontiers (try A, fail, try
// B, fail, try A again ...): each is tried once, then left alone.
#ifndef SIGHTLINE_EXPLORATION_PLANNING_UNREACHABLE_GOALS_H_
#define SIGHTLINE_EXPLORATION_PLANNING_UNREACHABLE_GOALS_H_

#include <Eigen/Core>
#include <vector>

namespace sightline::planning {

class UnreachableGoals {
 public:
  // Throws InputError for a negative or non-finite radius.
  explicit UnreachableGoals(double radius_m = 0.5);

  // Ignores non-finite points.
  void Add(const Eigen::Vector2d& goal_m);
  // True when 'p_m' lies within radius_m of a remembered goal.
  bool Contains(const Eigen::Vector2d& p_m) const;
  void Clear() { goals_.clear(); }

  double radius_m() const { return radius_m_; }
  size_t size() const { return goals_.size(); }
  const std::vector<Eigen::Vector2d>& goals() const { return goals_; }

 private:
  double radius_m_;
  std::vector<Eigen::Vector2d> goals_;
};

}  // namespace sightline::planning

#endif  // SIGHTLINE_EXPLORATION_PLANNING_UNREACHABLE_GOALS_H_
