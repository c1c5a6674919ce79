// A simulated (or surveyed) building: the true map, the camera network and
// the robot's sensors. Read from a world YAML file by frontends/io/world_file.h.
#ifndef SIGHTLINE_FRONTENDS_SENSORS_WORLD_H_
#define SIGHTLINE_FRONTENDS_SENSORS_WORLD_H_

#include <string>
#include <vector>

#include "estimation/geometry/occupancy_map.h"
#include "frontends/sensors/robot_model.h"

namespace sightline {

struct World {
  std::string name;
  std::string map_path;  // the map_server YAML it was loaded from
  OccupancyMap map;      // ground truth
  std::vector<CameraSpec> cameras;
  TargetModel target;
  Pose2 start_pose_map_robot;
  double robot_radius_m = 0.25;
  LaserSpec laser;
  OdometryNoise odometry_noise;
  // Detection model of the simulator.
  double pixel_noise_stddev_px = 0.5;
  // A tag counts as facing a camera when the angle between its face normal
  // and the direction to the camera is below this.
  double max_view_angle_rad = 75.0 * M_PI / 180.0;
  double camera_rate_hz = 10.0;
  // A tag whose shortest projected edge is below this is too small to decode:
  // tag36h11 is 8 cells across its black border; decoding needs about 1.5
  // pixels per cell to sample each bit (AprilTag 3 at quad_decimate 1).
  double min_tag_size_px = 12.0;

  const CameraSpec* FindCamera(const std::string& id) const {
    for (const CameraSpec& c : cameras)
      if (c.id == id) return &c;
    return nullptr;
  }
};

}  // namespace sightline

#endif  // SIGHTLINE_FRONTENDS_SENSORS_WORLD_H_
