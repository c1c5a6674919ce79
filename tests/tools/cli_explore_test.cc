// `sightline explore` driven in-process on the small shipped worlds.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "estimation/laser_graph/laser_graph.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  return lines;
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> cols;
  std::string col;
  std::istringstream row(line);
  while (std::getline(row, col, ',')) cols.push_back(col);
  return cols;
}

TEST(CliExplore, WritesEverythingForAShortNearestFrontierRun) {
  const std::string out = testing::ScratchDir() + "/explore";
  const testing::CliResult r =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--strategy", "nearest-frontier", "--max-decisions", "4", "--particles", "5",
                       "--seed", "2", "--out", out});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  std::ifstream in(out + "/summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s["strategy"], "nearest-frontier");
  EXPECT_EQ(s["decisions"], 4);
  EXPECT_EQ(s["stop_reason"], "decision limit reached");
  EXPECT_GT(s["distance_m"].get<double>(), 2.0);
  const double explored = s["explored_fraction"].get<double>();
  EXPECT_GT(explored, 0.05);
  EXPECT_LE(explored, 1.0);
  // Observed (known) covers known-free, and not by much on a clean map.
  const double observed = s["observed_fraction"].get<double>();
  EXPECT_GE(observed, explored);
  EXPECT_LT(observed, explored + 0.1);
  // The camera EKF's consistency against the true camera poses: a joint NEES
  // per dof that is positive once a camera is mapped, and a count of cameras
  // inside their own 95 % ellipsoid that cannot exceed those mapped.
  const int mapped = s["cameras_mapped"].get<int>();
  const double nees = s["camera_nees_per_dof"].get<double>();
  EXPECT_TRUE(std::isfinite(nees));
  EXPECT_EQ(nees > 0.0, mapped > 0) << nees;
  EXPECT_GE(s["cameras_inside_95"].get<int>(), 0);
  EXPECT_LE(s["cameras_inside_95"].get<int>(), mapped);
  // One CSV row per decision, the header included; candidates name a choice.
  const std::vector<std::string> decisions = ReadLines(out + "/decisions.csv");
  ASSERT_EQ(decisions.size(), 5u);
  EXPECT_NE(decisions[1].find("exploration"), std::string::npos) << decisions[1];
  const std::vector<std::string> candidates = ReadLines(out + "/candidates.csv");
  ASSERT_GE(candidates.size(), 5u);
  int chosen = 0;
  for (size_t i = 1; i < candidates.size(); ++i) chosen += candidates[i].back() == '1' ? 1 : 0;
  EXPECT_EQ(chosen, 4);
  for (const char* f :
       {"map.yaml", "map.pgm", "trajectory_true.tum", "trajectory_estimated.tum", "cameras.yaml"}) {
    EXPECT_TRUE(std::ifstream(out + "/" + f).good()) << f;
  }
  // The explored fraction only grows; the particles' spread is a finite,
  // non-negative number of metres, next to the true error.
  const std::vector<std::string> header = Split(decisions[0]);
  ASSERT_GT(header.size(), 13u);
  EXPECT_EQ(header[12], "pose_error_m");
  EXPECT_EQ(header[13], "pose_stddev_m");
  double last = 0.0;
  for (size_t i = 1; i < decisions.size(); ++i) {
    const std::vector<std::string> cols = Split(decisions[i]);
    ASSERT_GT(cols.size(), 13u);
    const double f = std::stod(cols[9]);
    EXPECT_GE(f, last - 0.01);
    last = f;
    const double spread = std::stod(cols[13]);
    EXPECT_TRUE(std::isfinite(spread) && spread >= 0.0 && spread < 1.0) << decisions[i];
  }
  // The summary pools error and spread over the decisions' rows (written to
  // 0.1 mm, so a spread of a few millimetres is known to a few per cent); it
  // counts the filter's updates and resamplings.
  double error_sq = 0.0, spread_sq = 0.0;
  for (size_t i = 1; i < decisions.size(); ++i) {
    const std::vector<std::string> cols = Split(decisions[i]);
    error_sq += std::pow(std::stod(cols[12]), 2);
    spread_sq += std::pow(std::stod(cols[13]), 2);
  }
  ASSERT_GT(spread_sq, 0.0);
  ASSERT_TRUE(s["rbpf_error_to_spread"].is_number()) << s["rbpf_error_to_spread"];
  EXPECT_NEAR(s["rbpf_error_to_spread"].get<double>(), std::sqrt(error_sq / spread_sq),
              0.03 * std::sqrt(error_sq / spread_sq));
  const int updates = s["rbpf_updates"].get<int>();
  EXPECT_GT(updates, 2);
  EXPECT_GE(s["rbpf_resamplings"].get<int>(), 0);
  EXPECT_LE(s["rbpf_resamplings"].get<int>(), updates);
  EXPECT_GE(s["rbpf_unmatched_updates"].get<int>(), 0);
  EXPECT_LE(s["rbpf_unmatched_updates"].get<int>(), updates);
}

TEST(CliExplore, SensorOverridesReachTheRunAndItsSummary) {
  const std::string out = testing::ScratchDir() + "/explore_overrides";
  const testing::CliResult r = testing::RunCli({"explore",
                                                "--world",
                                                testing::DataPath("worlds/corridor/world.yaml"),
                                                "--strategy",
                                                "nearest-frontier",
                                                "--max-decisions",
                                                "2",
                                                "--particles",
                                                "5",
                                                "--laser-range",
                                                "3",
                                                "--odometry-noise-scale",
                                                "2.5",
                                                "--proposal-information-scale",
                                                "0.05",
                                                "--resample-threshold",
                                                "0.25",
                                                "--observation-gain",
                                                "2",
                                                "--rbpf-motion-alphas",
                                                "0.02",
                                                "0.004",
                                                "0.03",
                                                "0.001",
                                                "--out",
                                                out});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  std::ifstream in(out + "/summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_DOUBLE_EQ(s["laser_range_m"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(s["odometry_noise_scale"].get<double>(), 2.5);
  EXPECT_DOUBLE_EQ(s["proposal_information_scale"].get<double>(), 0.05);
  EXPECT_DOUBLE_EQ(s["resample_threshold"].get<double>(), 0.25);
  EXPECT_DOUBLE_EQ(s["observation_gain"].get<double>(), 2.0);
  // The RBPF's motion model as given, then scaled with the odometry noise.
  const std::vector<double> alphas = s["rbpf_motion_alphas"].get<std::vector<double>>();
  ASSERT_EQ(alphas.size(), 4u);
  EXPECT_NEAR(alphas[0], 0.05, 1e-12);
  EXPECT_NEAR(alphas[1], 0.01, 1e-12);
  EXPECT_NEAR(alphas[2], 0.075, 1e-12);
  EXPECT_NEAR(alphas[3], 0.0025, 1e-12);
  // A scale must be positive: zero noise is not a robot.
  const testing::CliResult bad =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--odometry-noise-scale", "0", "--out", out + "_bad"});
  EXPECT_EQ(bad.code, kExitUsage) << bad.err;
  EXPECT_NE(bad.err.find("--odometry-noise-scale"), std::string::npos) << bad.err;
  // NaN passes CLI11's own ranges; these options refuse it.
  for (const char* option :
       {"--alpha", "--odometry-noise-scale", "--proposal-information-scale", "--rbpf-fix-floor",
        "--camera-fix-inflation", "--resample-threshold", "--observation-gain"}) {
    const testing::CliResult nan =
        testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                         option, "nan", "--out", out + "_nan"});
    EXPECT_EQ(nan.code, kExitUsage) << option << ": " << nan.err;
  }
  // The RBPF refuses what it cannot use, and says what.
  const testing::CliResult threshold =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--resample-threshold", "1.5", "--out", out + "_threshold"});
  EXPECT_NE(threshold.code, kExitOk);
  EXPECT_NE(threshold.err.find("resample_threshold must be in [0, 1]"), std::string::npos)
      << threshold.err;
  // The 4-number options name a bad value, and say when fewer were given
  // (the next option would be read as the fourth).
  const testing::CliResult alphas_nan = testing::RunCli(
      {"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
       "--rbpf-motion-alphas", "nan", "0.01", "0.01", "0.01", "--out", out + "_alphas"});
  EXPECT_EQ(alphas_nan.code, kExitUsage) << alphas_nan.err;
  EXPECT_NE(alphas_nan.err.find("--rbpf-motion-alphas: each of its 4 values must be a finite "
                                "number at least 0, not 'nan'"),
            std::string::npos)
      << alphas_nan.err;
  const testing::CliResult alphas_three =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--ekf-motion-alphas", "1e-5", "1e-7", "1e-4", "--out", out + "_three"});
  EXPECT_EQ(alphas_three.code, kExitUsage) << alphas_three.err;
  EXPECT_NE(alphas_three.err.find("--ekf-motion-alphas: takes 4 numbers, and '--out' is the next "
                                  "option: fewer were given"),
            std::string::npos)
      << alphas_three.err;
}

// --rbpf-fix-floor weakens the RBPF's pose fixes of the camera EKF: with
// nearest-frontier (which the EKF does not steer) and without the cameras'
// fixes of the RBPF, the run is the same, and the cameras' covariances
// grow, so their NEES against the truth falls.
TEST(CliExplore, LaserGraphReEstimatesTheTrajectoryAndKeepsItsCounts) {
  // Around the loop world's ring (150 m, past its start): the back end
  // gets one keyframe per filter update, searches loop closures, and its
  // counts add up; with --no-laser-graph there is no back end and no file.
  const std::string out = testing::ScratchDir() + "/explore_laser_graph";
  const testing::CliResult r = testing::RunCli(
      {"explore", "--world", testing::DataPath("worlds/loop/world.yaml"), "--strategy",
       "nearest-frontier", "--max-distance", "150", "--particles", "10", "--threads", "1",
       "--laser-graph", "--laser-graph-at", "100", "--out", out});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  std::ifstream in(out + "/summary.json");
  const nlohmann::json s = nlohmann::json::parse(in);
  ASSERT_TRUE(s["laser_graph"].is_object()) << s.dump(2);
  const nlohmann::json& g = s["laser_graph"];
  EXPECT_FALSE(g.contains("error")) << g.dump();
  // One keyframe per scan update of the best particle (plus the first).
  EXPECT_EQ(g["keyframes"].get<int>(), s["rbpf_updates"].get<int>() + 1);
  std::ifstream tum(out + "/trajectory_smoothed.tum");
  int lines = 0;
  for (std::string line; std::getline(tum, line);) lines += !line.empty() && line[0] != '#';
  EXPECT_EQ(lines, g["keyframes"].get<int>());
  EXPECT_GT(g["attempts"].get<int>(), 0);
  EXPECT_EQ(g["attempts"].get<int>(),
            g["accepted"].get<int>() + g["rejected_inconsistent"].get<int>() +
                g["refused_score"].get<int>() + g["refused_ambiguous"].get<int>() +
                g["refused_reciprocal"].get<int>() + g["refused_unsupported"].get<int>());
  EXPECT_TRUE(std::filesystem::exists(out + "/map_smoothed.yaml"));
  EXPECT_GT(g["map_error"].get<double>(), 0.0);
  EXPECT_LT(g["map_error"].get<double>(), 0.5);
  EXPECT_GT(g["max_pose_error_before_m"].get<double>(), 0.0);
  EXPECT_LE(g["agreed"].get<int>(), g["accepted"].get<int>());
  EXPECT_EQ(g["visits_per_attempt"].get<int>(),
            laser_graph::LaserGraphOptions{}.max_visits_per_attempt);
  // The cameras again, from the EKF fixed on the corrected trajectory: the
  // same detections; without a novel closure or an undone slip, the run's
  // own cameras. This 10-particle run has one step that looks like a slip
  // along the ring; undone, its map has no fewer beams through walls, so
  // it is kept (slips_kept; undoing it would have taken the largest pose
  // error from 2.72 to 2.51 m: the test is conservative).
  EXPECT_TRUE(std::filesystem::exists(out + "/cameras_smoothed.yaml"));
  EXPECT_EQ(g["cameras_mapped"].get<int>(), s["cameras_mapped"].get<int>());
  EXPECT_GT(g["cameras_mapped"].get<int>(), 0);
  ASSERT_TRUE(g["slips"].is_number_integer()) << g.dump();
  EXPECT_GE(g["slips_kept"].get<int>(), 0);
  EXPECT_LE(g["slip_through_wall_after"].get<int>(), g["slip_through_wall_before"].get<int>());
  EXPECT_LE(g["max_pose_error_m"].get<double>(), g["max_pose_error_before_m"].get<double>());
  if (g["slips"].get<int>() > 0) {
    EXPECT_LT(g["camera_median_error_m"].get<double>(), s["camera_median_error_m"].get<double>());
  } else if (g["agreed"].get<int>() == g["accepted"].get<int>()) {
    EXPECT_NEAR(g["camera_median_error_m"].get<double>(), s["camera_median_error_m"].get<double>(),
                1e-6);
  } else {
    EXPECT_LT(g["camera_median_error_m"].get<double>(), 0.5);
  }
  // The same on the first 100 m: fewer keyframes, its own files.
  const nlohmann::json& at = s["laser_graph_at"];
  ASSERT_TRUE(at.is_object());
  EXPECT_EQ(at["up_to_m"].get<double>(), 100.0);
  EXPECT_LT(at["keyframes"].get<int>(), g["keyframes"].get<int>());
  EXPECT_GT(at["keyframes"].get<int>(), 100);
  EXPECT_TRUE(std::filesystem::exists(out + "/map_smoothed_at.yaml"));

  const std::string plain = testing::ScratchDir() + "/explore_no_laser_graph";
  const testing::CliResult p =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--strategy", "nearest-frontier", "--max-decisions", "2", "--particles", "5",
                       "--no-laser-graph", "--out", plain});
  ASSERT_EQ(p.code, kExitOk) << p.err;
  std::ifstream pin(plain + "/summary.json");
  EXPECT_TRUE(nlohmann::json::parse(pin)["laser_graph"].is_null());
  EXPECT_FALSE(std::filesystem::exists(plain + "/map_smoothed.yaml"));
}

TEST(CliExplore, RbpfFixFloorLowersTheCameraNeesOfTheSameRun) {
  const auto run = [](const std::string& floor) {
    const std::string out = testing::ScratchDir() + "/explore_floor_" + floor;
    const testing::CliResult r = testing::RunCli(
        {"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"), "--strategy",
         "nearest-frontier", "--max-decisions", "12", "--particles", "5", "--seed", "2",
         "--rbpf-fix-floor", floor, "--camera-fixes", "off", "--out", out});
    EXPECT_EQ(r.code, kExitOk) << r.err;
    std::ifstream in(out + "/summary.json");
    return nlohmann::json::parse(in);
  };
  const nlohmann::json tight = run("0.05"), loose = run("0.3");
  EXPECT_DOUBLE_EQ(loose["rbpf_fix_floor_m"].get<double>(), 0.3);
  EXPECT_EQ(tight["distance_m"], loose["distance_m"]);
  EXPECT_EQ(tight["map_error"], loose["map_error"]);
  ASSERT_GT(tight["cameras_mapped"].get<int>(), 0);
  EXPECT_LT(loose["camera_nees_per_dof"].get<double>(), tight["camera_nees_per_dof"].get<double>());
}

// --camera-fixes: detections of mapped cameras fix the RBPF (the default),
// which changes the run; off, the laser alone localizes and none is used.
TEST(CliExplore, CameraFixesReachTheRbpfUnlessTurnedOff) {
  const auto run = [](const std::string& fixes) {
    const std::string out = testing::ScratchDir() + "/explore_fixes_" + fixes;
    const testing::CliResult r =
        testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                         "--strategy", "nearest-frontier", "--max-decisions", "12", "--particles",
                         "5", "--seed", "2", "--camera-fixes", fixes, "--out", out});
    EXPECT_EQ(r.code, kExitOk) << r.err;
    std::ifstream in(out + "/summary.json");
    return nlohmann::json::parse(in);
  };
  const nlohmann::json on = run("on"), off = run("off");
  EXPECT_TRUE(on["camera_fixes_rbpf"].get<bool>());
  EXPECT_FALSE(off["camera_fixes_rbpf"].get<bool>());
  EXPECT_GT(on["camera_fixes"].get<int>(), 10);
  EXPECT_EQ(off["camera_fixes"].get<int>(), 0);
  EXPECT_NE(on["distance_m"], off["distance_m"]);
  const testing::CliResult bad =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--camera-fixes", "maybe", "--out", testing::ScratchDir() + "/fixes_bad"});
  EXPECT_EQ(bad.code, kExitUsage) << bad.err;
  EXPECT_NE(bad.err.find("--camera-fixes"), std::string::npos) << bad.err;
}

// Without --alpha each strategy runs with its own default (infogain 0.25
// nats per metre, astar Meger's 0.5); a given one is used as it is.
TEST(CliExplore, AlphaDefaultsPerStrategy) {
  const auto alpha_of = [](const std::vector<std::string>& extra, const std::string& name) {
    const std::string out = testing::ScratchDir() + "/explore_alpha_" + name;
    std::vector<std::string> args = {"explore",
                                     "--world",
                                     testing::DataPath("worlds/corridor/world.yaml"),
                                     "--max-decisions",
                                     "1",
                                     "--particles",
                                     "5",
                                     "--out",
                                     out};
    args.insert(args.end(), extra.begin(), extra.end());
    const testing::CliResult r = testing::RunCli(args);
    EXPECT_EQ(r.code, kExitOk) << r.err;
    std::ifstream in(out + "/summary.json");
    const nlohmann::json s = nlohmann::json::parse(in);
    EXPECT_TRUE(s["replan_after_m"].is_null());
    return s["alpha"].get<double>();
  };
  EXPECT_DOUBLE_EQ(alpha_of({"--strategy", "infogain"}, "infogain"), 0.25);
  EXPECT_DOUBLE_EQ(alpha_of({"--strategy", "astar"}, "astar"), 0.5);
  EXPECT_DOUBLE_EQ(alpha_of({"--strategy", "infogain", "--alpha", "0.7"}, "given"), 0.7);
}

TEST(CliExplore, UnknownStrategyIsAUsageError) {
  const testing::CliResult r =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--strategy", "random-walk", "--out", testing::ScratchDir() + "/x"});
  EXPECT_EQ(r.code, kExitUsage);
  EXPECT_NE(r.err.find("random-walk"), std::string::npos) << r.err;
  const testing::CliResult v =
      testing::RunCli({"explore", "--world", testing::DataPath("worlds/corridor/world.yaml"),
                       "--laser-graph-visits", "0", "--out", testing::ScratchDir() + "/x"});
  EXPECT_EQ(v.code, kExitUsage);
  EXPECT_NE(v.err.find("--laser-graph-visits"), std::string::npos) << v.err;
}

TEST(CliExplore, MalformedWorldNamesTheFile) {
  const std::string world = testing::WriteScratchFile("bad_world.yaml", "robot: [1, 2\n");
  const testing::CliResult r =
      testing::RunCli({"explore", "--world", world, "--out", testing::ScratchDir() + "/y"});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("bad_world.yaml"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sightline::cli
