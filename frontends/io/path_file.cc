// Waypoint path files: "x y" or "x y yaw_deg" per line (see path_file.h).
// The yaw is in degrees because people write these files by hand.
#include "frontends/io/path_file.h"

#include <cmath>
#include <string_view>

#include "frontends/io/text_io.h"

namespace sightline::io {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

Waypoint ParseWaypoint(const std::vector<std::string_view>& fields, const std::string& path,
                       int line) {
  FieldCursor c(fields, path, line, "waypoint", 0);
  if (fields.size() != 2 && fields.size() != 3) {
    c.Fail("expected 2 or 3 fields (x y [yaw_deg]), found " + std::to_string(fields.size()));
  }
  Waypoint w;
  w.position_m.x() = c.Finite("x");
  w.position_m.y() = c.Finite("y");
  if (c.remaining() > 0) w.yaw_rad = c.Finite("yaw_deg") * kDegToRad;
  c.ExpectEnd();
  return w;
}

}  // namespace

std::vector<Waypoint> ReadPathFile(const std::string& path) {
  LineReader reader(path);
  std::vector<Waypoint> waypoints;
  std::string line;
  while (reader.Next(&line)) {
    if (IsBlankOrComment(line)) continue;
    try {
      waypoints.push_back(ParseWaypoint(SplitFields(line), path, reader.line_number()));
    } catch (const InputError& e) {
      throw reader.WithTruncationNote(e);
    }
  }
  if (waypoints.empty()) throw InputError(path, 0, "no waypoints (empty file or only comments)");
  return waypoints;
}

void WritePathFile(const std::vector<Waypoint>& waypoints, const std::string& path) {
  if (waypoints.empty()) {
    throw InputError(path, 0, "cannot write: no waypoints (the file would not read back)");
  }
  TextWriter out(path);
  out.WriteLine("# waypoints: x_m y_m [yaw_deg] in the map frame (frontends/io/path_file.h)");
  std::string line;
  for (size_t i = 0; i < waypoints.size(); ++i) {
    const Waypoint& w = waypoints[i];
    const bool finite = w.position_m.allFinite() && (!w.yaw_rad || std::isfinite(*w.yaw_rad));
    if (!finite) {
      throw InputError(path, 0, "cannot write waypoint " + std::to_string(i) + ": not finite");
    }
    line = FormatDouble(w.position_m.x()) + ' ' + FormatDouble(w.position_m.y());
    if (w.yaw_rad) line += ' ' + FormatDouble(*w.yaw_rad / kDegToRad);
    out.WriteLine(line);
  }
  out.Commit();
}

}  // namespace sightline::io
