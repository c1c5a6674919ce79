// The idealized camera networks of Meger, Rekleitis & Dudek 2008, Sec. V-B:
// camera nodes sampled uniformly over free space "with approximately the
// same density as the hallway setup", each hosting a camera, joined by
// (a) every pair (fully connected: free space without obstacles, Fig. 5a),
// (b) a Delaunay triangulation (planar, the robot passes through a sequence
//     of nodes, Fig. 5b), or
// (c) "hospital graphs": nodes sampled in a real hospital floor plan, joined
//     by the triangulation's edges between mutually visible nodes (Fig. 5c).
// A GraphWorld is also a simulator World (frontends/sensors/world.h): the
// map, the cameras (one per node, looking at its node), the robot target and
// the noise models, so the project's simulator drives it.
#ifndef SIGHTLINE_EXPLORATION_GRAPH_GRAPH_WORLD_H_
#define SIGHTLINE_EXPLORATION_GRAPH_GRAPH_WORLD_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "exploration/graph/meger_astar.h"
#include "frontends/sensors/world.h"

namespace sightline::exploration {

enum class GraphKind { kComplete, kDelaunay, kHospital };
const char* GraphKindName(GraphKind kind);

// The paper gives its setup only in words (the hallway: seven cameras over
// an environment some 50 m across; camera heights and distances "the
// averages of the hallway tests", not stated), so the numbers below are the
// project's: the density of seven cameras along a 50 m hallway, the shipped
// hospital world's camera mounts and pixel noise (data/worlds/hospital/
// world.yaml), and a larger target and better odometry (below).
struct GraphWorldOptions {
  GraphKind kind = GraphKind::kDelaunay;
  int num_nodes = 10;
  // Free space per node: seven cameras ~7 m apart along a hallway, one per
  // 7 m x 7 m of floor.
  double area_per_node_m2 = 50.0;
  // Nodes closer than this are resampled (two cameras on one spot).
  double min_separation_m = 2.0;
  double map_resolution_m = 0.1;  // the generated free-space maps
  // Each camera hangs 'camera_height_m' up, 'camera_offset_m' from its node
  // (in a random direction with a free line of sight), looking at the point
  // 'look_at_height_m' above the node: the target's tags are then ~3.2 m
  // away, 6 deg below the optical axis of a 640 x 480, 70 deg camera.
  double camera_height_m = 2.6;
  double camera_offset_m = 2.5;
  double look_at_height_m = 1.0;
  double camera_range_m = 5.0;
  // The target: 'target_faces' tags of 'tag_size_m' around a mast,
  // 'tag_height_m' up. Eight faces, so that at least two tags face any
  // camera within the 75 deg viewing limit (a camera then adds itself to the
  // EKF from a single frame, camera_network_ekf.h min_tags_for_initialization).
  int target_faces = 8;
  double tag_size_m = 0.25;
  double tag_height_m = 0.6;
  double robot_radius_m = 0.25;
  // Odometry is read once per turn on the spot and every 'odometry_step_m'
  // of a straight drive (graph_trial.h): the edges' paths carry a pose at
  // each reading, so the planner predicts the same increments.
  double odometry_step_m = 5.0;
  // Odometry noise per increment (Probabilistic Robotics Table 5.6): 1 % of
  // the distance (5 cm per 5 m step), 0.6 deg of heading per 5 m step, 0.5 %
  // of a turn, 1 cm per half turn: a good wheel base, better than the
  // hospital world's 1.7 % and 2.9 deg per 5 m. The EKF's updates from tag
  // corners are linearized, and a robot that comes back to a camera a metre
  // off its estimate is not reliably relocalized: measured on 35-node graphs
  // at the hospital world's noise, return-to-origin's updates were often
  // gated (157 of 344 on a Delaunay graph), and without the gate the map
  // stayed metres off. Variances add per increment, so they grow linearly
  // with the distance driven, as for independent errors per step.
  OdometryNoise odometry_noise{{2.5e-5, 2e-6, 1e-4, 1e-5}};
  double pixel_noise_stddev_px = 0.5;
  // Sampling attempts (node sets, camera mounts) before giving up.
  int max_attempts = 200;
  bool IsValid(std::string* why) const;
};

struct GraphWorld {
  GraphKind kind = GraphKind::kDelaunay;
  uint64_t seed = 0;
  PlaceGraph graph;              // node i hosts world.cameras[i]; node 0 is the origin
  World world;                   // start pose at node 0
  double odometry_step_m = 0.0;  // GraphWorldOptions::odometry_step_m
  // The map the robot's disc may drive through (every cell within the
  // clearance of a non-free cell blocked): edges have line of sight on it.
  std::shared_ptr<const OccupancyMap> drivable;
};

// The hospital floor plan prepared once for many worlds: the map and its
// drivable cells (see GraphWorld::drivable).
struct HospitalMap {
  std::shared_ptr<const OccupancyMap> map;
  std::shared_ptr<const OccupancyMap> drivable;
  std::string source;  // where the map came from (for World::map_path)
};
// 'clearance_m': the robot radius plus a margin. Throws InputError for an
// empty map.
HospitalMap PrepareHospitalMap(const OccupancyMap& map, double clearance_m,
                               const std::string& source);

// A seeded world; 'hospital' is needed for kHospital. Throws InputError for
// invalid options, or when 'max_attempts' samplings found no connected graph
// with a camera mount for every node.
GraphWorld GenerateGraphWorld(const GraphWorldOptions& options, uint64_t seed,
                              const HospitalMap* hospital = nullptr);

// True when the segment keeps the robot's disc in free space on 'drivable'.
bool Drivable(const OccupancyMap& drivable, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

}  // namespace sightline::exploration

#endif  // SIGHTLINE_EXPLORATION_GRAPH_GRAPH_WORLD_H_
