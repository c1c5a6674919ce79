// Trajectories in the TUM RGB-D format ("t x y z qx qy qz qw" per line, '#'
// comments), as read by the evo tool (evo_traj tum ...).
#ifndef SIGHTLINE_FRONTENDS_IO_TUM_H_
#define SIGHTLINE_FRONTENDS_IO_TUM_H_

#include <string>
#include <vector>

#include "estimation/geometry/pose3.h"

namespace sightline::io {

struct StampedPose {
  double time_s = 0.0;
  Pose3 pose = Pose3::Identity();
};

// Throws InputError on malformed lines (wrong field count, bad or non-finite
// numbers, a quaternion far from unit norm), timestamps that go backwards,
// or a file with no poses.
std::vector<StampedPose> ReadTumTrajectory(const std::string& path);
void WriteTumTrajectory(const std::vector<StampedPose>& poses, const std::string& path);

// Planar convenience: SE(2) poses at z = 0.
struct StampedPose2 {
  double time_s = 0.0;
  Pose2 pose;
};
void WriteTumTrajectory2d(const std::vector<StampedPose2>& poses, const std::string& path);
std::vector<StampedPose2> ReadTumTrajectory2d(const std::string& path);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_TUM_H_
