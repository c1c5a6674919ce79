// A point a driven path passes through (simulator commands, planned paths).
#ifndef SIGHTLINE_FRONTENDS_SENSORS_WAYPOINT_H_
#define SIGHTLINE_FRONTENDS_SENSORS_WAYPOINT_H_

#include <Eigen/Core>
#include <optional>

namespace sightline {

struct Waypoint {
  Eigen::Vector2d position_m = Eigen::Vector2d::Zero();  // map frame
  std::optional<double> yaw_rad;                         // turn to this heading on arrival, if set
};

}  // namespace sightline

#endif  // SIGHTLINE_FRONTENDS_SENSORS_WAYPOINT_H_
