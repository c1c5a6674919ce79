#include "exploration/planning/unreachable_goals.h"

#include <cmath>

#include "estimation/geometry/error.h"

namespace sightline::planning {

UnreachableGoals::UnreachableGoals(double radius_m) : radius_m_(radius_m) {
  if (!(radius_m >= 0.0) || !std::isfinite(radius_m)) {
    throw InputError("unreachable goals: radius_m must be >= 0 and finite");
  }
}

void UnreachableGoals::Add(const Eigen::Vector2d& goal_m) {
  if (goal_m.allFinite()) goals_.push_back(goal_m);
}

bool UnreachableGoals::Contains(const Eigen::Vector2d& p_m) const {
  for (const Eigen::Vector2d& g : goals_) {
    if ((g - p_m).squaredNorm() <= radius_m_ * radius_m_) return true;
  }
  return false;
}

}  // namespace sightline::planning
