// The paired statistics of the report suites (tools/sightline/report_common)
// against values worked out by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "tools/sightline/report_common.h"

namespace sightline::cli::report {
namespace {

TEST(SignTestP, IsTheUpperBinomialTailOfAFairCoin) {
  // 17 or more of 28: sum_{k=17..28} C(28, k) / 2^28.
  EXPECT_NEAR(SignTestP(17, 28), 0.172464225, 1e-8);
  EXPECT_NEAR(SignTestP(5, 5), 1.0 / 32.0, 1e-12);
  EXPECT_NEAR(SignTestP(1, 2), 0.75, 1e-12);
  EXPECT_NEAR(SignTestP(0, 7), 1.0, 1e-12);
  EXPECT_NEAR(SignTestP(14, 28), 0.5 + 0.5 * 40116600.0 / 268435456.0, 1e-9);  // C(28,14)/2^28
  EXPECT_EQ(SignTestP(0, 0), 1.0);
  EXPECT_EQ(SignTestP(3, 0), 1.0);
  // Many seeds: no overflow, and the tail falls with more better seeds.
  EXPECT_GT(SignTestP(600, 1000), 0.0);
  EXPECT_LT(SignTestP(600, 1000), SignTestP(550, 1000));
  EXPECT_LT(SignTestP(600, 1000), 1e-9);
}

TEST(WilcoxonZ, RanksTheDifferencesAndLeansPositiveWhenTheyAreNegative) {
  // Ranks 1 2 3 4; the negative ones sum to 7 against a mean of 5 and a
  // variance of 4 * 5 * 9 / 24.
  EXPECT_NEAR(WilcoxonZ({-1.0, -2.0, 3.0, -4.0}), 2.0 / std::sqrt(7.5), 1e-12);
  EXPECT_NEAR(WilcoxonZ({1.0, 2.0, -3.0, 4.0}), -2.0 / std::sqrt(7.5), 1e-12);
  // The zero is dropped, |-1| and |1| share rank 1.5: W = 1.5 + 3 of n = 3.
  EXPECT_NEAR(WilcoxonZ({-1.0, 1.0, -2.0, 0.0}), 1.5 / std::sqrt(3.5), 1e-12);
  // Symmetric differences: no lean.
  EXPECT_NEAR(WilcoxonZ({-1.0, 1.0, -2.0, 2.0}), 0.0, 1e-12);
  EXPECT_EQ(WilcoxonZ({}), 0.0);
  EXPECT_EQ(WilcoxonZ({0.0, 0.0}), 0.0);
  // All of n negative: W = n(n+1)/2, z = sqrt(3n(n+1) / (2(2n+1))).
  const std::vector<double> all(10, -0.5);
  EXPECT_NEAR(WilcoxonZ({-1, -2, -3, -4, -5, -6, -7, -8, -9, -10}), std::sqrt(3.0 * 10 * 11 / 42.0),
              1e-12);
  EXPECT_NEAR(WilcoxonZ(all), std::sqrt(3.0 * 10 * 11 / 42.0), 1e-12);
}

}  // namespace
}  // namespace sightline::cli::report
