#include "estimation/grid/occupancy_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <set>
#include <utility>
#include <vector>

#include "estimation/geometry/random.h"
#include "tests/support/test_support.h"

namespace sightline::grid {
namespace {

constexpr double kLn2 = 0.69314718055994530942;

// --- Independent references (deliberately not using the grid's code) ---

double ExactProbability(float log_odds) { return 1.0 / (1.0 + std::exp(-double{log_odds})); }

double ReferenceEntropy(double p) {  // Stachniss et al. 2005, Eq. 12, one cell
  if (p <= 0.0 || p >= 1.0) return 0.0;
  return -p * std::log(p) - (1.0 - p) * std::log(1.0 - p);
}

// sum over known cells of (ln2 - H(p_c)) * A_c, by visiting every cell of the bounds.
double BruteForceInformation(const OccupancyGrid& grid) {
  CellIndex lo, hi;
  if (!grid.Bounds(&lo, &hi)) return 0.0;
  const double area = grid.resolution_m() * grid.resolution_m();
  double sum = 0.0;
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) {
      const Cell& c = grid.At({x, y});
      if (c.observations == 0) continue;
      sum += (kLn2 - ReferenceEntropy(ExactProbability(c.log_odds))) * area;
    }
  }
  return sum;
}

size_t CountKnown(const OccupancyGrid& grid) {
  CellIndex lo, hi;
  if (!grid.Bounds(&lo, &hi)) return 0;
  size_t n = 0;
  for (int y = lo.y; y <= hi.y; ++y) {
    for (int x = lo.x; x <= hi.x; ++x) n += grid.IsKnown({x, y}) ? 1 : 0;
  }
  return n;
}

// The cells a segment passes through, found by dense sampling (the test
// segments avoid passing exactly through cell corners).
std::set<std::pair<int, int>> SampledCells(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                           double res) {
  std::set<std::pair<int, int>> cells;
  const int n = 200000;
  for (int i = 0; i <= n; ++i) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(i) / n);
    cells.insert(
        {static_cast<int>(std::floor(p.x() / res)), static_cast<int>(std::floor(p.y() / res))});
  }
  return cells;
}

// An axis-aligned rectangular room. The walls lie mid-cell at 5 cm and at a
// quarter cell at 10 cm, so no end point falls on a cell boundary.
struct Room {
  double x0 = -4.975, y0 = -3.975, x1 = 5.025, y1 = 4.025;

  // Exact distance from inside point 'o' along 'd' (unit) to the walls.
  double Cast(const Eigen::Vector2d& o, const Eigen::Vector2d& d) const {
    double t = std::numeric_limits<double>::infinity();
    if (d.x() > 0) t = std::min(t, (x1 - o.x()) / d.x());
    if (d.x() < 0) t = std::min(t, (x0 - o.x()) / d.x());
    if (d.y() > 0) t = std::min(t, (y1 - o.y()) / d.y());
    if (d.y() < 0) t = std::min(t, (y0 - o.y()) / d.y());
    return t;
  }
};

constexpr int kBeams = 361;
constexpr double kFovRad = M_PI;
constexpr double kIncrementRad = kFovRad / (kBeams - 1);
constexpr double kScanMaxRangeM = 80.0;

void ScanRoom(const Room& room, const Pose2& pose_map_laser, OccupancyGrid* grid) {
  std::vector<double> ranges(kBeams);
  for (int i = 0; i < kBeams; ++i) {
    const double a = pose_map_laser.yaw - kFovRad / 2 + i * kIncrementRad;
    ranges[i] = room.Cast(pose_map_laser.translation(), {std::cos(a), std::sin(a)});
  }
  grid->IntegrateScan(ranges, -kFovRad / 2, kIncrementRad, kScanMaxRangeM, pose_map_laser);
}

// Seeded poses at least 1 m from the walls, yaw uniform.
std::vector<Pose2> RoomPoses(const Room& room, int n, uint64_t seed) {
  Rng rng(seed);
  std::vector<Pose2> poses;
  for (int i = 0; i < n; ++i) {
    poses.emplace_back(rng.Uniform(room.x0 + 1.0, room.x1 - 1.0),
                       rng.Uniform(room.y0 + 1.0, room.y1 - 1.0), rng.Uniform(-M_PI, M_PI));
  }
  return poses;
}

GridOptions Options(double resolution_m = 0.05) {
  GridOptions o;
  o.resolution_m = resolution_m;
  return o;
}

// --- Options, conversions, reads ---

TEST(GridOptions, ValidatesEveryField) {
  std::string why;
  EXPECT_TRUE(GridOptions().IsValid(&why)) << why;
  GridOptions o;
  o.resolution_m = 0.0;
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("resolution_m"), std::string::npos);
  o = GridOptions();
  o.log_odds_miss = 0.1f;
  EXPECT_FALSE(o.IsValid(&why));
  o = GridOptions();
  o.log_odds_min = 0.5f;
  EXPECT_FALSE(o.IsValid(&why));
  o = GridOptions();
  o.free_probability = 0.6;  // unknown cells would read as free
  EXPECT_FALSE(o.IsValid(&why));
  EXPECT_NE(why.find("free_probability"), std::string::npos);
  o = GridOptions();
  o.entropy_reference_area_m2 = -1.0;
  EXPECT_FALSE(o.IsValid(nullptr));
  EXPECT_TRUE(testing::ThrowsInputError([&] { OccupancyGrid g(o); },
                                        {"grid options", "entropy_reference_area_m2"}));
}

TEST(OccupancyGrid, WorldToCellIsFloorOnAnInfiniteGrid) {
  const OccupancyGrid grid(Options(0.05));
  EXPECT_EQ(grid.WorldToCell({0.0, 0.0}), (CellIndex{0, 0}));
  EXPECT_EQ(grid.WorldToCell({0.049, 0.051}), (CellIndex{0, 1}));
  EXPECT_EQ(grid.WorldToCell({-0.01, -0.06}), (CellIndex{-1, -2}));
  EXPECT_EQ(grid.WorldToCell({-1000.01, 2000.0}), (CellIndex{-20001, 40000}));
  const Eigen::Vector2d c = grid.CellCenter({-1, 2});
  EXPECT_NEAR(c.x(), -0.025, 1e-15);
  EXPECT_NEAR(c.y(), 0.125, 1e-15);
  EXPECT_EQ(grid.WorldToCell(grid.CellCenter({-7, 9})), (CellIndex{-7, 9}));
}

TEST(OccupancyGrid, UnknownCellsReadAsDefaultWithoutAllocating) {
  const OccupancyGrid grid(Options());
  for (const CellIndex c : {CellIndex{0, 0}, CellIndex{-100000, 5}, CellIndex{64, -64}}) {
    EXPECT_EQ(grid.At(c).log_odds, 0.0f);
    EXPECT_EQ(grid.At(c).observations, 0);
    EXPECT_EQ(grid.At(c).hits, 0);
    EXPECT_DOUBLE_EQ(grid.Probability(c), 0.5);
    EXPECT_FALSE(grid.IsKnown(c));
    EXPECT_FALSE(grid.IsOccupied(c));
    EXPECT_FALSE(grid.IsFree(c));
    EXPECT_NEAR((grid.HitPosition(c) - grid.CellCenter(c)).norm(), 0.0, 1e-15);
  }
  EXPECT_EQ(grid.NumTiles(), 0u);
  EXPECT_EQ(grid.MemoryBytes(), 0u);
  CellIndex lo, hi;
  EXPECT_FALSE(grid.Bounds(&lo, &hi));
  EXPECT_TRUE(grid.ToOccupancyMap().empty());
}

TEST(OccupancyGrid, ClassificationMatchesProbabilityThresholds) {
  OccupancyGrid grid(Options());
  // One cell per log-odds value from -2 to 3.5.
  for (int i = 0; i <= 550; ++i) grid.AddLogOdds({i, 0}, -2.0f + 0.01f * i);
  for (int i = 0; i <= 550; ++i) {
    const CellIndex c{i, 0};
    const double p = ExactProbability(grid.At(c).log_odds);
    EXPECT_NEAR(grid.Probability(c), p, 1e-6);
    if (std::abs(p - 0.65) > 1e-6) {
      EXPECT_EQ(grid.IsOccupied(c), p > 0.65) << p;
    }
    if (std::abs(p - 0.35) > 1e-6) {
      EXPECT_EQ(grid.IsFree(c), p < 0.35) << p;
    }
  }
}

// --- Beams and scans ---

TEST(OccupancyGrid, BeamMarksFreeCellsAlongItAndTheEndCellOccupied) {
  const GridOptions o = Options(0.05);
  OccupancyGrid grid(o);
  // Along row 0 from the centre of cell 0 to the centre of cell 20.
  grid.IntegrateBeam({0.025, 0.025}, {1.025, 0.025}, true);
  for (int x = 0; x < 20; ++x) {
    EXPECT_EQ(grid.At({x, 0}).log_odds, o.log_odds_miss) << x;
    EXPECT_EQ(grid.At({x, 0}).observations, 1);
    EXPECT_EQ(grid.At({x, 0}).hits, 0);
    EXPECT_NEAR(grid.Probability({x, 0}), 0.4, 1e-3);
    EXPECT_FALSE(grid.IsFree({x, 0}));  // one pass (p 0.4) is not yet free
  }
  EXPECT_EQ(grid.At({20, 0}).log_odds, o.log_odds_hit);
  EXPECT_EQ(grid.At({20, 0}).hits, 1);
  EXPECT_NEAR(grid.Probability({20, 0}), 0.7, 1e-3);
  EXPECT_TRUE(grid.IsOccupied({20, 0}));
  EXPECT_FALSE(grid.IsKnown({21, 0}));
  EXPECT_FALSE(grid.IsKnown({10, 1}));
  EXPECT_FALSE(grid.IsKnown({10, -1}));
  EXPECT_EQ(CountKnown(grid), 21u);
  // Three passes make a cell free (p 0.23 < 0.35).
  grid.IntegrateBeam({0.025, 0.025}, {1.025, 0.025}, true);
  grid.IntegrateBeam({0.025, 0.025}, {1.025, 0.025}, true);
  EXPECT_TRUE(grid.IsFree({5, 0}));
}

TEST(OccupancyGrid, DiagonalBeamsVisitExactlyTheCellsTheyCross) {
  const double res = 0.05;
  const std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> beams = {
      {{0.0123, 0.0371}, {1.2345, 0.7891}},    // up-right, crosses a tile column
      {{0.0123, 0.0371}, {-1.1111, -0.4567}},  // down-left into negative cells
      {{3.1999, -0.0012}, {3.2871, 4.0013}},   // almost vertical, across tiles
  };
  for (const auto& [a, b] : beams) {
    OccupancyGrid grid(Options(res));
    grid.IntegrateBeam(a, b, true);
    const auto expected = SampledCells(a, b, res);
    EXPECT_EQ(CountKnown(grid), expected.size());
    const CellIndex end = grid.WorldToCell(b);
    for (const auto& [x, y] : expected) {
      ASSERT_TRUE(grid.IsKnown({x, y})) << x << "," << y;
      const int expected_hits = CellIndex{x, y} == end ? 1 : 0;
      EXPECT_EQ(grid.At({x, y}).hits, expected_hits);
    }
    EXPECT_NEAR(grid.Information(), BruteForceInformation(grid), 1e-12);
  }
}

// The grid walks beams with its own tile-aware traversal: it must visit
// exactly the cells of TraverseSegment (estimation/geometry), in any
// direction, across tiles, along cell boundaries and through cell corners.
TEST(OccupancyGrid, BeamsVisitTheCellsOfTraverseSegment) {
  const double res = 0.05;
  const GridGeometry geometry{res, Eigen::Vector2d::Zero(), 0, 0};
  std::vector<std::pair<Eigen::Vector2d, Eigen::Vector2d>> beams = {
      {{0.0, 0.0}, {1.0, 0.0}},      // along a row boundary
      {{0.0, 0.0}, {0.0, -1.0}},     // along a column boundary, downwards
      {{0.0, 0.0}, {-1.0, -1.0}},    // through every corner
      {{0.5, 0.5}, {3.7, 3.7}},      // through corners, across a tile corner
      {{0.01, 0.02}, {0.01, 0.02}},  // zero length
      {{0.01, 0.02}, {0.04, 0.03}},  // inside one cell
  };
  Rng rng(5);
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d a(rng.Uniform(-5.0, 5.0), rng.Uniform(-5.0, 5.0));
    const double angle = rng.Uniform(-M_PI, M_PI), length = rng.Uniform(0.0, 3.0);
    beams.push_back({a, a + length * Eigen::Vector2d(std::cos(angle), std::sin(angle))});
  }
  const GridOptions o = Options(res);
  for (const auto& [a, b] : beams) {
    OccupancyGrid grid(o);
    grid.IntegrateBeam(a, b, true);
    std::vector<CellIndex> expected;
    TraverseSegment(geometry, a, b, [&](const CellIndex& c) {
      expected.push_back(c);
      return true;
    });
    ASSERT_EQ(CountKnown(grid), expected.size()) << a.transpose() << " -> " << b.transpose();
    ASSERT_EQ(expected.back(), grid.WorldToCell(b));
    for (size_t k = 0; k < expected.size(); ++k) {
      const bool last = k + 1 == expected.size();
      ASSERT_EQ(grid.At(expected[k]).log_odds, last ? o.log_odds_hit : o.log_odds_miss)
          << a.transpose() << " -> " << b.transpose() << " cell " << k;
      ASSERT_EQ(grid.At(expected[k]).observations, 1);
    }
  }
}

TEST(OccupancyGrid, ScanBeamsFollowThePoseAndSkipInvalidRanges) {
  OccupancyGrid grid(Options(0.05));
  // Beams at +x, +y, -x, -y from a laser at the centre of cell (0, 0): NaN,
  // 0 and negative ranges carry no information; the -y beam ends 1 m down.
  const std::vector<double> ranges = {std::numeric_limits<double>::quiet_NaN(), 0.0, -1.0, 1.0};
  grid.IntegrateScan(ranges, 0.0, M_PI / 2, 80.0, Pose2(0.025, 0.025, 0.0));
  EXPECT_TRUE(grid.IsOccupied({0, -20}));
  EXPECT_EQ(grid.At({0, -20}).hits, 1);
  EXPECT_EQ(CountKnown(grid), 21u);
  EXPECT_FALSE(grid.IsKnown({1, 0}));
  EXPECT_FALSE(grid.IsKnown({0, 1}));
  EXPECT_FALSE(grid.IsKnown({-1, 0}));
  // A rotated laser pose: the first beam (angle 0) now points along +y.
  OccupancyGrid rotated(Options(0.05));
  rotated.IntegrateScan({1.0}, 0.0, 0.0, 80.0, Pose2(0.025, 0.025, M_PI / 2));
  EXPECT_TRUE(rotated.IsOccupied({0, 20}));
}

TEST(OccupancyGrid, MaxRangeBeamClearsAndMarksNothing) {
  const GridOptions o = Options(0.05);  // max_integration_range_m 20
  auto expect_cleared_row = [&](const OccupancyGrid& g, int last_known) {
    for (int x = 0; x <= last_known; ++x) {
      ASSERT_EQ(g.At({x, 0}).log_odds, o.log_odds_miss) << x;
      ASSERT_EQ(g.At({x, 0}).hits, 0) << x;
    }
    EXPECT_FALSE(g.IsKnown({last_known + 1, 0}));
    EXPECT_EQ(CountKnown(g), static_cast<size_t>(last_known + 1));
  };
  const Pose2 pose(0.025, 0.025, 0.0);
  {
    // A no-return reading (range == the scan's max range, 5 m): cleared to 5 m.
    OccupancyGrid grid(o);
    grid.IntegrateScan({5.0}, 0.0, 0.0, 5.0, pose);
    expect_cleared_row(grid, 100);
  }
  {
    // +inf reads as no return as well.
    OccupancyGrid grid(o);
    grid.IntegrateScan({std::numeric_limits<double>::infinity()}, 0.0, 0.0, 5.0, pose);
    expect_cleared_row(grid, 100);
  }
  {
    // A return beyond max_integration_range_m (30 m of 80): cleared to 20 m.
    OccupancyGrid grid(o);
    grid.IntegrateScan({30.0}, 0.0, 0.0, 80.0, pose);
    expect_cleared_row(grid, 400);
  }
  {
    // A return at exactly max_integration_range_m still marks its cell.
    OccupancyGrid grid(o);
    grid.IntegrateScan({20.0}, 0.0, 0.0, 80.0, pose);
    EXPECT_EQ(grid.At({400, 0}).hits, 1);
  }
}

TEST(OccupancyGrid, LogOddsAreClampedAndCountersSaturate) {
  const GridOptions o = Options();
  OccupancyGrid grid(o);
  const CellIndex c{3, -4};
  const Eigen::Vector2d inside = grid.CellCenter(c);
  for (int i = 0; i < 10; ++i) grid.AddHit(c, inside);
  EXPECT_EQ(grid.At(c).log_odds, o.log_odds_max);
  EXPECT_NEAR(grid.Probability(c), 1.0 / (1.0 + std::exp(-3.5)), 1e-6);
  for (int i = 0; i < 20; ++i) grid.AddLogOdds(c, o.log_odds_miss);
  EXPECT_EQ(grid.At(c).log_odds, o.log_odds_min);
  EXPECT_EQ(grid.At(c).observations, 30);
  EXPECT_EQ(grid.At(c).hits, 10);
  grid.AddLogOdds(c, 100.0f);
  EXPECT_EQ(grid.At(c).log_odds, o.log_odds_max);
  // Clamped cells can change their mind: five misses from the top.
  for (int i = 0; i < 5; ++i) grid.AddLogOdds(c, o.log_odds_miss);
  EXPECT_NEAR(grid.At(c).log_odds, 3.5f - 5 * 0.405f, 1e-6f);
  // 70000 writes: both counters stop at 65535.
  const CellIndex d{-1, 1};
  for (int i = 0; i < 70000; ++i) grid.AddHit(d, grid.CellCenter(d));
  EXPECT_EQ(grid.At(d).observations, 65535);
  EXPECT_EQ(grid.At(d).hits, 65535);
  EXPECT_NEAR(grid.Information(), BruteForceInformation(grid), 1e-12);
}

TEST(OccupancyGrid, HitMeanConvergesToTheSubCellEndPoint) {
  const Eigen::Vector2d points[] = {{0.0123, 0.0371}, {-0.0123, -0.0371}, {100.0123, -250.0371}};
  for (const Eigen::Vector2d& p : points) {
    OccupancyGrid grid(Options(0.05));
    const CellIndex c = grid.WorldToCell(p);
    for (int i = 0; i < 1000; ++i) grid.IntegrateBeam(p + Eigen::Vector2d(-2.0, 0.7), p, true);
    EXPECT_EQ(grid.At(c).hits, 1000);
    EXPECT_LT((grid.HitPosition(c) - p).norm(), 1e-4) << p.transpose();
    EXPECT_GE(grid.At(c).hit_mean_x, 0.0f);
    EXPECT_LT(grid.At(c).hit_mean_x, 1.0f);
  }
  // Two alternating end points average to their midpoint.
  OccupancyGrid grid(Options(0.05));
  const Eigen::Vector2d a(0.011, 0.012), b(0.039, 0.044);
  for (int i = 0; i < 500; ++i) {
    grid.AddHit({0, 0}, a);
    grid.AddHit({0, 0}, b);
  }
  EXPECT_LT((grid.HitPosition({0, 0}) - 0.5 * (a + b)).norm(), 1e-5);
}

TEST(OccupancyGrid, SaturatedHitMeanStillFollowsNewHits) {
  OccupancyGrid grid(Options(0.05));
  const Eigen::Vector2d a(0.01, 0.01), b(0.04, 0.04);
  for (int i = 0; i < 65535; ++i) grid.AddHit({0, 0}, a);
  EXPECT_LT((grid.HitPosition({0, 0}) - a).norm(), 1e-5);
  // The counter is saturated; 65535 more hits at b weight the old mean by
  // (1 - 1/65535)^65535 ~ 1/e.
  for (int i = 0; i < 65535; ++i) grid.AddHit({0, 0}, b);
  const Eigen::Vector2d expected = b + (a - b) * std::exp(-1.0);
  EXPECT_LT((grid.HitPosition({0, 0}) - expected).norm(), 0.02 * (b - a).norm());
}

// --- Copy-on-write and growth ---

TEST(OccupancyGrid, CopiesShareTilesUntilWritten) {
  OccupancyGrid grid(Options(0.05));
  // Cells 2 .. 180 of row 2: tiles (0, 0), (1, 0), (2, 0).
  grid.IntegrateBeam({0.1, 0.1}, {9.0, 0.1}, true);
  ASSERT_EQ(grid.NumTiles(), 3u);
  EXPECT_EQ(grid.NumUniqueTiles(), 3u);
  const Cell before = grid.At({10, 2});
  const double information_before = grid.Information();

  OccupancyGrid copy = grid;
  EXPECT_EQ(grid.NumUniqueTiles(), 0u);
  EXPECT_EQ(copy.NumUniqueTiles(), 0u);
  EXPECT_EQ(copy.MemoryBytes(), grid.MemoryBytes());

  // A write into tile (0, 0) of the copy clones just that tile.
  copy.AddLogOdds({10, 2}, 1.0f);
  EXPECT_EQ(copy.NumTiles(), 3u);
  EXPECT_EQ(copy.NumUniqueTiles(), 1u);
  EXPECT_EQ(grid.NumUniqueTiles(), 1u);  // its tile (0, 0) is no longer shared
  EXPECT_EQ(grid.At({10, 2}).log_odds, before.log_odds);
  EXPECT_EQ(grid.At({10, 2}).observations, before.observations);
  EXPECT_EQ(copy.At({10, 2}).log_odds, before.log_odds + 1.0f);
  EXPECT_EQ(copy.At({10, 2}).observations, before.observations + 1);
  EXPECT_EQ(grid.Information(), information_before);
  EXPECT_GT(copy.Information(), information_before);

  // A new tile in the copy does not appear in the original.
  copy.AddLogOdds({-100, -100}, 1.0f);
  EXPECT_EQ(copy.NumTiles(), 4u);
  EXPECT_EQ(grid.NumTiles(), 3u);
  EXPECT_FALSE(grid.IsKnown({-100, -100}));

  // Writes into the original leave the copy alone too.
  grid.IntegrateBeam({8.0, 0.1}, {8.5, 0.1}, true);
  EXPECT_EQ(copy.At({170, 2}).hits, 0);
  EXPECT_EQ(grid.At({170, 2}).hits, 1);
  EXPECT_EQ(grid.NumUniqueTiles(), 2u);  // tiles (0, 0) and (2, 0); (1, 0) still shared
  EXPECT_EQ(copy.NumUniqueTiles(), 3u);

  EXPECT_NEAR(grid.Information(), BruteForceInformation(grid), 1e-12);
  EXPECT_NEAR(copy.Information(), BruteForceInformation(copy), 1e-12);

  // Assignment shares as well; destroying the sharer makes tiles unique again.
  {
    OccupancyGrid assigned(Options(0.05));
    assigned = grid;
    EXPECT_EQ(grid.NumUniqueTiles(), 0u);
    EXPECT_EQ(assigned.At({170, 2}).hits, 1);
  }
  copy = OccupancyGrid(Options(0.05));
  EXPECT_EQ(grid.NumUniqueTiles(), grid.NumTiles());
}

TEST(OccupancyGrid, GrowsInEveryDirectionKeepingContents) {
  OccupancyGrid grid(Options(0.05));
  const std::vector<CellIndex> cells = {{0, 0},     {-1, -1},  {-500, 3}, {3, -500},
                                        {700, 700}, {-64, 63}, {63, -65}, {-2000, -2000}};
  for (size_t i = 0; i < cells.size(); ++i) {
    grid.AddLogOdds(cells[i], 0.1f * (i + 1));
    for (size_t j = 0; j <= i; ++j) {
      ASSERT_FLOAT_EQ(grid.At(cells[j]).log_odds, 0.1f * (j + 1)) << i << " " << j;
    }
  }
  EXPECT_EQ(grid.NumTiles(), cells.size());  // each lies in its own tile
  CellIndex lo, hi;
  ASSERT_TRUE(grid.Bounds(&lo, &hi));
  EXPECT_EQ(lo, (CellIndex{-2000, -2000}));
  EXPECT_EQ(hi, (CellIndex{700, 700}));
  // A long beam into negative x and y spans many tiles.
  OccupancyGrid beam(Options(0.05));
  const Eigen::Vector2d a(0.0123, 0.0371), b(-30.0071, -20.0013);
  beam.IntegrateBeam(a, b, true);
  EXPECT_EQ(CountKnown(beam), SampledCells(a, b, 0.05).size());
  EXPECT_TRUE(beam.IsOccupied(beam.WorldToCell(b)));
  EXPECT_EQ(beam.NumTiles(), beam.NumUniqueTiles());
}

// --- Entropy ---

TEST(OccupancyGrid, BinaryEntropyInNats) {
  EXPECT_EQ(OccupancyGrid::BinaryEntropy(0.0), 0.0);
  EXPECT_EQ(OccupancyGrid::BinaryEntropy(1.0), 0.0);
  EXPECT_NEAR(OccupancyGrid::BinaryEntropy(0.5), kLn2, 1e-15);
  EXPECT_NEAR(OccupancyGrid::BinaryEntropy(0.7), 0.6108643020548935, 1e-14);
  EXPECT_NEAR(OccupancyGrid::BinaryEntropy(0.3), OccupancyGrid::BinaryEntropy(0.7), 1e-15);
  EXPECT_NEAR(OccupancyGrid::BinaryEntropy(1e-300), 0.0, 1e-295);
}

TEST(OccupancyGrid, EmptyGridHasTheEntropyOfItsReferenceArea) {
  const OccupancyGrid grid(Options());
  EXPECT_EQ(grid.Information(), 0.0);
  EXPECT_DOUBLE_EQ(grid.Entropy(), kLn2 * 3600.0);
  GridOptions o;
  o.entropy_reference_area_m2 = 100.0;
  EXPECT_DOUBLE_EQ(OccupancyGrid(o).Entropy(), kLn2 * 100.0);
}

TEST(OccupancyGrid, IncrementalInformationMatchesEq12ForEveryLogOdds) {
  // One cell per log-odds value over the whole clamp range, plus each cell
  // rewritten once: the tabulated information must match Eq. 12.
  OccupancyGrid grid(Options(0.05));
  const int n = 20001;
  for (int i = 0; i < n; ++i) grid.AddLogOdds({i % 200, i / 200}, -2.0f + 5.5f * i / (n - 1));
  for (int i = 0; i < n; i += 7) grid.AddLogOdds({i % 200, i / 200}, -0.77f);
  const double brute = BruteForceInformation(grid);
  EXPECT_NEAR(grid.Information(), brute, 1e-12 * n);
  EXPECT_NEAR(grid.Entropy(), kLn2 * 3600.0 - brute, 1e-12 * n);
}

TEST(OccupancyGrid, ScanningARoomLowersEntropyAndKeepsInformationExact) {
  const Room room;
  OccupancyGrid grid(Options(0.05));
  const double h0 = grid.Entropy();
  // Not monotone scan by scan: a beam grazing a wall crosses wall cells
  // before its end cell and lowers their log-odds (the inverse sensor model
  // says so), but over the run the map only gets surer.
  std::vector<double> h;
  for (const Pose2& pose : RoomPoses(room, 20, 7)) {
    ScanRoom(room, pose, &grid);
    h.push_back(grid.Entropy());
  }
  EXPECT_GT(h0 - h[0], 1.0);
  EXPECT_LT(h[4], h[0]);
  EXPECT_LT(h[19], h[4]);
  // A 10 m x 8 m room seen from the inside: its 80 m^2 known and mostly free
  // (ln2 - H(0.12) = 0.33 nats per m^2 when saturated).
  EXPECT_GT(h0 - grid.Entropy(), 0.3 * 80.0);
  EXPECT_LT(h0 - grid.Entropy(), kLn2 * 84.0);
  const double brute = BruteForceInformation(grid);
  EXPECT_NEAR(grid.Information(), brute, 1e-9 * brute);
  EXPECT_NEAR(grid.Entropy(), h0 - brute, 1e-9 * brute);
  // The known-cell count is kept by the writes: it equals a recount.
  CellIndex lo, hi;
  ASSERT_TRUE(grid.Bounds(&lo, &hi));
  size_t known = 0;
  for (int y = lo.y; y <= hi.y; ++y)
    for (int x = lo.x; x <= hi.x; ++x) known += grid.IsKnown({x, y}) ? 1 : 0;
  EXPECT_EQ(grid.NumKnownCells(), known);
  EXPECT_NEAR(grid.KnownAreaM2(), known * 0.05 * 0.05, 1e-9);
  EXPECT_GT(grid.KnownAreaM2(), 70.0);
}

TEST(OccupancyGrid, EntropyDoesNotDependOnTheResolution) {
  const Room room;
  OccupancyGrid fine(Options(0.05));
  OccupancyGrid coarse(Options(0.10));
  for (const Pose2& pose : RoomPoses(room, 40, 11)) {
    ScanRoom(room, pose, &fine);
    ScanRoom(room, pose, &coarse);
  }
  // Four times as many cells at 5 cm, yet the same information within a few
  // percent (the walls' cells are twice as thick at 10 cm).
  EXPECT_GT(static_cast<double>(CountKnown(fine)) / CountKnown(coarse), 3.5);
  EXPECT_NEAR(fine.Information() / coarse.Information(), 1.0, 0.05)
      << fine.Information() << " vs " << coarse.Information();
}

// --- Export ---

TEST(OccupancyGrid, ToOccupancyMapOfAScannedRoom) {
  const Room room;
  const double res = 0.05;
  OccupancyGrid grid(Options(res));
  for (const Pose2& pose : RoomPoses(room, 40, 3)) ScanRoom(room, pose, &grid);
  CellIndex lo, hi;
  ASSERT_TRUE(grid.Bounds(&lo, &hi));
  // The walls' cells are the outermost known ones.
  EXPECT_EQ(lo, grid.WorldToCell({room.x0, room.y0}));
  EXPECT_EQ(hi, grid.WorldToCell({room.x1, room.y1}));

  const int margin = 3;
  const OccupancyMap map = grid.ToOccupancyMap(margin);
  const GridGeometry& g = map.geometry();
  EXPECT_EQ(g.resolution_m, res);
  EXPECT_NEAR(g.origin_m.x(), (lo.x - margin) * res, 1e-12);
  EXPECT_NEAR(g.origin_m.y(), (lo.y - margin) * res, 1e-12);
  EXPECT_EQ(g.width, hi.x - lo.x + 1 + 2 * margin);
  EXPECT_EQ(g.height, hi.y - lo.y + 1 + 2 * margin);

  // Every cell: value = round(100 p) when known, -1 when not.
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const CellIndex c{x + lo.x - margin, y + lo.y - margin};
      const int expected =
          grid.IsKnown(c)
              ? static_cast<int>(std::lround(100 * ExactProbability(grid.At(c).log_odds)))
              : -1;
      ASSERT_EQ(map.at({x, y}), expected) << x << "," << y;
    }
  }
  // Walls occupied (corners aside), the interior free, the outside unknown.
  int wall_samples = 0;
  for (double s = 0.2; s <= 0.8; s += 0.01) {
    const double x = room.x0 + s * (room.x1 - room.x0), y = room.y0 + s * (room.y1 - room.y0);
    for (const Eigen::Vector2d& p : {Eigen::Vector2d(x, room.y0), Eigen::Vector2d(x, room.y1),
                                     Eigen::Vector2d(room.x0, y), Eigen::Vector2d(room.x1, y)}) {
      EXPECT_TRUE(map.IsOccupied(g.WorldToCell(p))) << p.transpose();
      ++wall_samples;
    }
  }
  EXPECT_GT(wall_samples, 200);
  for (double y = room.y0 + 0.2; y < room.y1 - 0.2; y += 0.05) {
    for (double x = room.x0 + 0.2; x < room.x1 - 0.2; x += 0.05) {
      ASSERT_TRUE(map.IsFreeAt({x, y})) << x << "," << y << ": " << int{map.ValueAt({x, y})};
    }
  }
  EXPECT_EQ(map.ValueAt({room.x0 - 0.1, 0.0}), OccupancyMap::kUnknown);
  EXPECT_EQ(map.ValueAt({0.0, room.y1 + 0.1}), OccupancyMap::kUnknown);
}

TEST(OccupancyGrid, ToOccupancyMapValuesOfSingleObservations) {
  OccupancyGrid grid(Options(0.1));
  grid.IntegrateBeam({-0.05, -0.05}, {0.25, -0.05}, true);  // cells -1 .. 2 of row -1
  const OccupancyMap map = grid.ToOccupancyMap(0);
  ASSERT_EQ(map.width(), 4);
  ASSERT_EQ(map.height(), 1);
  EXPECT_NEAR(map.geometry().origin_m.x(), -0.1, 1e-12);
  EXPECT_NEAR(map.geometry().origin_m.y(), -0.1, 1e-12);
  EXPECT_EQ(map.at({0, 0}), 40);
  EXPECT_EQ(map.at({2, 0}), 40);
  EXPECT_EQ(map.at({3, 0}), 70);
}

}  // namespace
}  // namespace sightline::grid
