// Generated test buildings: a corridor without loops (like the building-79
// experiment of Stachniss et al. 2005, Fig. 6) and a single loop (their
// Fig. 1/7 situation), as occupancy maps with cameras on the walls.
#ifndef SIGHTLINE_FRONTENDS_SIM_WORLD_GEN_H_
#define SIGHTLINE_FRONTENDS_SIM_WORLD_GEN_H_

#include <string>

#include "frontends/sensors/world.h"

namespace sightline::sim {

struct GeneratedWorldOptions {
  enum class Kind { kCorridor, kLoop } kind = Kind::kCorridor;
  double resolution_m = 0.05;
  double corridor_width_m = 2.0;
  double length_m = 40.0;       // corridor length, or loop outer side
  double loop_height_m = 14.0;  // loop outer height (loop only)
  double wall_thickness_m = 0.2;
  double camera_spacing_m = 8.0;  // along the corridor walls
  double camera_height_m = 2.5;
  // Loop only: door recesses (1 m wide, 0.4 m deep) spread evenly along
  // each side of the ring, centres at least this many metres apart (>= 2)
  // and 2 m from the inner block's corners, alternately in the outer and the
  // inner wall; 0 = plain walls. Without them each side is a featureless corridor
  // in which a scan fixes the robot's position across the corridor but not
  // along it (a laser scan matcher then drifts along the side; doors, pillars
  // and recesses are what real corridors give it).
  double loop_recess_spacing_m = 6.0;
  // Returns false and says why for sizes that cannot make the building.
  bool IsValid(std::string* why) const;
};

// The map and a default sensor setup (laser, target, cameras every
// camera_spacing_m, alternating walls, looking along the corridor). Throws
// InputError for invalid options.
World GenerateWorld(const GeneratedWorldOptions& options);

}  // namespace sightline::sim

#endif  // SIGHTLINE_FRONTENDS_SIM_WORLD_GEN_H_
