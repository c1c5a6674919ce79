// The exploration loop configured from a world file, shared by
// `sightline explore` and the exploration report suites (strategies,
// stachniss2005), so a trial of a report is exactly an `explore` run.
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_EXPLORE_SETUP_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_EXPLORE_SETUP_H_

#include <vector>

#include "estimation/camnet/camera_network_ekf.h"
#include "exploration/explorer/explorer.h"
#include "frontends/sensors/world.h"

namespace sightline::cli {

// The filters' sensor models and the costmap's robot radius from the world.
inline void ConfigureExplorerForWorld(const World& world, exploration::ExplorerOptions* o) {
  o->ekf.pixel_noise_stddev_px = world.pixel_noise_stddev_px;
  o->ekf.odometry_noise = world.odometry_noise;
  o->costmap.robot_radius_m = world.robot_radius_m + 0.05;
}

// The world's cameras as the network EKF knows them (ids, intrinsics,
// detection range; their poses are what it estimates).
inline std::vector<camnet::NetworkCamera> NetworkCameras(const World& world) {
  std::vector<camnet::NetworkCamera> cameras;
  for (const CameraSpec& c : world.cameras) {
    camnet::NetworkCamera n;
    n.id = c.id;
    n.intrinsics = c.intrinsics;
    n.max_detection_range_m = c.max_detection_range_m;
    cameras.push_back(n);
  }
  return cameras;
}

}  // namespace sightline::cli

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_EXPLORE_SETUP_H_
