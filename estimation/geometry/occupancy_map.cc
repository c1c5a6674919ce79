#include "estimation/geometry/occupancy_map.h"

#include <algorithm>

namespace sightline {

OccupancyMap::OccupancyMap(const GridGeometry& geometry, int8_t fill)
    : geometry_(geometry),
      cells_(static_cast<size_t>(geometry.width) * static_cast<size_t>(geometry.height), fill) {}

int8_t OccupancyMap::ValueAt(const Eigen::Vector2d& p) const {
  const CellIndex c = geometry_.WorldToCell(p);
  return geometry_.Contains(c) ? at(c) : kUnknown;
}

bool OccupancyMap::IsOccupied(const CellIndex& c, int occupied_percent) const {
  return geometry_.Contains(c) && at(c) > occupied_percent;
}

bool OccupancyMap::IsFree(const CellIndex& c, int free_percent) const {
  if (!geometry_.Contains(c)) return false;
  const int8_t v = at(c);
  return v >= 0 && v < free_percent;
}

bool OccupancyMap::IsFreeAt(const Eigen::Vector2d& p, int free_percent) const {
  return IsFree(geometry_.WorldToCell(p), free_percent);
}

double OccupancyMap::CastRay(const Eigen::Vector2d& from, double direction_rad, double max_range_m,
                             bool unknown_blocks) const {
  const Eigen::Vector2d dir(std::cos(direction_rad), std::sin(direction_rad));
  const Eigen::Vector2d to = from + max_range_m * dir;
  double range = max_range_m;
  const double res = geometry_.resolution_m;
  TraverseSegment(geometry_, from, to, [&](const CellIndex& c) {
    if (!geometry_.Contains(c)) {
      if (!unknown_blocks) return true;  // keep going: the ray may re-enter
    } else if (!IsOccupied(c) && !(unknown_blocks && at(c) == kUnknown)) {
      return true;
    }
    // Exact entry distance of the ray into the cell's square (slab method).
    const Eigen::Vector2d lo = geometry_.origin_m + res * Eigen::Vector2d(c.x, c.y);
    const Eigen::Vector2d hi = lo + Eigen::Vector2d(res, res);
    double t_enter = 0.0;
    for (int k = 0; k < 2; ++k) {
      if (std::abs(dir[k]) < 1e-12) continue;
      const double t1 = (lo[k] - from[k]) / dir[k];
      const double t2 = (hi[k] - from[k]) / dir[k];
      t_enter = std::max(t_enter, std::min(t1, t2));
    }
    range = std::min(max_range_m, t_enter);
    return false;
  });
  return range;
}

bool OccupancyMap::LineOfSight(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  bool clear = true;
  TraverseSegment(geometry_, a, b, [&](const CellIndex& c) {
    if (IsOccupied(c)) {
      clear = false;
      return false;
    }
    return true;
  });
  return clear;
}

size_t OccupancyMap::CountFree() const {
  return static_cast<size_t>(
      std::count_if(cells_.begin(), cells_.end(), [](int8_t v) { return v >= 0 && v < 25; }));
}

}  // namespace sightline
