// World files (YAML): a map_server map plus the camera network and the
// robot's sensors. Angles are in degrees in the file (keys end in _deg),
// radians in memory. Example, with every key (defaults shown where optional):
//
//   name: hospital
//   map: ../../maps/hospital/hospital.yaml    # map_server YAML, relative to this file
//   robot:
//     start: [x, y, yaw_deg]
//     radius: 0.25
//   laser:
//     beams: 361
//     fov_deg: 180
//     max_range: 8.0
//     range_noise: 0.01          # stddev, m
//     rate_hz: 5
//     pose_on_robot: [0, 0, 0]   # x, y, yaw_deg
//   odometry:
//     alphas: [0.05, 0.01, 0.05, 0.01]   # Probabilistic Robotics Table 5.6
//   target:
//     family: tag36h11
//     tags:                      # pose of each tag on the robot (T_robot_tag):
//       - {id: 0, size: 0.2, position: [0.15, 0, 0.6], facing_deg: 0}  # vertical, face looks along
//       yaw
//       - {id: 1, size: 0.2, position: [0, 0.15, 0.6], rpy_deg: [r, p, y]}  # or a full rotation
//   detection:
//     pixel_noise: 0.5           # stddev of corner pixels
//     max_view_angle_deg: 75
//     rate_hz: 10
//     min_tag_px: 12             # shortest tag edge in the image a detector finds
//   camera_defaults:             # any camera key, applied where a camera omits it
//     resolution: [640, 480]
//     hfov_deg: 70               # or intrinsics: [fx, fy, cx, cy]
//     distortion: [0, 0, 0, 0, 0]
//     max_range: 8.0
//   cameras:
//     - id: cam01
//       position: [x, y, z]
//       look_at: [x, y, z]       # or rpy_deg: [r, p, y] of the OpenCV camera frame
//
// 'intrinsics' and 'hfov_deg' may both be given only if they agree (0.5 deg).
#ifndef SIGHTLINE_FRONTENDS_IO_WORLD_FILE_H_
#define SIGHTLINE_FRONTENDS_IO_WORLD_FILE_H_

#include <string>

#include "frontends/sensors/world.h"

namespace sightline::io {

// Loads the world and its map. Throws InputError naming the world file and
// line (or the map file) on a missing or unknown key, a value of the wrong
// type or range, NaN, a duplicate camera or tag id, a camera or start pose
// outside the map, or a start pose not in free space.
World ReadWorldFile(const std::string& path);

// Writes the world as YAML. 'map_yaml' is written as the 'map' key verbatim
// (give it relative to 'path'); the map itself is not written. Cameras are
// written with position + rpy_deg and explicit intrinsics.
void WriteWorldFile(const World& world, const std::string& path, const std::string& map_yaml);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_WORLD_FILE_H_
