#include "exploration/planning/grid_planner.h"

#include <algorithm>
#include <cmath>

#include "estimation/geometry/error.h"

namespace sightline::planning {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kSmoothingPasses = 4;

bool PositiveRadius(double r) { return std::isfinite(r) && r >= 0.0; }

void CheckPoint(const Eigen::Vector2d& p, const char* what) {
  if (!p.allFinite()) throw InputError(std::string("grid planner: the ") + what + " is not finite");
}

// The traversable cell a search from 'start' begins in (see the header),
// or -1.
int SourceCell(const CostMap& map, const Eigen::Vector2d& start, double search_radius_m) {
  const CellIndex c = map.WorldToCell(start);
  if (map.Traversable(c)) return map.Index(c);
  const std::optional<CellIndex> near = map.NearestTraversable(start, search_radius_m);
  return near ? map.Index(*near) : -1;
}

struct HeapEntry {
  double key;
  int32_t cell;
};
struct LargerKey {
  bool operator()(const HeapEntry& a, const HeapEntry& b) const { return a.key > b.key; }
};

// Best-first search over the traversable cells from 'source' (see the
// header for the graph and step costs). With 'target' >= 0 it is A* and
// stops when the target is settled; otherwise Dijkstra over every cell whose
// cost is at most 'max_cost'. Fills 'g' (cost from the source cell's centre)
// and 'parent'; returns the number of settled cells. No bounds checks: every
// traversable cell has all eight neighbours inside the map (the border ring
// is never traversable) and the source is traversable.
int Search(const CostMap& map, int source, int target, double max_cost, std::vector<double>* g,
           std::vector<int32_t>* parent) {
  const int w = map.width();
  const size_t n = map.costs().size();
  const float* cost = map.costs().data();
  const double res = map.resolution_m();
  g->assign(n, kInf);
  parent->assign(n, -1);
  std::vector<uint8_t> closed(n, 0);
  // E, W, N, S, then the diagonals; a diagonal needs its two orthogonal
  // neighbours (offsets 'side_x' and 'side_y') traversable.
  const int offsets[8] = {1, -1, w, -w, w + 1, w - 1, -w + 1, -w - 1};
  const int side_x[8] = {0, 0, 0, 0, 1, -1, 1, -1};
  const int side_y[8] = {0, 0, 0, 0, w, w, -w, -w};
  const double half_len[8] = {0.5 * res,           0.5 * res,           0.5 * res,
                              0.5 * res,           0.5 * res * M_SQRT2, 0.5 * res * M_SQRT2,
                              0.5 * res * M_SQRT2, 0.5 * res * M_SQRT2};
  // Octile distance times the cheapest cell: a lower bound of the cost to
  // go; shrunk by 1e-12 relative so rounding never makes it overestimate.
  const int tx = target >= 0 ? target % w : 0, ty = target >= 0 ? target / w : 0;
  const double h_scale = target >= 0 ? res * map.min_cost() * (1.0 - 1e-12) : 0.0;
  const auto heuristic = [&](int c) {
    if (target < 0) return 0.0;
    const int dx = std::abs(c % w - tx), dy = std::abs(c / w - ty);
    return h_scale * (std::max(dx, dy) + (M_SQRT2 - 1.0) * std::min(dx, dy));
  };

  std::vector<HeapEntry> heap;
  heap.reserve(4096);
  (*g)[source] = 0.0;
  heap.push_back({heuristic(source), source});
  int settled = 0;
  while (!heap.empty()) {
    std::pop_heap(heap.begin(), heap.end(), LargerKey());
    const int c = heap.back().cell;
    heap.pop_back();
    if (closed[c]) continue;  // a stale entry: the cell was reached cheaper
    closed[c] = 1;
    ++settled;
    if (c == target) break;
    const double gc = (*g)[c];
    const double cc = cost[c];
    for (int k = 0; k < 8; ++k) {
      const int nb = c + offsets[k];
      const double cn = cost[nb];
      if (!(cn < kInf) || closed[nb]) continue;
      if (k >= 4 && !(cost[c + side_x[k]] < kInf && cost[c + side_y[k]] < kInf)) continue;
      const double ng = gc + half_len[k] * (cc + cn);
      if (ng > max_cost || !(ng < (*g)[nb])) continue;
      (*g)[nb] = ng;
      (*parent)[nb] = c;
      heap.push_back({ng + heuristic(nb), nb});
      std::push_heap(heap.begin(), heap.end(), LargerKey());
    }
  }
  return settled;
}

// Cost of a path from 'start' through the source cell's centre, along the
// search tree, and from the last cell's centre to 'goal' (header comment).
double TotalCost(const CostMap& map, const Eigen::Vector2d& start, int source, double g_last,
                 int last, const Eigen::Vector2d& goal) {
  const float* cost = map.costs().data();
  return (start - map.CellCenter(map.Cell(source))).norm() * cost[source] + g_last +
         (goal - map.CellCenter(map.Cell(last))).norm() * cost[last];
}

GridPath PathAlongTree(const CostMap& map, const Eigen::Vector2d& start, int source,
                       const std::vector<double>& g, const std::vector<int32_t>& parent, int last,
                       const Eigen::Vector2d& goal) {
  std::vector<int> cells;
  for (int c = last; c >= 0; c = parent[c]) cells.push_back(c);
  GridPath path;
  const auto add = [&](const Eigen::Vector2d& p) {
    if (!path.points.empty()) {
      const double step = (p - path.points.back()).norm();
      if (step < 1e-12) {  // keep the exact goal as the last point
        if (path.points.size() > 1) path.points.back() = p;
        return;
      }
      path.length_m += step;
    }
    path.points.push_back(p);
  };
  add(start);
  for (auto it = cells.rbegin(); it != cells.rend(); ++it) add(map.CellCenter(map.Cell(*it)));
  add(goal);
  if (path.points.size() == 1) path.points.push_back(goal);  // start == goal
  path.cost = TotalCost(map, start, source, g[last], last, goal);
  return path;
}

// One pass of string pulling (see SmoothPath).
GridPath PullString(const CostMap& costmap, const GridPath& path) {
  const std::vector<Eigen::Vector2d>& p = path.points;
  const size_t n = p.size();
  if (n <= 2) return path;
  // Cost of each input segment as the input counted it: a segment that
  // touches a non-traversable cell (the one leaving a lethal start) at the
  // cost of the cell it leads to.
  std::vector<double> prefix(n, 0.0), segment(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) {
    segment[i] = costmap.SegmentCost(p[i], p[i + 1]);
    if (!(segment[i] < kInf)) segment[i] = (p[i + 1] - p[i]).norm() * costmap.Cost(p[i + 1]);
    prefix[i + 1] = prefix[i] + segment[i];
  }
  GridPath out;
  out.points.push_back(p[0]);
  size_t anchor = 0;
  while (anchor + 1 < n) {
    size_t best = anchor + 1;
    double best_cost = segment[anchor];
    // Grow the shortcut until it first fails: the cost of a check grows with
    // its length, so the whole pass is O(sum of run lengths^2) cell visits.
    for (size_t j = anchor + 2; j < n; ++j) {
      const double replaced = prefix[j] - prefix[anchor];
      const double shortcut = costmap.SegmentCost(p[anchor], p[j]);
      if (!(shortcut <= replaced * (1.0 + 1e-12) + 1e-12)) break;
      best = j;
      best_cost = shortcut;
    }
    out.length_m += (p[best] - p[anchor]).norm();
    out.cost += best_cost;
    out.points.push_back(p[best]);
    anchor = best;
  }
  return out;
}

// Points every 'spacing_m' along the segments the robot may follow (a
// segment out of a lethal start is kept whole), so that the next pass of
// string pulling may turn anywhere along them, not only where this one did.
GridPath Densify(const CostMap& costmap, const GridPath& path, double spacing_m) {
  GridPath out = path;
  out.points.assign(1, path.points[0]);
  for (size_t i = 1; i < path.points.size(); ++i) {
    const Eigen::Vector2d a = path.points[i - 1], d = path.points[i] - a;
    const int steps = costmap.LineOfSight(a, path.points[i])
                          ? std::max(1, static_cast<int>(std::ceil(d.norm() / spacing_m)))
                          : 1;
    for (int s = 1; s < steps; ++s) out.points.push_back(a + d * (double(s) / steps));
    out.points.push_back(path.points[i]);
  }
  return out;
}

}  // namespace

const char* ToString(PlanStatus status) {
  switch (status) {
    case PlanStatus::kSuccess:
      return "success";
    case PlanStatus::kStartBlocked:
      return "start blocked: no traversable cell near the start";
    case PlanStatus::kGoalBlocked:
      return "goal blocked: the goal cell is not traversable";
    case PlanStatus::kNoPath:
      return "no path: the goal is not connected to the start";
  }
  return "unknown";
}

bool PlannerOptions::IsValid(std::string* why) const {
  if (PositiveRadius(start_search_radius_m)) return true;
  if (why != nullptr) *why = "start_search_radius_m must be >= 0 and finite";
  return false;
}

bool CostFieldOptions::IsValid(std::string* why) const {
  if (!(max_cost >= 0.0)) {  // +inf allowed
    if (why != nullptr) *why = "max_cost must be >= 0";
    return false;
  }
  return PlannerOptions{start_search_radius_m}.IsValid(why);
}

std::optional<GridPath> PlanPath(const CostMap& costmap, const Eigen::Vector2d& start,
                                 const Eigen::Vector2d& goal, const PlannerOptions& options,
                                 PlanStatus* status) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("planner options: " + why);
  CheckPoint(start, "start");
  CheckPoint(goal, "goal");
  PlanStatus local;
  PlanStatus& result = status != nullptr ? *status : local;
  const int source = SourceCell(costmap, start, options.start_search_radius_m);
  if (source < 0) {
    result = PlanStatus::kStartBlocked;
    return std::nullopt;
  }
  const CellIndex goal_cell = costmap.WorldToCell(goal);
  if (!costmap.Traversable(goal_cell)) {
    result = PlanStatus::kGoalBlocked;
    return std::nullopt;
  }
  const int target = costmap.Index(goal_cell);
  std::vector<double> g;
  std::vector<int32_t> parent;
  Search(costmap, source, target, kInf, &g, &parent);
  if (!(g[target] < kInf)) {
    result = PlanStatus::kNoPath;
    return std::nullopt;
  }
  result = PlanStatus::kSuccess;
  return PathAlongTree(costmap, start, source, g, parent, target, goal);
}

CostField::CostField(const CostMap& costmap, const Eigen::Vector2d& start,
                     const CostFieldOptions& options)
    : costmap_(costmap), start_(start) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("cost field options: " + why);
  CheckPoint(start, "start");
  source_ = SourceCell(costmap, start, options.start_search_radius_m);
  if (source_ < 0) return;
  cells_reached_ = Search(costmap, source_, -1, options.max_cost, &g_, &parent_);
}

int CostField::ReachedIndex(const Eigen::Vector2d& p) const {
  if (source_ < 0 || !p.allFinite()) return -1;
  const CellIndex c = costmap_.WorldToCell(p);
  if (!costmap_.Contains(c)) return -1;
  const int i = costmap_.Index(c);
  return g_[i] < kInf ? i : -1;
}

bool CostField::Reachable(const Eigen::Vector2d& p) const { return ReachedIndex(p) >= 0; }

double CostField::CostTo(const Eigen::Vector2d& p) const {
  const int i = ReachedIndex(p);
  return i < 0 ? kInf : TotalCost(costmap_, start_, source_, g_[i], i, p);
}

double CostField::LengthTo(const Eigen::Vector2d& p) const {
  const std::optional<GridPath> path = PathTo(p);
  return path ? path->length_m : kInf;
}

std::optional<GridPath> CostField::PathTo(const Eigen::Vector2d& p) const {
  const int i = ReachedIndex(p);
  if (i < 0) return std::nullopt;
  return PathAlongTree(costmap_, start_, source_, g_, parent_, i, p);
}

GridPath SmoothPath(const CostMap& costmap, const GridPath& path) {
  GridPath out = PullString(costmap, path);
  // String pulling turns only at points of its input (cell centres of the
  // search); a few passes over the densified result let the turns slide
  // toward the taut path (each pass is never longer nor costlier).
  for (int pass = 0; pass < kSmoothingPasses && out.points.size() > 2; ++pass) {
    const double before = out.length_m;
    out = PullString(costmap, Densify(costmap, out, 0.5 * costmap.resolution_m()));
    if (out.length_m > before - 1e-3 * costmap.resolution_m()) break;
  }
  return out;
}

PlannedPath ToPlannedPath(const GridPath& path, double spacing_m, double start_yaw_rad) {
  if (!(spacing_m > 0.0) || !std::isfinite(spacing_m)) {
    throw InputError("planned path: spacing_m must be > 0 and finite");
  }
  PlannedPath out;
  if (path.points.empty()) return out;
  out.poses_map_robot.emplace_back(path.points[0].x(), path.points[0].y(), start_yaw_rad);
  for (size_t i = 1; i < path.points.size(); ++i) {
    const Eigen::Vector2d from = path.points[i - 1];
    const Eigen::Vector2d d = path.points[i] - from;
    const double length = d.norm();
    if (length < 1e-12) continue;
    const double yaw = std::atan2(d.y(), d.x());
    const int steps = std::max(1, static_cast<int>(std::ceil(length / spacing_m - 1e-9)));
    for (int s = 1; s <= steps; ++s) {
      const Eigen::Vector2d q = s == steps ? path.points[i] : from + d * (double(s) / steps);
      out.poses_map_robot.emplace_back(q.x(), q.y(), yaw);
    }
  }
  return out;
}

}  // namespace sightline::planning
