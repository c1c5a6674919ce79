// The smoother on the shipped real pose-graph benchmarks (data/posegraph/,
// SOURCES.md): with the SE-Sync objective and chordal initialization it must
// reach SE-Sync's certified optimum f* (Rosen et al. 2019, Table 1; the
// team's reproduced values to more digits in SOURCES.md) to 1e-4 relative,
// and in the Mahalanobis mode at least g2o's chi2. Only the two smallest 2D
// files and the tiny 3D grid run here (about a second in Release); the full
// set with timings is tools/bench/bench_posegraph.sh.
#include <gtest/gtest.h>

#include "estimation/smoother/g2o_mode.h"
#include "frontends/io/g2o.h"
#include "tests/support/test_support.h"

namespace sightline::smoother {
namespace {

struct Case {
  const char* file;
  G2oCost cost;
  double reference;  // f* (sesync) or the g2o / numpy chi2* (mahalanobis)
  double tolerance;  // relative
};

class PosegraphBenchmark : public ::testing::TestWithParam<Case> {};

TEST_P(PosegraphBenchmark, ReachesTheReferenceOptimum) {
  const Case& c = GetParam();
  const std::string path = testing::DataPath(std::string("posegraph/") + c.file);
  io::G2oGraph graph = io::ReadG2o(path);
  G2oSolveOptions options;
  options.cost = c.cost;
  options.init = G2oInit::kChordal;
  const G2oSolveResult r = SolveG2oGraph(&graph, options, path);
  ASSERT_TRUE(r.summary.usable) << r.summary.message;
  EXPECT_NEAR(r.summary.final_cost, c.reference, c.tolerance * c.reference)
      << c.file << " " << G2oCostName(c.cost);
  // The reported cost is the objective at the returned poses.
  EXPECT_NEAR(EvaluateG2oCost(graph, c.cost), r.summary.final_cost, 1e-9 * c.reference);
}

INSTANTIATE_TEST_SUITE_P(
    Shipped, PosegraphBenchmark,
    ::testing::Values(Case{"sesync_CSAIL.g2o.gz", G2oCost::kSeSync, 31.7037, 1e-4},
                      Case{"sesync_intel.g2o.gz", G2oCost::kSeSync, 52.348, 1e-4},
                      Case{"smallGrid3D.g2o.gz", G2oCost::kSeSync, 1025.40, 1e-4},
                      // chi2*: sesync_intel 45.005 (g2o GN + CHOLMOD), CSAIL 40.555.
                      Case{"sesync_intel.g2o.gz", G2oCost::kMahalanobis, 45.005, 1e-4},
                      Case{"sesync_CSAIL.g2o.gz", G2oCost::kMahalanobis, 40.555, 1e-4}),
    [](const ::testing::TestParamInfo<Case>& param) {
      std::string name = param.param.file;
      name = name.substr(0, name.find('.'));
      return name + "_" + G2oCostName(param.param.cost);
    });

TEST(PosegraphBenchmarkInit, ChordalStartsCloserThanOdometryOnIntel) {
  // input_INTEL: LM from the file's odometry stalls in a poor local minimum
  // (SOURCES.md), chordal initialisation starts near the optimum.
  const std::string path = testing::DataPath("posegraph/input_INTEL_g2o.g2o.gz");
  io::G2oGraph chordal = io::ReadG2o(path);
  io::G2oGraph odometry = chordal;
  InitializeG2oGraph(&chordal, G2oInit::kChordal, path);
  InitializeG2oGraph(&odometry, G2oInit::kOdometry, path);
  const double f_chordal = EvaluateG2oCost(chordal, G2oCost::kSeSync);
  const double f_odometry = EvaluateG2oCost(odometry, G2oCost::kSeSync);
  EXPECT_LT(f_chordal, 1.01 * 393.653);  // within 1% of f*
  EXPECT_GT(f_odometry, 10 * f_chordal);
}

}  // namespace
}  // namespace sightline::smoother
