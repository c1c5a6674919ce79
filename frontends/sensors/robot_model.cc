#include "frontends/sensors/robot_model.h"

namespace sightline {

const TargetTag* TargetModel::FindTag(int id) const {
  for (const TargetTag& t : tags)
    if (t.id == id) return &t;
  return nullptr;
}

std::array<Eigen::Vector3d, 4> TargetModel::TagCornersInTag(double size_m) {
  const double h = 0.5 * size_m;
  return {Eigen::Vector3d(-h, h, 0), Eigen::Vector3d(h, h, 0), Eigen::Vector3d(h, -h, 0),
          Eigen::Vector3d(-h, -h, 0)};
}

std::array<Eigen::Vector3d, 4> TargetModel::TagCornersInRobot(const TargetTag& tag) const {
  std::array<Eigen::Vector3d, 4> out = TagCornersInTag(tag.size_m);
  for (auto& p : out) p = tag.pose_robot_tag * p;
  return out;
}

}  // namespace sightline
