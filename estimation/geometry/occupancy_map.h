// A fixed-size 2D occupancy map with ROS nav_msgs/OccupancyGrid semantics:
// cell values -1 (unknown) or 0..100 (occupancy probability in percent),
// row 0 at the bottom (minimum y), origin = world position of the lower-left
// corner of cell (0, 0). It is the vocabulary type for true maps (simulator),
// shipped maps (map_server files) and exported estimates; the SLAM grid of
// estimation/grid converts to and from it.
#ifndef SIGHTLINE_ESTIMATION_GEOMETRY_OCCUPANCY_MAP_H_
#define SIGHTLINE_ESTIMATION_GEOMETRY_OCCUPANCY_MAP_H_

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

namespace sightline {

struct CellIndex {
  int x = 0;  // column
  int y = 0;  // row, 0 at minimum y
  bool operator==(const CellIndex& o) const { return x == o.x && y == o.y; }
  bool operator!=(const CellIndex& o) const { return !(*this == o); }
};

// Placement of a regular grid in the world.
struct GridGeometry {
  double resolution_m = 0.05;
  Eigen::Vector2d origin_m = Eigen::Vector2d::Zero();  // lower-left corner of cell (0,0)
  int width = 0;
  int height = 0;

  bool Contains(const CellIndex& c) const {
    return c.x >= 0 && c.y >= 0 && c.x < width && c.y < height;
  }
  CellIndex WorldToCell(const Eigen::Vector2d& p) const {
    return {static_cast<int>(std::floor((p.x() - origin_m.x()) / resolution_m)),
            static_cast<int>(std::floor((p.y() - origin_m.y()) / resolution_m))};
  }
  Eigen::Vector2d CellCenter(const CellIndex& c) const {
    return origin_m + resolution_m * Eigen::Vector2d(c.x + 0.5, c.y + 0.5);
  }
  size_t Index(const CellIndex& c) const {
    return static_cast<size_t>(c.y) * static_cast<size_t>(width) + static_cast<size_t>(c.x);
  }
  double CellArea() const { return resolution_m * resolution_m; }
};

// Visits, in order, every cell the segment from 'from' to 'to' passes through
// (Amanatides & Woo 1987, "A fast voxel traversal algorithm"), including the
// cells of both end points, with the part of the segment inside it:
// 'visit(CellIndex, t_in, t_out)', 0 <= t_in <= t_out <= 1 along from -> to
// (the cell's share of the length is t_out - t_in). 'visit' returns false to
// stop early. Cells outside the grid are visited too; callers decide what
// they mean.
template <typename Visitor>
void TraverseSegmentSpans(const GridGeometry& g, const Eigen::Vector2d& from,
                          const Eigen::Vector2d& to, Visitor&& visit) {
  const Eigen::Vector2d a = (from - g.origin_m) / g.resolution_m;
  const Eigen::Vector2d b = (to - g.origin_m) / g.resolution_m;
  CellIndex c{static_cast<int>(std::floor(a.x())), static_cast<int>(std::floor(a.y()))};
  const CellIndex end{static_cast<int>(std::floor(b.x())), static_cast<int>(std::floor(b.y()))};
  const Eigen::Vector2d d = b - a;
  const int step_x = d.x() > 0 ? 1 : (d.x() < 0 ? -1 : 0);
  const int step_y = d.y() > 0 ? 1 : (d.y() < 0 ? -1 : 0);
  constexpr double kInf = 1e300;
  const double t_delta_x = step_x != 0 ? std::abs(1.0 / d.x()) : kInf;
  const double t_delta_y = step_y != 0 ? std::abs(1.0 / d.y()) : kInf;
  double t_max_x = step_x > 0   ? (std::floor(a.x()) + 1.0 - a.x()) * t_delta_x
                   : step_x < 0 ? (a.x() - std::floor(a.x())) * t_delta_x
                                : kInf;
  double t_max_y = step_y > 0   ? (std::floor(a.y()) + 1.0 - a.y()) * t_delta_y
                   : step_y < 0 ? (a.y() - std::floor(a.y())) * t_delta_y
                                : kInf;
  const int max_steps = std::abs(end.x - c.x) + std::abs(end.y - c.y);
  double t_in = 0.0;
  for (int i = 0; i < max_steps; ++i) {
    const double t_out = std::min(1.0, std::min(t_max_x, t_max_y));
    if (!visit(c, t_in, t_out)) return;
    t_in = t_out;
    if (t_max_x < t_max_y) {
      c.x += step_x;
      t_max_x += t_delta_x;
    } else {
      c.y += step_y;
      t_max_y += t_delta_y;
    }
  }
  visit(c, t_in, 1.0);
}

// The same cells without the spans: 'visit(CellIndex)'.
template <typename Visitor>
void TraverseSegment(const GridGeometry& g, const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                     Visitor&& visit) {
  TraverseSegmentSpans(g, from, to, [&](const CellIndex& c, double, double) { return visit(c); });
}

class OccupancyMap {
 public:
  static constexpr int8_t kUnknown = -1;

  OccupancyMap() = default;
  OccupancyMap(const GridGeometry& geometry, int8_t fill);

  const GridGeometry& geometry() const { return geometry_; }
  int width() const { return geometry_.width; }
  int height() const { return geometry_.height; }
  double resolution_m() const { return geometry_.resolution_m; }
  bool empty() const { return cells_.empty(); }

  int8_t at(const CellIndex& c) const { return cells_[geometry_.Index(c)]; }
  void set(const CellIndex& c, int8_t v) { cells_[geometry_.Index(c)] = v; }
  // Outside the map counts as unknown.
  int8_t ValueAt(const Eigen::Vector2d& p) const;
  const std::vector<int8_t>& cells() const { return cells_; }
  std::vector<int8_t>& mutable_cells() { return cells_; }

  // Classification with the map_server thresholds, in percent: occupied when
  // value > occupied_percent, free when 0 <= value < free_percent.
  bool IsOccupied(const CellIndex& c, int occupied_percent = 65) const;
  bool IsFree(const CellIndex& c, int free_percent = 25) const;
  bool IsFreeAt(const Eigen::Vector2d& p, int free_percent = 25) const;

  // Distance from 'from' along 'direction_rad' to the first occupied cell,
  // capped at 'max_range_m' (returned when nothing is hit, or the ray leaves
  // the map). Unknown cells are transparent unless 'unknown_blocks': then
  // unknown cells and the map's edge stop the ray like walls (a floor plan's
  // grey is solid building or outside, where a laser sees nothing).
  double CastRay(const Eigen::Vector2d& from, double direction_rad, double max_range_m,
                 bool unknown_blocks = false) const;
  // True when no occupied cell lies on the segment (end cells included).
  bool LineOfSight(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const;

  size_t CountFree() const;

 private:
  GridGeometry geometry_;
  std::vector<int8_t> cells_;
};

}  // namespace sightline

#endif  // SIGHTLINE_ESTIMATION_GEOMETRY_OCCUPANCY_MAP_H_
