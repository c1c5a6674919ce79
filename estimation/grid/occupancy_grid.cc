#include "estimation/grid/occupancy_grid.h"

#include <algorithm>
#include <atomic>
#include <cassert>
#include <limits>
#include <mutex>
#include <new>
#include <type_traits>

#include "estimation/geometry/error.h"

namespace sightline::grid {

namespace {

constexpr double kLn2 = 0.69314718055994530942;
constexpr uint16_t kSaturated = std::numeric_limits<uint16_t>::max();

double Logistic(double l) { return 1.0 / (1.0 + std::exp(-l)); }
double Logit(double p) { return std::log(p / (1.0 - p)); }

// The largest float below 1, so a hit mean stays in [0, 1).
constexpr float kBelowOne = 1.0f - std::numeric_limits<float>::epsilon() / 2;

bool InOpenUnit(double p) { return p > 0.0 && p < 1.0; }

}  // namespace

// (ln2 - H(p(l))) * A as a function of the log-odds l, tabulated on |l| in
// [0, max(-log_odds_min, log_odds_max)] (it is even in l) as a cubic Hermite
// spline through exact values and slopes. With f(l) = ln2 - H(logistic(l)),
// f'(l) = l p (1 - p) and |f''''| < 1, so 512 intervals over 3.5 log-odds give
// an error below 1e-11 nats per cell: a cell write costs a few multiply-adds
// instead of an exp and two logs. Information() is the running sum of these
// values, so subtracting a cell's old term and adding its new one is exact
// bookkeeping; the test compares it with a brute-force sum of Eq. 12.
struct OccupancyGrid::InformationTable {
  static constexpr int kIntervals = 512;
  struct Segment {
    double c0, c1, c2, c3;  // f(t) = c0 + t (c1 + t (c2 + t c3)), t in [0, 1]
  };
  double inv_step = 0.0;
  std::array<Segment, kIntervals> segments;

  InformationTable(double max_abs_log_odds, double cell_area_m2) {
    const double step = max_abs_log_odds / kIntervals;
    inv_step = 1.0 / step;
    auto value = [&](double l) { return (kLn2 - BinaryEntropy(Logistic(l))) * cell_area_m2; };
    auto slope = [&](double l) {  // d/dl, times the step: the Hermite tangent
      const double p = Logistic(l);
      return l * p * (1.0 - p) * cell_area_m2 * step;
    };
    for (int i = 0; i < kIntervals; ++i) {
      const double l0 = i * step, l1 = (i + 1) * step;
      const double f0 = i == 0 ? 0.0 : value(l0), f1 = value(l1);
      const double m0 = slope(l0), m1 = slope(l1);
      segments[i] = {f0, m0, 3.0 * (f1 - f0) - 2.0 * m0 - m1, 2.0 * (f0 - f1) + m0 + m1};
    }
  }

  double operator()(float log_odds) const {
    const double x = std::abs(static_cast<double>(log_odds)) * inv_step;
    const int i = std::min(static_cast<int>(x), kIntervals - 1);
    const double t = x - i;
    const Segment& s = segments[i];
    return s.c0 + t * (s.c1 + t * (s.c2 + t * s.c3));
  }
};

// Recycles tile memory. A resampling step frees the tiles of the particles
// that die and, within a scan, clones the tiles the survivors' copies write;
// without recycling each clone would page-fault 64 KiB of fresh memory from
// the OS (glibc trims its heap on free), which costs more than the copy.
// Never destroyed, so grids in static storage may outlive main().
class TilePool {
 public:
  static TilePool& Instance() {
    static TilePool* pool = new TilePool();
    return *pool;
  }
  void* Allocate(size_t bytes) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (!free_.empty()) {
        void* p = free_.back();
        free_.pop_back();
        return p;
      }
    }
    return ::operator new(bytes);
  }
  void Release(void* p) {
    {
      std::lock_guard<std::mutex> lock(mutex_);
      if (free_.size() < kMaxFreeTiles) {
        free_.push_back(p);
        return;
      }
    }
    ::operator delete(p);
  }

 private:
  // 1024 tiles of 64 KiB: 64 MiB kept for reuse at most.
  static constexpr size_t kMaxFreeTiles = 1024;
  std::mutex mutex_;
  std::vector<void*> free_;
};

// Writes cells, keeping the tile pointer of the last tile written so a beam
// checks copy-on-write once per tile, not once per cell, and collecting the
// information change to add once at the end.
class OccupancyGrid::Writer {
 public:
  explicit Writer(OccupancyGrid* grid)
      : grid_(*grid),
        table_(*grid->information_table_),
        miss_(grid->options_.log_odds_miss),
        hit_(grid->options_.log_odds_hit),
        min_(grid->options_.log_odds_min),
        max_(grid->options_.log_odds_max) {}
  ~Writer() {
    grid_.information_nats_m2_ += information_delta_;
    grid_.known_cells_ += known_cells_;
  }
  Writer(const Writer&) = delete;
  Writer& operator=(const Writer&) = delete;

  void AddLogOdds(const CellIndex& c, float delta) { Update(CellFor(c), delta); }

  void AddHit(const CellIndex& c, const Eigen::Vector2d& end_point_m) {
    Cell& cell = CellFor(c);
    Update(cell, hit_);
    if (cell.hits != kSaturated) ++cell.hits;
    // Running mean in cell units; after saturation an exponential average
    // with weight 1/65535, so the mean still follows the recent hits.
    const double res = grid_.options_.resolution_m;
    const float fx = std::clamp(static_cast<float>(end_point_m.x() / res - c.x), 0.0f, kBelowOne);
    const float fy = std::clamp(static_cast<float>(end_point_m.y() / res - c.y), 0.0f, kBelowOne);
    const float w = 1.0f / cell.hits;
    cell.hit_mean_x += (fx - cell.hit_mean_x) * w;
    cell.hit_mean_y += (fy - cell.hit_mean_y) * w;
  }

  // Amanatides & Woo (1987) traversal, the arithmetic of TraverseSegment
  // (estimation/geometry/occupancy_map.h) on the grid's cells, but walking a
  // tile-local index and switching tiles only where the beam crosses them,
  // with the loop state in locals (stores into cells cannot alias it). Its
  // test t_max_x < t_max_y is kept, multiplied by |dx| |dy|, as the sign of
  // one error term e = t_max_x |dx| |dy| - t_max_y |dx| |dy|, so a step is
  // one add instead of two dependent double adds and a compare. Every cell
  // before the end cell gets a miss. The test checks that it visits exactly
  // TraverseSegment's cells.
  void Beam(const Eigen::Vector2d& origin_m, const Eigen::Vector2d& end_m, bool hit) {
    const double res = grid_.options_.resolution_m;
    const Eigen::Vector2d a = origin_m / res, b = end_m / res;  // as WorldToCell
    const CellIndex start{static_cast<int>(std::floor(a.x())), static_cast<int>(std::floor(a.y()))};
    const CellIndex end{static_cast<int>(std::floor(b.x())), static_cast<int>(std::floor(b.y()))};
    grid_.ExtendBounds(start);
    grid_.ExtendBounds(end);
    const int step_x = end.x > start.x ? 1 : -1;  // irrelevant when the x cells agree
    const int step_y = end.y > start.y ? 1 : -1;
    const int steps = std::abs(end.x - start.x) + std::abs(end.y - start.y);
    const double adx = std::abs(b.x() - a.x()), ady = std::abs(b.y() - a.y());
    // Distances, in cells, to the first x and y cell boundary on the way.
    const double to_x = step_x > 0 ? start.x + 1.0 - a.x() : a.x() - start.x;
    const double to_y = step_y > 0 ? start.y + 1.0 - a.y() : a.y() - start.y;
    constexpr double kInf = std::numeric_limits<double>::infinity();
    double e = end.x == start.x ? kInf : end.y == start.y ? -kInf : to_x * ady - to_y * adx;

    const float miss = miss_, lowest = min_;
    const InformationTable& table = table_;
    int tx = start.x >> kTileBits, ty = start.y >> kTileBits;
    int lx = start.x & kTileMask, ly = start.y & kTileMask;
    Tile* tile = TileFor(tx, ty);
    double information = 0.0;
    for (int i = 0; i < steps; ++i) {
      Cell& cell = tile->cells[(ly << kTileBits) | lx];
      // A miss only lowers the log-odds: cells at the lower clamp stay.
      const float old = cell.log_odds;
      if (old > lowest) {
        const float updated = std::max(old + miss, lowest);
        const double change = table(updated) - table(old);
        cell.log_odds = updated;
        tile->information += change;
        information += change;
      }
      known_cells_ += cell.observations == 0;
      cell.observations += cell.observations != kSaturated;
      const bool x_step = e < 0.0;
      e += x_step ? ady : -adx;
      lx += x_step ? step_x : 0;
      ly += x_step ? 0 : step_y;
      if (static_cast<unsigned>(lx | ly) > static_cast<unsigned>(kTileMask)) {
        tx += lx >> kTileBits;  // -1 or +1 (arithmetic shift), 0 for the other axis
        ty += ly >> kTileBits;
        lx &= kTileMask;
        ly &= kTileMask;
        tile = TileFor(tx, ty);
      }
    }
    information_delta_ += information;
    // Rounding may, rarely, make the walk end next to 'end': the end point's
    // cell still gets its update.
    if (hit) {
      AddHit(end, end_m);
    } else {
      Update(CellFor(end), miss_);
    }
  }

 private:
  Tile* TileFor(int tx, int ty) {
    if (tile_ == nullptr || tx != tile_x_ || ty != tile_y_) {
      tile_ = grid_.MutableTile(tx, ty);
      tile_x_ = tx;
      tile_y_ = ty;
    }
    return tile_;
  }
  Cell& CellFor(const CellIndex& c) {
    return TileFor(c.x >> kTileBits, c.y >> kTileBits)->cells[LocalIndex(c)];
  }

  // Log-odds update (clamped) of 'cell', a cell of the tile CellFor() just
  // returned, swapping the cell's information term.
  void Update(Cell& cell, float delta) {
    const float old = cell.log_odds;
    const float updated = std::clamp(old + delta, min_, max_);
    known_cells_ += cell.observations == 0;
    cell.observations += cell.observations != kSaturated;
    if (updated == old) return;
    const double change = table_(updated) - table_(old);
    cell.log_odds = updated;
    tile_->information += change;
    information_delta_ += change;
  }

  OccupancyGrid& grid_;
  const InformationTable& table_;
  const float miss_, hit_, min_, max_;
  Tile* tile_ = nullptr;
  int tile_x_ = 0, tile_y_ = 0;
  double information_delta_ = 0.0;
  size_t known_cells_ = 0;  // cells this writer observed for the first time
};

bool GridOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (!(resolution_m > 0.0) || !std::isfinite(resolution_m)) {
    return fail("resolution_m must be > 0 and finite");
  }
  if (!(log_odds_hit > 0.0f) || !std::isfinite(log_odds_hit)) {
    return fail("log_odds_hit must be > 0 and finite");
  }
  if (!(log_odds_miss < 0.0f) || !std::isfinite(log_odds_miss)) {
    return fail("log_odds_miss must be < 0 and finite");
  }
  if (!(log_odds_min < 0.0f) || !(log_odds_max > 0.0f) || !std::isfinite(log_odds_min) ||
      !std::isfinite(log_odds_max)) {
    return fail("need log_odds_min < 0 < log_odds_max, both finite");
  }
  if (!(max_integration_range_m > 0.0)) return fail("max_integration_range_m must be > 0");
  if (!InOpenUnit(occupied_probability) || !InOpenUnit(free_probability) ||
      !(free_probability <= 0.5) || !(occupied_probability >= 0.5)) {
    return fail("need 0 < free_probability <= 0.5 <= occupied_probability < 1");
  }
  if (!(entropy_reference_area_m2 > 0.0) || !std::isfinite(entropy_reference_area_m2)) {
    return fail("entropy_reference_area_m2 must be > 0 and finite");
  }
  return true;
}

OccupancyGrid::OccupancyGrid(const GridOptions& options) : options_(options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("grid options: " + why);
  cell_area_m2_ = options.resolution_m * options.resolution_m;
  occupied_log_odds_ = static_cast<float>(Logit(options.occupied_probability));
  free_log_odds_ = static_cast<float>(Logit(options.free_probability));
  const double max_abs = std::max(-options.log_odds_min, options.log_odds_max);
  information_table_ = std::make_shared<const InformationTable>(max_abs, cell_area_m2_);
}

void OccupancyGrid::AddLogOdds(const CellIndex& c, float delta) {
  assert(std::isfinite(delta));
  ExtendBounds(c);
  Writer(this).AddLogOdds(c, delta);
}

void OccupancyGrid::AddHit(const CellIndex& c, const Eigen::Vector2d& end_point_m) {
  ExtendBounds(c);
  Writer(this).AddHit(c, end_point_m);
}

void OccupancyGrid::IntegrateBeam(const Eigen::Vector2d& origin_m, const Eigen::Vector2d& end_m,
                                  bool hit) {
  assert(origin_m.allFinite() && end_m.allFinite());
  Writer(this).Beam(origin_m, end_m, hit);
}

void OccupancyGrid::IntegrateScan(const std::vector<double>& ranges_m, double angle_min_rad,
                                  double angle_increment_rad, double max_range_m,
                                  const Pose2& pose_map_laser) {
  assert(pose_map_laser.IsFinite() && std::isfinite(angle_min_rad) &&
         std::isfinite(angle_increment_rad));
  if (!pose_map_laser.IsFinite()) return;
  const double scan_max_m =
      max_range_m > 0.0 ? max_range_m : std::numeric_limits<double>::infinity();
  const double clear_m = std::min(scan_max_m, options_.max_integration_range_m);
  const Eigen::Vector2d origin = pose_map_laser.translation();
  // Beam directions by rotating the first one by the increment, instead of a
  // sin/cos per beam (the error after 361 beams is ~1e-14 rad).
  const double a0 = pose_map_laser.yaw + angle_min_rad;
  Eigen::Vector2d dir(std::cos(a0), std::sin(a0));
  const double ci = std::cos(angle_increment_rad), si = std::sin(angle_increment_rad);
  Writer writer(this);
  for (const double r : ranges_m) {
    if (r > 0.0) {  // false for NaN too
      const bool hit = r < scan_max_m && r <= options_.max_integration_range_m;
      const double length_m = hit ? r : clear_m;
      writer.Beam(origin, origin + length_m * dir, hit);
    }
    dir = Eigen::Vector2d(ci * dir.x() - si * dir.y(), si * dir.x() + ci * dir.y());
  }
}

double OccupancyGrid::Entropy() const {
  return kLn2 * options_.entropy_reference_area_m2 - information_nats_m2_;
}

double OccupancyGrid::BinaryEntropy(double p) {
  if (!InOpenUnit(p)) return 0.0;
  return -p * std::log(p) - (1.0 - p) * std::log1p(-p);
}

bool OccupancyGrid::Bounds(CellIndex* min, CellIndex* max) const {
  if (!has_known_) {
    *min = {0, 0};
    *max = {-1, -1};
    return false;
  }
  *min = known_min_;
  *max = known_max_;
  return true;
}

size_t OccupancyGrid::NumTiles() const {
  return static_cast<size_t>(std::count_if(tiles_.begin(), tiles_.end(),
                                           [](const std::shared_ptr<Tile>& t) { return !!t; }));
}

size_t OccupancyGrid::NumUniqueTiles() const {
  return static_cast<size_t>(
      std::count_if(tiles_.begin(), tiles_.end(),
                    [](const std::shared_ptr<Tile>& t) { return t.use_count() == 1; }));
}

size_t OccupancyGrid::MemoryBytes() const {
  return NumTiles() * sizeof(Tile) + tiles_.capacity() * sizeof(std::shared_ptr<Tile>);
}

OccupancyMap OccupancyGrid::ToOccupancyMap(int margin_cells) const {
  assert(margin_cells >= 0);
  CellIndex lo, hi;
  if (!Bounds(&lo, &hi)) return OccupancyMap();
  const int m = std::max(margin_cells, 0);
  lo = {lo.x - m, lo.y - m};
  hi = {hi.x + m, hi.y + m};
  GridGeometry geometry;
  geometry.resolution_m = options_.resolution_m;
  geometry.origin_m = options_.resolution_m * Eigen::Vector2d(lo.x, lo.y);
  geometry.width = hi.x - lo.x + 1;
  geometry.height = hi.y - lo.y + 1;
  OccupancyMap map(geometry, OccupancyMap::kUnknown);
  for (int y = 0; y < geometry.height; ++y) {
    for (int x = 0; x < geometry.width; ++x) {
      const Cell& cell = At({lo.x + x, lo.y + y});
      if (cell.observations == 0) continue;
      map.set({x, y}, static_cast<int8_t>(std::lround(100.0 * Logistic(cell.log_odds))));
    }
  }
  return map;
}

OccupancyGrid::Tile* OccupancyGrid::MutableTile(int tx, int ty) {
  GrowToInclude(tx, ty);
  std::shared_ptr<Tile>& slot =
      tiles_[static_cast<size_t>(ty - tile_min_y_) * tiles_w_ + (tx - tile_min_x_)];
  if (slot == nullptr) {
    slot = NewTile(nullptr);
  } else if (slot.use_count() > 1) {
    slot = NewTile(slot.get());  // copy-on-write
  } else {
    // Sole owner now, possibly because another grid on another thread just
    // dropped its reference (shared_ptr's decrement releases): use_count()
    // is a relaxed load, so acquire before writing the tile in place.
    std::atomic_thread_fence(std::memory_order_acquire);
  }
  return slot.get();
}

std::shared_ptr<OccupancyGrid::Tile> OccupancyGrid::NewTile(const Tile* copy_of) {
  TilePool& pool = TilePool::Instance();
  void* memory = pool.Allocate(sizeof(Tile));
  Tile* tile = copy_of != nullptr ? new (memory) Tile(*copy_of) : new (memory) Tile();
  // Tile is trivially destructible: giving the memory back is all there is.
  static_assert(std::is_trivially_destructible_v<Tile>);
  return std::shared_ptr<Tile>(tile, [](Tile* t) { TilePool::Instance().Release(t); });
}

void OccupancyGrid::GrowToInclude(int tx, int ty) {
  const bool empty = tiles_w_ == 0;
  if (!empty && tx >= tile_min_x_ && tx < tile_min_x_ + tiles_w_ && ty >= tile_min_y_ &&
      ty < tile_min_y_ + tiles_h_) {
    return;
  }
  // Grow by at least half the current extent (and 2 tiles) on the side that
  // needs it, so a robot driving off the array re-allocates it O(log) times.
  // Only the pointer array moves; tiles (and Writer's Tile*) stay put.
  auto grow = [](int lo, int n, int t, int* new_lo, int* new_n) {
    const int slack = std::max(2, n / 2);
    int hi = lo + n;  // exclusive
    if (n == 0) {
      lo = t;
      hi = t + 1;
    } else if (t < lo) {
      lo = std::min(t, lo - slack);
    } else if (t >= hi) {
      hi = std::max(t + 1, hi + slack);
    }
    *new_lo = lo;
    *new_n = hi - lo;
  };
  int x0, w, y0, h;
  grow(tile_min_x_, tiles_w_, tx, &x0, &w);
  grow(tile_min_y_, tiles_h_, ty, &y0, &h);
  std::vector<std::shared_ptr<Tile>> tiles(static_cast<size_t>(w) * h);
  for (int y = 0; y < tiles_h_; ++y) {
    for (int x = 0; x < tiles_w_; ++x) {
      tiles[static_cast<size_t>(y + tile_min_y_ - y0) * w + (x + tile_min_x_ - x0)] =
          std::move(tiles_[static_cast<size_t>(y) * tiles_w_ + x]);
    }
  }
  tiles_ = std::move(tiles);
  tile_min_x_ = x0;
  tile_min_y_ = y0;
  tiles_w_ = w;
  tiles_h_ = h;
}

void OccupancyGrid::ExtendBounds(const CellIndex& c) {
  if (!has_known_) {
    known_min_ = known_max_ = c;
    has_known_ = true;
    return;
  }
  known_min_ = {std::min(known_min_.x, c.x), std::min(known_min_.y, c.y)};
  known_max_ = {std::max(known_max_.x, c.x), std::max(known_max_.y, c.y)};
}

}  // namespace sightline::grid
