// The per-particle occupancy grid of the RBPF (Stachniss et al. 2005, Sec.
// III: each particle carries its own map).
//
// Representation: log-odds occupancy per cell (Moravec & Elfes 1985; Thrun,
// Burgard, Fox 2005, Sec. 9.2, Table 9.1) plus, per cell, the running mean of
// the beam end points that fell into it. The mean gives the scan matcher
// sub-cell wall positions (GMapping's PointAccumulator does the same,
// Grisetti et al. 2007, Sec. IV), so a 5 cm grid can localize to millimetres.
//
// Storage: square tiles of cells held by shared_ptr and copied on first write
// (copy-on-write). Copying a grid copies only the tile pointers, so particles
// created by resampling share everything they have not changed since, and a
// resampling step never copies a whole map. The grid grows in any direction
// as the robot explores; cells never written are unknown (log-odds 0, p 0.5).
//
// Entropy (Stachniss et al. 2005, Eq. 12): H(m) = sum_c H(p_c) * A_c with the
// binary entropy H(p) = -p ln p - (1-p) ln(1-p) in nats and A_c the cell area,
// so the value does not depend on the resolution (the paper's suggestion
// below Eq. 12). An unbounded grid has unbounded entropy, so it is computed
// over a fixed reference region: Entropy() = ln(2) * reference_area_m2 -
// Information(), where Information() = sum over known cells of
// (ln 2 - H(p_c)) * A_c is kept up to date incrementally by every cell write.
// Differences of Entropy() (what exploration uses) do not depend on the
// reference area. A write looks (ln 2 - H) up in a cubic Hermite table over
// the clamped log-odds range (error < 1e-11 nats per cell), not exp/log.
//
// Threads: a grid is written by one thread at a time; grids that share tiles
// may be read and written from different threads (copy-on-write decides by
// use_count, and tile memory comes from a mutex-guarded recycling pool).
#ifndef SIGHTLINE_ESTIMATION_GRID_OCCUPANCY_GRID_H_
#define SIGHTLINE_ESTIMATION_GRID_OCCUPANCY_GRID_H_

#include <Eigen/Core>
#include <array>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "estimation/geometry/occupancy_map.h"
#include "estimation/geometry/pose2.h"

namespace sightline::grid {

struct GridOptions {
  double resolution_m = 0.05;
  // Inverse sensor model in log-odds: an end point adds log_odds_hit to its
  // cell, a cell a beam passes through adds log_odds_miss. The defaults are
  // p = 0.7 for a hit and p = 0.4 for a pass (Thrun et al. 2005, Table 9.1
  // uses the same form); clamping keeps cells able to change their mind
  // (Yguel, Aycard, Laugier 2007).
  float log_odds_hit = 0.847f;    // ln(0.7/0.3)
  float log_odds_miss = -0.405f;  // ln(0.4/0.6)
  float log_odds_min = -2.0f;     // p = 0.12
  float log_odds_max = 3.5f;      // p = 0.97
  // Beams are integrated up to this range; longer returns and no-return
  // beams clear the cells up to it (and never past the scan's max range)
  // and mark nothing.
  double max_integration_range_m = 20.0;
  // Occupied / free classification used by the scan matcher and exports:
  // occupied when p > occupied_probability, free when p < free_probability.
  // free_probability <= 0.5 <= occupied_probability, so unknown is neither.
  double occupied_probability = 0.65;
  double free_probability = 0.35;
  // Reference region for Entropy(), m^2 (60 m x 60 m by default).
  double entropy_reference_area_m2 = 3600.0;

  bool IsValid(std::string* why) const;
};

// What a cell holds. 'hit_mean' is the mean end point of the hits in the
// cell, relative to the cell's lower-left corner, in cells ([0, 1)^2).
struct Cell {
  float log_odds = 0.0f;
  float hit_mean_x = 0.5f;
  float hit_mean_y = 0.5f;
  uint16_t hits = 0;          // saturates; the mean then keeps moving by 1/65535 per hit
  uint16_t observations = 0;  // writes: beams that ended in or crossed the cell; saturates
};

class OccupancyGrid {
 public:
  static constexpr int kTileBits = 6;  // 64 x 64 cells per tile
  static constexpr int kTileSize = 1 << kTileBits;
  static constexpr int kTileMask = kTileSize - 1;

  // Throws InputError when !options.IsValid().
  explicit OccupancyGrid(const GridOptions& options);
  // Copies share all tiles (cheap); the first write to a shared tile copies it.
  OccupancyGrid(const OccupancyGrid&) = default;
  OccupancyGrid& operator=(const OccupancyGrid&) = default;

  const GridOptions& options() const { return options_; }
  double resolution_m() const { return options_.resolution_m; }

  // World <-> cell, for an infinite grid whose cell (0, 0) has its lower-left
  // corner at the world origin. Same arithmetic as GridGeometry (origin 0),
  // so beams traced with TraverseSegment end in WorldToCell(end).
  CellIndex WorldToCell(const Eigen::Vector2d& p) const {
    return {static_cast<int>(std::floor(p.x() / options_.resolution_m)),
            static_cast<int>(std::floor(p.y() / options_.resolution_m))};
  }
  Eigen::Vector2d CellCenter(const CellIndex& c) const {
    return options_.resolution_m * Eigen::Vector2d(c.x + 0.5, c.y + 0.5);
  }

  // Reads; never allocate. Unknown cells read as Cell{} (log-odds 0). These
  // are inline: the scan matcher calls them ~10^9 times per run.
  const Cell& At(const CellIndex& c) const {
    const Tile* t = FindTile(c.x >> kTileBits, c.y >> kTileBits);
    return t != nullptr ? t->cells[LocalIndex(c)] : kUnknownCell;
  }
  // Logistic of the log-odds (float exp: ~1e-7 relative).
  double Probability(const CellIndex& c) const { return 1.0f / (1.0f + std::exp(-At(c).log_odds)); }
  // Log-odds compared with the thresholds' log-odds: no exp.
  bool IsOccupied(const CellIndex& c) const { return At(c).log_odds > occupied_log_odds_; }
  bool IsFree(const CellIndex& c) const { return At(c).log_odds < free_log_odds_; }
  bool IsKnown(const CellIndex& c) const { return At(c).observations > 0; }
  // Fast neighbourhood reads (the scan matcher's inner loop): when the cells
  // [lo, hi] all lie in one tile, sets *one_tile and returns that tile's
  // cells (nullptr if the tile does not exist: every cell unknown), indexed
  // by LocalIndex. Otherwise *one_tile = false: read cell by cell with At.
  const Cell* TileCells(const CellIndex& lo, const CellIndex& hi, bool* one_tile) const {
    const int tx = lo.x >> kTileBits, ty = lo.y >> kTileBits;
    *one_tile = tx == (hi.x >> kTileBits) && ty == (hi.y >> kTileBits);
    if (!*one_tile) return nullptr;
    const Tile* t = FindTile(tx, ty);
    return t != nullptr ? t->cells.data() : nullptr;
  }
  static int LocalIndex(const CellIndex& c) {
    return ((c.y & kTileMask) << kTileBits) | (c.x & kTileMask);
  }
  float occupied_log_odds() const { return occupied_log_odds_; }
  // The world position of the cell's mean hit (the cell centre if no hits).
  Eigen::Vector2d HitPosition(const CellIndex& c) const {
    const Cell& cell = At(c);
    return options_.resolution_m * Eigen::Vector2d(c.x + cell.hit_mean_x, c.y + cell.hit_mean_y);
  }

  // Writes (copy-on-write); each counts as one observation of the cell.
  // Adds 'delta' to the cell's log-odds, clamped to [log_odds_min, log_odds_max].
  void AddLogOdds(const CellIndex& c, float delta);
  // A beam end point in cell 'c': adds log_odds_hit and folds 'end_point_m'
  // into the cell's hit mean ('end_point_m' should lie in 'c'; it is clamped
  // into the cell).
  void AddHit(const CellIndex& c, const Eigen::Vector2d& end_point_m);
  // One beam from 'origin_m' to 'end_m': every cell before the end cell gets
  // log_odds_miss; the end cell gets a hit when 'hit', else a miss too.
  void IntegrateBeam(const Eigen::Vector2d& origin_m, const Eigen::Vector2d& end_m, bool hit);
  // A whole scan from the laser pose in the map frame. Ranges >= the scan's
  // max range (including +inf), or beyond max_integration_range_m, clear up
  // to min(max_range_m, max_integration_range_m) and mark nothing. NaN and
  // non-positive ranges carry no information and are skipped. A
  // non-positive 'max_range_m' means the scan has no max-range readings.
  void IntegrateScan(const std::vector<double>& ranges_m, double angle_min_rad,
                     double angle_increment_rad, double max_range_m, const Pose2& pose_map_laser);

  // Stachniss et al. 2005, Eq. 12, area-weighted (see the file comment).
  double Entropy() const;
  double Information() const { return information_nats_m2_; }
  // Cells observed at least once, and their area.
  size_t NumKnownCells() const { return known_cells_; }
  double KnownAreaM2() const { return static_cast<double>(known_cells_) * cell_area_m2_; }
  static double BinaryEntropy(double p);  // nats

  // Known-cell bounding box (empty grid: an empty box).
  bool Bounds(CellIndex* min, CellIndex* max) const;
  size_t NumTiles() const;
  size_t NumUniqueTiles() const;  // tiles this grid does not share with any copy
  // Of the tiles this grid references (shared ones included) plus its tile
  // pointer array.
  size_t MemoryBytes() const;

  // The known part as a map_server-style map (0 free .. 100 occupied, -1
  // unknown), cropped to Bounds() plus 'margin_cells'. An empty grid gives
  // an empty map.
  OccupancyMap ToOccupancyMap(int margin_cells = 2) const;

 private:
  struct Tile {
    std::array<Cell, kTileSize * kTileSize> cells;
    double information = 0.0;  // sum over the tile's cells of (ln2 - H) * area
  };
  struct InformationTable;
  class Writer;

  static constexpr Cell kUnknownCell{};
  // Tile coordinates are floor(cell / kTileSize): '>>' on negative ints is
  // an arithmetic shift (GCC, Clang; guaranteed from C++20).
  const Tile* FindTile(int tx, int ty) const {
    const unsigned ix = static_cast<unsigned>(tx - tile_min_x_);
    const unsigned iy = static_cast<unsigned>(ty - tile_min_y_);
    if (ix >= static_cast<unsigned>(tiles_w_) || iy >= static_cast<unsigned>(tiles_h_)) {
      return nullptr;
    }
    return tiles_[iy * static_cast<unsigned>(tiles_w_) + ix].get();
  }
  Tile* MutableTile(int tx, int ty);                          // allocates / unshares
  static std::shared_ptr<Tile> NewTile(const Tile* copy_of);  // from a recycling pool
  void GrowToInclude(int tx, int ty);
  void ExtendBounds(const CellIndex& c);

  GridOptions options_;
  double cell_area_m2_;
  float occupied_log_odds_;  // logit(occupied_probability)
  float free_log_odds_;      // logit(free_probability)
  // (ln2 - H(p(l))) * cell area as a function of l; shared by copies.
  std::shared_ptr<const InformationTable> information_table_;
  // Tiles in a dense row-major array over [tile_min_x_, +tiles_w_) x [tile_min_y_, +tiles_h_).
  std::vector<std::shared_ptr<Tile>> tiles_;
  int tile_min_x_ = 0, tile_min_y_ = 0, tiles_w_ = 0, tiles_h_ = 0;
  CellIndex known_min_, known_max_;  // valid when has_known_
  bool has_known_ = false;
  double information_nats_m2_ = 0.0;
  size_t known_cells_ = 0;
};

}  // namespace sightline::grid

#endif  // SIGHTLINE_ESTIMATION_GRID_OCCUPANCY_GRID_H_
