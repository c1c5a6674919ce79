// Waypoint paths for the simulator: one waypoint per line, "x y" or
// "x y yaw_deg" (metres in the map frame; a yaw makes the robot turn to it on
// arrival), '#' comments.
#ifndef SIGHTLINE_FRONTENDS_IO_PATH_FILE_H_
#define SIGHTLINE_FRONTENDS_IO_PATH_FILE_H_

#include <string>
#include <vector>

#include "frontends/sensors/waypoint.h"

namespace sightline::io {

// Throws InputError on malformed lines, NaN/inf, or a file without waypoints.
std::vector<Waypoint> ReadPathFile(const std::string& path);
void WritePathFile(const std::vector<Waypoint>& waypoints, const std::string& path);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_PATH_FILE_H_
