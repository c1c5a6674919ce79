#include "exploration/planning/costmap.h"

#include <algorithm>
#include <cassert>
#include <cmath>

#include "estimation/geometry/error.h"

namespace sightline::planning {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

bool FiniteAtLeast(double v, double lo) { return std::isfinite(v) && v >= lo; }

// floor(a / k) for k > 0.
int FloorDiv(int a, int k) { return a >= 0 ? a / k : -((-a + k - 1) / k); }

// Squared Euclidean distance transform of a sampled function on the integer
// line (Felzenszwalb & Huttenlocher 2012, Algorithm 1, the lower envelope of
// the parabolas (q - p)^2 + f(p)): d[q + 1] = min_p (q - p)^2 + f[p] for
// every integer q in [-1, n], p over the n sites where f is finite.
class SquaredDistance1D {
 public:
  // 'f' has n values; the result has n + 2 (q = -1 .. n), +inf without sites.
  const std::vector<float>& Compute(const float* f, int n) {
    v_.resize(n);
    z_.resize(n + 1);
    d_.resize(n + 2);
    int k = -1;  // index of the rightmost parabola of the envelope
    for (int p = 0; p < n; ++p) {
      if (!(f[p] < kInf)) continue;
      if (k < 0) {
        k = 0;
        v_[0] = p;
        z_[0] = -kInfD;
        z_[1] = kInfD;
        continue;
      }
      double s = Intersection(f, p, v_[k]);
      while (s <= z_[k]) s = Intersection(f, p, v_[--k]);  // z_[0] = -inf stops it
      ++k;
      v_[k] = p;
      z_[k] = s;
      z_[k + 1] = kInfD;
    }
    if (k < 0) {
      std::fill(d_.begin(), d_.end(), kInf);
      return d_;
    }
    int j = 0;
    for (int q = -1; q <= n; ++q) {
      while (z_[j + 1] < q) ++j;
      const double dq = q - v_[j];
      d_[q + 1] = static_cast<float>(dq * dq + f[v_[j]]);
    }
    return d_;
  }

 private:
  static constexpr double kInfD = std::numeric_limits<double>::infinity();
  // Where the parabolas of sites p > q cross.
  static double Intersection(const float* f, int p, int q) {
    return ((f[p] + double(p) * p) - (f[q] + double(q) * q)) / (2.0 * (p - q));
  }
  std::vector<int> v_;
  std::vector<double> z_;
  std::vector<float> d_;
};

// One axis of the square-to-square distance. The line holds n = m * k map
// cells, cell y covering [y, y + 1]; planning cell i covers [i k, (i + 1) k].
// Given per map cell f[y] (a squared distance along the other axes, +inf for
// none), writes for every planning cell
//   out[i * stride] = min_y gap(i, y)^2 + f[y],
//   gap(i, y) = max(y - (i + 1) k, i k - (y + 1), 0)
// (the gap between the two closed intervals). Split by where y lies: cells
// above the span have gap (y - q)^2 at q = (i + 1) k, cells below have
// (q - y)^2 at q = i k - 1, cells inside have 0, and each parabola
// overestimates the gap of the cells it does not describe, so
//   out = min(D((i + 1) k), D(i k - 1), min_{y in span} f[y])
// with D the 1D transform above: exact, O(n) per line.
void SquareGapTransform(const float* f, int m, int k, SquaredDistance1D* dt, float* out,
                        int stride) {
  const std::vector<float>& d = dt->Compute(f, m * k);
  for (int i = 0; i < m; ++i) {
    float best = std::min(d[(i + 1) * k + 1], d[i * k]);
    for (int y = i * k; y < (i + 1) * k; ++y) best = std::min(best, f[y]);
    out[static_cast<size_t>(i) * stride] = best;
  }
}

}  // namespace

bool CostMapOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m)) {
    return fail("resolution_m must be > 0 and finite");
  }
  if (!FiniteAtLeast(robot_radius_m, 0.0)) return fail("robot_radius_m must be >= 0 and finite");
  if (!FiniteAtLeast(margin_m, 0.0)) return fail("margin_m must be >= 0 and finite");
  if (!FiniteAtLeast(occupancy_cost_weight, 0.0)) {
    return fail("occupancy_cost_weight must be >= 0 and finite");
  }
  if (!FiniteAtLeast(inflation_cost_weight, 0.0)) {
    return fail("inflation_cost_weight must be >= 0 and finite");
  }
  if (!(inflation_decay_per_m > 0.0) || !std::isfinite(inflation_decay_per_m)) {
    return fail("inflation_decay_per_m must be > 0 and finite");
  }
  if (!FiniteAtLeast(inflation_radius_m, 0.0)) {
    return fail("inflation_radius_m must be >= 0 and finite");
  }
  return true;
}

CostMap::CostMap(const grid::OccupancyGrid& grid, const CostMapOptions& options)
    : options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("cost map options: " + why);
  CellIndex lo, hi;
  if (!grid.Bounds(&lo, &hi)) {
    throw InputError("cost map: the occupancy grid has no known cell, nothing to plan on");
  }
  const double map_res = grid.resolution_m();
  const int k = std::max(1, static_cast<int>(std::lround(options.resolution_m / map_res)));
  cells_per_cell_ = k;
  const int margin_cells = static_cast<int>(std::ceil(options.margin_m / map_res - 1e-9));
  // One extra ring of planning cells beyond the margin: the border that is
  // never traversable.
  const int px0 = FloorDiv(lo.x - margin_cells, k) - 1;
  const int py0 = FloorDiv(lo.y - margin_cells, k) - 1;
  const int px1 = FloorDiv(hi.x + margin_cells, k) + 1;
  const int py1 = FloorDiv(hi.y + margin_cells, k) + 1;
  const int w = px1 - px0 + 1, h = py1 - py0 + 1;
  geometry_.resolution_m = k * map_res;
  geometry_.origin_m = Eigen::Vector2d(px0, py0) * (k * map_res);
  geometry_.width = w;
  geometry_.height = h;
  const size_t n = static_cast<size_t>(w) * h;
  class_.assign(n, static_cast<uint8_t>(CellClass::kUnknown));
  clearance_m_.resize(n);
  // Until the costs are computed, cost_ holds each cell's highest known
  // log-odds and clearance_m_ its squared distance in map cells.
  cost_.assign(n, -kInf);
  std::vector<float>& max_log_odds = cost_;

  // One pass over the map cells: classify the planning cells and run the
  // first (x) pass of the distance transform row by row, so only the
  // (map rows x planning columns) intermediate is ever stored.
  const int map_w = w * k, map_h = h * k;
  const int mx0 = px0 * k, my0 = py0 * k;
  std::vector<float> gap_x(static_cast<size_t>(map_h) * w);
  std::vector<float> occupied_row(map_w);
  SquaredDistance1D dt;
  for (int my = 0; my < map_h; ++my) {
    const size_t row = static_cast<size_t>(my / k) * w;
    for (int mx = 0; mx < map_w; ++mx) {
      const CellIndex c{mx0 + mx, my0 + my};
      const grid::Cell& cell = grid.At(c);
      const bool occupied = cell.observations > 0 && grid.IsOccupied(c);
      // Never-observed cells may hide walls: with inflate_unknown they keep
      // the robot a radius away like walls do (paths hugging the unknown
      // side of a frontier are where a real robot hits what it has not seen).
      const bool obstacle = occupied || (options.inflate_unknown && cell.observations == 0);
      occupied_row[mx] = obstacle ? 0.0f : kInf;
      if (cell.observations == 0) continue;
      const size_t i = row + mx / k;
      max_log_odds[i] = std::max(max_log_odds[i], cell.log_odds);
      if (occupied) {
        class_[i] = static_cast<uint8_t>(CellClass::kOccupied);
      } else if (class_[i] == static_cast<uint8_t>(CellClass::kUnknown)) {
        class_[i] = static_cast<uint8_t>(CellClass::kFree);
      }
    }
    SquareGapTransform(occupied_row.data(), w, k, &dt, &gap_x[static_cast<size_t>(my) * w], 1);
  }
  // Second (y) pass, column by column.
  std::vector<float> column(map_h);
  for (int px = 0; px < w; ++px) {
    for (int my = 0; my < map_h; ++my) column[my] = gap_x[static_cast<size_t>(my) * w + px];
    SquareGapTransform(column.data(), h, k, &dt, &clearance_m_[px], w);
  }

  const double r = options.robot_radius_m, m = options.inflation_radius_m;
  const double a = options.inflation_decay_per_m;
  const double tail = std::exp(-a * m);
  min_cost_ = kInf;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      // Decide on the stored value, so that IsLethal() agrees.
      clearance_m_[i] = static_cast<float>(std::sqrt(double(clearance_m_[i])) * map_res);
      const double clearance = clearance_m_[i];
      const float log_odds = max_log_odds[i];
      cost_[i] = kInf;
      const auto cls = static_cast<CellClass>(class_[i]);
      const bool border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
      const bool enterable =
          cls == CellClass::kFree || (cls == CellClass::kUnknown && options.unknown_is_traversable);
      if (border || !enterable || clearance < r) continue;
      const double p_occ =
          cls == CellClass::kUnknown ? 0.5 : 1.0 / (1.0 + std::exp(-double(log_odds)));
      double inflation = 0.0;
      if (m > 0.0 && clearance < r + m) {
        inflation =
            options.inflation_cost_weight * (std::exp(-a * (clearance - r)) - tail) / (1.0 - tail);
      }
      cost_[i] = static_cast<float>(1.0 + options.occupancy_cost_weight * p_occ + inflation);
      min_cost_ = std::min(min_cost_, double(cost_[i]));
    }
  }
  if (!(min_cost_ < kInf)) min_cost_ = 1.0;
}

double CostMap::SegmentCost(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  assert(a.allFinite() && b.allFinite());
  double cost = 0.0;
  const double length = (b - a).norm();
  TraverseSegmentSpans(geometry_, a, b, [&](const CellIndex& c, double t_in, double t_out) {
    const double cell_cost = Cost(c);
    if (!(cell_cost < kInf)) {
      cost = kInf;
      return false;
    }
    cost += cell_cost * (t_out - t_in) * length;
    return true;
  });
  return cost;
}

std::optional<CellIndex> CostMap::NearestTraversable(const Eigen::Vector2d& p,
                                                     double radius_m) const {
  const CellIndex c0 = WorldToCell(p);
  const int reach = static_cast<int>(std::ceil(radius_m / geometry_.resolution_m)) + 1;
  std::optional<CellIndex> best;
  double best_d2 = radius_m * radius_m;
  for (int y = c0.y - reach; y <= c0.y + reach; ++y) {
    for (int x = c0.x - reach; x <= c0.x + reach; ++x) {
      const CellIndex c{x, y};
      if (!Traversable(c)) continue;
      const double d2 = (CellCenter(c) - p).squaredNorm();
      if (d2 <= best_d2 && (!best || d2 < best_d2)) {
        best_d2 = d2;
        best = c;
      }
    }
  }
  return best;
}

}  // namespace sightline::planning
