// The Kümmerle et al. 2009 relation metric: synthetic trajectories with
// answers known in closed form, malformed relation files, and the MIT CSAIL
// raw-odometry score quoted in data/slam (SOURCES.md of the shared data).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "frontends/io/tum.h"
#include "tests/support/test_support.h"
#include "tools/eval/relations.h"

namespace sightline::eval {
namespace {

constexpr double kDeg = M_PI / 180.0;

// A planar S-curve sampled once per second, t = 0 .. n-1.
std::vector<io::StampedPose2> TrueTrajectory(int n) {
  std::vector<io::StampedPose2> poses;
  for (int i = 0; i < n; ++i) {
    const double t = i;
    poses.push_back({t, Pose2(0.5 * t, 2.0 * std::sin(0.3 * t), 0.6 * std::cos(0.3 * t))});
  }
  return poses;
}

// The ground-truth relation between poses i and j of 'truth'.
Relation RelationBetween(const std::vector<io::StampedPose2>& truth, size_t i, size_t j) {
  const Pose2 d = Between(truth[i].pose, truth[j].pose);
  Relation r;
  r.t1_s = truth[i].time_s;
  r.t2_s = truth[j].time_s;
  r.x_m = d.x;
  r.y_m = d.y;
  r.yaw_rad = d.yaw;
  return r;
}

// 'value' printed with 'decimals' decimals, to compare with quoted figures.
std::string Rounded(double value, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, value);
  return buf;
}

TEST(EvalStatistics, SampleStandardDeviationLikeMetricEvaluator) {
  const ErrorStatistics s = ComputeStatistics({1.0, 2.0, 3.0, 4.0});
  EXPECT_DOUBLE_EQ(s.mean, 2.5);
  EXPECT_DOUBLE_EQ(s.std, std::sqrt(5.0 / 3.0));  // divides by n - 1
  EXPECT_EQ(s.min, 1.0);
  EXPECT_EQ(s.max, 4.0);
  EXPECT_EQ(s.count, 4);
  const ErrorStatistics one = ComputeStatistics({7.0});
  EXPECT_EQ(one.mean, 7.0);
  EXPECT_EQ(one.std, 0.0);
  EXPECT_EQ(ComputeStatistics({}).count, 0);
}

TEST(EvalRelations, PerfectEstimateHasZeroError) {
  const auto truth = TrueTrajectory(20);
  std::vector<Relation> relations;
  for (size_t i = 0; i + 1 < truth.size(); ++i)
    relations.push_back(RelationBetween(truth, i, i + 1));
  relations.push_back(RelationBetween(truth, 2, 17));  // a loop closure
  const RelationsSummary s = EvaluateRelations(relations, truth, {});
  EXPECT_EQ(s.relations, 20);
  EXPECT_EQ(s.used, 20);
  EXPECT_EQ(s.skipped, 0);
  EXPECT_EQ(s.corrected_by_odometry, 0);
  EXPECT_NEAR(s.trans_m.max, 0.0, 1e-12);
  EXPECT_NEAR(s.rot_deg.max, 0.0, 1e-10);
  EXPECT_EQ(s.trans_m.count, 20);
  EXPECT_EQ(s.rot_sq_deg2.count, 20);
}

TEST(EvalRelations, ConstantYawBiasPerStepGivesThatRotationalError) {
  // Dead reckoning whose every increment turns 'bias' too far: consecutive
  // relations are off by exactly 'bias' in yaw and not at all in translation
  // (the increment's translation is in the frame of its start pose); a
  // relation over 3 steps is off by 3 * bias.
  const double bias = 0.5 * kDeg;
  const auto truth = TrueTrajectory(10);
  std::vector<io::StampedPose2> estimate = {truth[0]};
  for (size_t i = 1; i < truth.size(); ++i) {
    const Pose2 step = Between(truth[i - 1].pose, truth[i].pose);
    estimate.push_back(
        {truth[i].time_s, estimate.back().pose * Pose2(step.x, step.y, step.yaw + bias)});
  }
  std::vector<Relation> relations;
  for (size_t i = 0; i + 1 < truth.size(); ++i)
    relations.push_back(RelationBetween(truth, i, i + 1));
  relations.push_back(RelationBetween(truth, 4, 7));
  const RelationsSummary s = EvaluateRelations(relations, estimate, {});
  ASSERT_EQ(s.used, 10);
  for (size_t i = 0; i + 1 < truth.size(); ++i) {
    EXPECT_NEAR(s.per_relation[i].rot_rad, bias, 1e-12) << i;
    EXPECT_NEAR(s.per_relation[i].trans_m, 0.0, 1e-12) << i;
  }
  EXPECT_NEAR(s.per_relation[9].rot_rad, 3.0 * bias, 1e-12);
  // Nine errors of 0.5 deg and one of 1.5 deg.
  EXPECT_NEAR(s.rot_deg.mean, 0.6, 1e-9);
  EXPECT_NEAR(s.rot_deg.std, std::sqrt((9 * 0.01 + 0.81) / 9.0), 1e-9);
  EXPECT_NEAR(s.rot_deg.max, 1.5, 1e-9);
  EXPECT_NEAR(s.rot_sq_deg2.mean, (9 * 0.25 + 2.25) / 10.0, 1e-9);
}

TEST(EvalRelations, OdometryMovesAFarPoseToTheRelationTime) {
  // The estimate has poses at t = 0 and t = 10 only; the odometry has one
  // per second, in its own frame (A ∘ truth) and with a 0.1 rad heading error
  // at t = 3. The pose at t = 3 becomes
  //   slam(0) ∘ odo(0)⁻¹ ∘ odo(3) = truth(3) ∘ R(0.1),
  // so δ̂ = R(-0.1) ∘ δ*: yaw error 0.1 rad and translation error
  // |R(-0.1) t* − t*| = 2 |t*| sin(0.05).
  const auto truth = TrueTrajectory(11);
  const std::vector<io::StampedPose2> estimate = {truth[0], truth[10]};
  const Pose2 a(5.0, -3.0, 1.0);
  std::vector<io::StampedPose2> odometry;
  for (const io::StampedPose2& p : truth) odometry.push_back({p.time_s, a * p.pose});
  odometry[3].pose = odometry[3].pose * Pose2(0.0, 0.0, 0.1);

  std::vector<Relation> relations = {RelationBetween(truth, 3, 10)};
  relations.push_back(RelationBetween(truth, 4, 10));  // odometry exact at t = 4
  const RelationsSummary s = EvaluateRelations(relations, estimate, odometry);
  ASSERT_EQ(s.used, 2);
  EXPECT_EQ(s.corrected_by_odometry, 2);
  EXPECT_EQ(s.beyond_tolerance_uncorrected, 0);
  const double t_star = std::hypot(relations[0].x_m, relations[0].y_m);
  EXPECT_NEAR(s.per_relation[0].rot_rad, 0.1, 1e-12);
  EXPECT_NEAR(s.per_relation[0].trans_m, 2.0 * t_star * std::sin(0.05), 1e-12);
  EXPECT_TRUE(s.per_relation[0].corrected_by_odometry);
  EXPECT_NEAR(s.per_relation[1].trans_m, 0.0, 1e-12);
  EXPECT_NEAR(s.per_relation[1].rot_rad, 0.0, 1e-12);

  // Without odometry the nearest pose (t = 0 for t = 3 and 4) is used as it
  // is, and flagged.
  const RelationsSummary raw = EvaluateRelations(relations, estimate, {});
  EXPECT_EQ(raw.used, 2);
  EXPECT_EQ(raw.beyond_tolerance_uncorrected, 2);
  EXPECT_EQ(raw.corrected_by_odometry, 0);
  EXPECT_GT(raw.per_relation[0].trans_m, 0.5);
}

TEST(EvalRelations, TimesNothingCoversAreSkippedAndCounted) {
  const auto truth = TrueTrajectory(11);
  std::vector<Relation> relations = {RelationBetween(truth, 1, 2), RelationBetween(truth, 2, 3)};
  relations[0].line = 1;
  relations[1].line = 2;
  relations[1].t2_s = 10.2;  // beyond the estimate's last pose (t = 8) + 0.1 s

  const std::vector<io::StampedPose2> estimate(truth.begin(), truth.begin() + 9);
  const RelationsSummary s = EvaluateRelations(relations, estimate, {});
  EXPECT_EQ(s.used, 1);
  EXPECT_EQ(s.skipped, 1);
  EXPECT_EQ(s.skipped_outside_trajectory, 1);
  EXPECT_EQ(s.per_relation[1].status, RelationStatus::kOutsideTrajectory);
  EXPECT_EQ(s.per_relation[1].line, 2);
  EXPECT_EQ(s.trans_m.count, 1);

  // Inside the trajectory, but the odometry stops before t = 7.5.
  relations[1].t2_s = 7.5;
  const std::vector<io::StampedPose2> odometry(truth.begin(), truth.begin() + 6);
  const RelationsSummary o = EvaluateRelations(relations, estimate, odometry);
  EXPECT_EQ(o.skipped_outside_odometry, 1);
  EXPECT_EQ(o.per_relation[1].status, RelationStatus::kOutsideOdometry);
  EXPECT_STREQ(RelationStatusName(o.per_relation[1].status), "outside_odometry");
}

TEST(EvalRelations, TimeOffsetAndNearestPoseRules) {
  const auto truth = TrueTrajectory(5);
  std::vector<Relation> relations = {RelationBetween(truth, 1, 3)};
  relations[0].t1_s += 100.05;  // 0.05 s from a pose: within the 0.1 s tolerance
  relations[0].t2_s += 100.0;
  RelationsOptions options;
  options.trajectory_time_offset_s = 100.0;
  const RelationsSummary s = EvaluateRelations(relations, truth, {}, options);
  EXPECT_EQ(s.used, 1);
  EXPECT_EQ(s.beyond_tolerance_uncorrected, 0);
  EXPECT_NEAR(s.trans_m.max, 0.0, 1e-12);
  EXPECT_DOUBLE_EQ(s.trajectory_begin_s, 100.0);
  EXPECT_EQ(EvaluateRelations(relations, truth, {}).used, 0);  // without the offset

  // Exactly half-way between two poses, the earlier one is taken.
  relations = {RelationBetween(truth, 0, 2)};
  relations[0].t2_s = 2.5;
  options = {};
  options.max_time_difference_s = 0.5;
  EXPECT_NEAR(EvaluateRelations(relations, truth, {}, options).trans_m.max, 0.0, 1e-12);

  options.max_time_difference_s = -1.0;
  EXPECT_TRUE(testing::ThrowsInputError([&] { EvaluateRelations(relations, truth, {}, options); },
                                        {"max_time_difference_s"}));
}

TEST(EvalRelationsFile, ReadsRelationsAndComments) {
  const std::string path =
      testing::WriteScratchFile("ok.relations",
                                "# t1 t2 x y z roll pitch yaw\n"
                                "\n"
                                "1.5 2.5 0.3 -0.1 0 0 0 0.25  # trailing comment\n"
                                "2.5\t3.5 0.2 0.0 0.0 0.0 0.0 -0.1\n");
  const std::vector<Relation> r = ReadRelations(path);
  ASSERT_EQ(r.size(), 2u);
  EXPECT_EQ(r[0].line, 3);
  EXPECT_EQ(r[0].t1_s, 1.5);
  EXPECT_EQ(r[0].yaw_rad, 0.25);
  EXPECT_EQ(r[1].line, 4);
  EXPECT_EQ(r[1].yaw_rad, -0.1);
}

TEST(EvalRelationsFile, MalformedFilesNameFileAndLine) {
  const std::string truncated =
      testing::WriteScratchFile("truncated.relations", "1 2 0.3 0 0 0 0 0.1\n1 2 0.3 0 0 0 0\n");
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { ReadRelations(truncated); },
      {truncated + ":2:", "expected 8 fields", "found 7", "truncated line"}));
  const std::string bad =
      testing::WriteScratchFile("bad.relations", "# header\n1 2 0.3 abc 0 0 0 0.1\n");
  EXPECT_TRUE(testing::ThrowsInputError([&] { ReadRelations(bad); },
                                        {bad + ":2:", "field 4 (y)", "'abc' is not a number"}));
  const std::string nan = testing::WriteScratchFile("nan.relations", "1 2 0.3 0 0 0 0 nan\n");
  EXPECT_TRUE(testing::ThrowsInputError([&] { ReadRelations(nan); },
                                        {nan + ":1:", "(yaw)", "not a finite number"}));
  const std::string empty = testing::WriteScratchFile("empty.relations", "");
  EXPECT_TRUE(testing::ThrowsInputError([&] { ReadRelations(empty); }, {empty, "no relations"}));
  const std::string comments = testing::WriteScratchFile("comments.relations", "# only\n\n");
  EXPECT_TRUE(
      testing::ThrowsInputError([&] { ReadRelations(comments); }, {comments, "no relations"}));
  const std::string cut = testing::WriteScratchFile("cut.relations", "1 2 0.3 0 0 0 0 0.1\n1 2 0");
  EXPECT_TRUE(
      testing::ThrowsInputError([&] { ReadRelations(cut); }, {cut + ":2:", "without a newline"}));
}

TEST(EvalTrajectory, DetectsAndReadsTumAndCarmen) {
  const auto truth = TrueTrajectory(4);
  const std::string tum = testing::ScratchDir() + "/est.txt";
  io::WriteTumTrajectory2d(truth, tum);
  ASSERT_EQ(DetectTrajectoryFormat(tum), TrajectoryFormat::kTum);
  const auto read = ReadTrajectory(tum, TrajectoryFormat::kTum);
  ASSERT_EQ(read.size(), 4u);
  EXPECT_TRUE(testing::Pose2Near(truth[3].pose, read[3].pose, 1e-9, 1e-9));

  const std::string clf = testing::DataPath("slam/mit-csail.clf.gz");
  EXPECT_EQ(DetectTrajectoryFormat(clf), TrajectoryFormat::kCarmen);
  const std::string no_laser =
      testing::WriteScratchFile("odom_only.clf", "ODOM 0 0 0 0 0 0 1.0 host 1.0\n");
  EXPECT_TRUE(testing::ThrowsInputError(
      [&] { ReadTrajectory(no_laser, TrajectoryFormat::kCarmen); }, {no_laser, "no FLASER"}));
  ASSERT_EQ(ReadOdometry(no_laser).size(), 1u);
  const std::string blank = testing::WriteScratchFile("blank.txt", "# nothing\n");
  EXPECT_TRUE(testing::ThrowsInputError([&] { DetectTrajectoryFormat(blank); }, {blank}));
}

// SOURCES.md ("Checks run here"): the raw odometry of mit-csail.clf scored
// against mit-csail.relations gives translational 1.681 ± 5.292 m (max
// 22.97), 30.8 ± 107.9 m², rotational 5.07 ± 8.24 deg over 1172/1172
// relations. Those figures were computed with the population standard
// deviation (divide by n); metricEvaluator divides by n − 1, which changes the
// third decimal of the translational std to 5.294. Both are checked.
TEST(EvalRelations, MitCsailRawOdometryMatchesTheQuotedScore) {
  const auto trajectory =
      ReadTrajectory(testing::DataPath("slam/mit-csail.clf.gz"), TrajectoryFormat::kCarmen);
  const auto relations = ReadRelations(testing::DataPath("slam/mit-csail.relations"));
  ASSERT_EQ(trajectory.size(), 1988u);
  const RelationsSummary s = EvaluateRelations(relations, trajectory, {});
  ASSERT_EQ(s.relations, 1172);
  EXPECT_EQ(s.used, 1172);
  EXPECT_EQ(s.skipped, 0);
  EXPECT_EQ(s.corrected_by_odometry, 0);
  EXPECT_EQ(s.beyond_tolerance_uncorrected, 0);

  const auto population = [](const ErrorStatistics& st) {
    return st.std * std::sqrt((st.count - 1.0) / st.count);
  };
  EXPECT_EQ(Rounded(s.trans_m.mean, 3), "1.681");
  EXPECT_EQ(Rounded(population(s.trans_m), 3), "5.292");
  EXPECT_EQ(Rounded(s.trans_m.std, 3), "5.294");
  EXPECT_EQ(Rounded(s.trans_m.max, 2), "22.97");
  EXPECT_EQ(Rounded(s.trans_sq_m2.mean, 1), "30.8");
  EXPECT_EQ(Rounded(s.trans_sq_m2.std, 1), "107.9");
  EXPECT_EQ(Rounded(s.rot_deg.mean, 2), "5.07");
  EXPECT_EQ(Rounded(s.rot_deg.std, 2), "8.24");
  EXPECT_EQ(Rounded(population(s.rot_deg), 2), "8.24");
  EXPECT_EQ(s.trans_m.count, 1172);
  EXPECT_EQ(s.rot_deg.count, 1172);
}

}  // namespace
}  // namespace sightline::eval
