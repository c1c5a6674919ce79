// The exploration loop configured from a world file, shared by
// `sightline explore` and the exploration report suites (strategies,
// stachniss2005), so a trial of a report is exactly an `explore` run.
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_EXPLORE_SETUP_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_EXPLORE_SETUP_H_

#include <nlohmann/json.hpp>
#include <vector>

#include "estimation/camnet/camera_network_ekf.h"
#include "estimation/laser_graph/laser_graph.h"
#include "exploration/explorer/explorer.h"
#include "frontends/sensors/world.h"

namespace sightline::cli {

// Sensitivity overrides, applied before ConfigureExplorerForWorld: a laser
// range (> 0; else the world's) and a factor on the odometry noise of the
// simulated robot (and so of the EKF's wheel odometry) and of the RBPF's
// motion model.
inline void ApplySensorOverrides(double laser_range_m, double odometry_noise_scale, World* world,
                                 exploration::ExplorerOptions* o) {
  if (laser_range_m > 0.0) world->laser.max_range_m = laser_range_m;
  for (double& a : world->odometry_noise.alphas) a *= odometry_noise_scale;
  for (double& a : o->rbpf.motion_alphas) a *= odometry_noise_scale;
}

// The filters' sensor models and the costmap's robot radius from the world.
inline void ConfigureExplorerForWorld(const World& world, exploration::ExplorerOptions* o) {
  exploration::ConfigureForWorld(world, o);
}

// The world's cameras as the network EKF knows them.
inline std::vector<camnet::NetworkCamera> NetworkCameras(const World& world) {
  return exploration::NetworkCamerasOf(world);
}

// The back end's loop-closure counts, as summary.json's laser_graph block
// and laser_graph_replay print them ('attempts' is the sum of the others
// but 'agreed', which counts the accepted closures the filter had already
// made).
inline nlohmann::json LaserGraphCounts(const laser_graph::LaserGraphResult& g) {
  return {{"slips", g.slips.size()},
          {"slips_kept", g.slips_kept},
          {"slip_through_wall_before", g.slip_through_wall_before},
          {"slip_through_wall_after", g.slip_through_wall_after},
          {"attempts", g.attempts},
          {"accepted", g.accepted},
          {"agreed", g.agreed},
          {"refused_score", g.refused_score},
          {"refused_ambiguous", g.refused_ambiguous},
          {"refused_reciprocal", g.refused_reciprocal},
          {"refused_unsupported", g.refused_unsupported},
          {"rejected_inconsistent", g.rejected_inconsistent}};
}

}  // namespace sightline::cli

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_EXPLORE_SETUP_H_
