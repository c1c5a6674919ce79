// ROS map_server maps: a YAML metadata file plus a PGM (P5 or P2) image.
//   image: map.pgm            # relative to the YAML file
//   resolution: 0.05          # m/pixel
//   origin: [x, y, yaw]       # world pose of the lower-left pixel
//   negate: 0
//   occupied_thresh: 0.65
//   free_thresh: 0.25
//   mode: trinary             # trinary (default) | scale | raw
// As map_server does: p = (255 - v)/255 (v/255 when negate), occupied when
// p > occupied_thresh, free when p < free_thresh, otherwise unknown (trinary);
// 'scale' keeps 0..100 between the thresholds; 'raw' uses v as the value.
// Image row 0 is the top of the map (maximum y).
#ifndef SIGHTLINE_FRONTENDS_IO_MAP_SERVER_H_
#define SIGHTLINE_FRONTENDS_IO_MAP_SERVER_H_

#include <string>

#include "estimation/geometry/occupancy_map.h"

namespace sightline::io {

struct MapMetadata {
  std::string image;  // as written in the YAML
  double resolution_m = 0.05;
  double origin_x_m = 0.0, origin_y_m = 0.0, origin_yaw_rad = 0.0;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.25;
  enum class Mode { kTrinary, kScale, kRaw } mode = Mode::kTrinary;
};

struct LoadedMap {
  OccupancyMap map;
  MapMetadata metadata;
  std::string image_path;  // resolved
};

// Throws InputError naming the YAML or PGM file (and line, for YAML) on a
// missing key, a bad value (resolution <= 0, thresholds outside [0,1] or
// free >= occupied, NaN), a non-zero origin yaw (unsupported, like most
// planners), an unreadable or truncated image, or an empty (0 x 0) image.
LoadedMap ReadMapServer(const std::string& yaml_path);

// Writes 'yaml_path' and an image next to it (same stem, .pgm), trinary:
// free 254, occupied 0, unknown 205 (map_saver's values), with the given
// thresholds in the YAML. The map's values are classified with them.
// Throws InputError for thresholds under which the file would not read back
// to the same classes: pixel 205 is p = 50/255 = 0.19608, so free_thresh
// must not exceed that (ROS 1 map_saver's 0.196; nav2's 0.25 would read
// every unknown cell back as free).
void WriteMapServer(const OccupancyMap& map, const std::string& yaml_path,
                    double occupied_thresh = 0.65, double free_thresh = 0.196);

// Lower-level PGM access (8-bit, P5 binary or P2 ASCII; row 0 = top).
struct GrayImage {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  // row-major, row 0 at the top
};
GrayImage ReadPgm(const std::string& path);
void WritePgm(const GrayImage& image, const std::string& path);

}  // namespace sightline::io

#endif  // SIGHTLINE_FRONTENDS_IO_MAP_SERVER_H_
