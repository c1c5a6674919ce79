// `sightline report --suite strategies | stachniss2005` on tiny runs (the
// corridor world, a few decisions, 5 particles), driven in-process: the
// CSVs' content (columns, one row per trial / decision, finite and
// plausible values), shards merged back into the unsharded run, and the
// action-kind table.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "frontends/io/text_io.h"
#include "tests/support/cli_runner.h"
#include "tests/support/report_files.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

namespace fs = std::filesystem;
using Result = testing::CliResult;
using testing::RunCli;

using testing::Csv;
using testing::ReadCsv;
using testing::ReadText;

// Everything but the wall-clock columns, for comparing runs.
std::string WithoutTimes(const std::string& path, const std::string& time_column) {
  const Csv c = ReadCsv(path);
  std::string out;
  for (const auto& r : c.rows) {
    for (const std::string& h : c.header)
      if (h != time_column) out += r.at(h) + ",";
    out += "\n";
  }
  return out;
}

const std::vector<std::string> kTinyStrategies = {"report",
                                                  "--suite",
                                                  "strategies",
                                                  "--worlds",
                                                  "corridor",
                                                  "--strategies",
                                                  "infogain,nearest-frontier",
                                                  "--seeds",
                                                  "2",
                                                  "--max-decisions",
                                                  "3",
                                                  "--particles",
                                                  "5",
                                                  "--no-figures"};

std::vector<std::string> With(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

class StrategiesReportTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    setenv("SIGHTLINE_DATA_DIR", testing::DataPath("").c_str(), 1);
    dir_ = new std::string(testing::ScratchDir() + "/strategies");
    result_ = new Result(RunCli(With(kTinyStrategies, {"--out", *dir_, "--threads", "2"})));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete result_;
  }
  static std::string File(const std::string& name) { return *dir_ + "/" + name; }
  static std::string* dir_;
  static Result* result_;
};
std::string* StrategiesReportTest::dir_ = nullptr;
Result* StrategiesReportTest::result_ = nullptr;

TEST_F(StrategiesReportTest, OneRowPerTrialWithPlausibleFiniteValues) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  EXPECT_EQ(nlohmann::json::parse(result_->out)["trials"], 4);
  const Csv t = ReadCsv(File("trials.csv"));
  const std::vector<std::string> header = {"world",
                                           "strategy",
                                           "seed",
                                           "finished",
                                           "stop_reason",
                                           "decisions",
                                           "distance_m",
                                           "time_s",
                                           "explored_fraction",
                                           "explored_area_m2",
                                           "map_error",
                                           "pose_error_m",
                                           "trajectory_error_m",
                                           "cameras_mapped",
                                           "cameras_total",
                                           "camera_median_error_m",
                                           "camera_median_error_deg",
                                           "mean_decision_s"};
  EXPECT_EQ(t.header, header);
  ASSERT_EQ(t.rows.size(), 4u);
  std::set<std::pair<std::string, std::string>> trials;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    trials.insert({t.rows[i].at("strategy"), t.rows[i].at("seed")});
    EXPECT_EQ(t.rows[i].at("world"), "corridor");
    for (const std::string& h : header) {
      if (h == "world" || h == "strategy" || h == "stop_reason") continue;
      EXPECT_TRUE(std::isfinite(t.Num(i, h))) << h;
    }
    EXPECT_GT(t.Num(i, "explored_fraction"), 0.0);
    EXPECT_LE(t.Num(i, "explored_fraction"), 1.0);
    EXPECT_GT(t.Num(i, "distance_m"), 0.0);
    EXPECT_GE(t.Num(i, "decisions"), 1.0);
    EXPECT_LE(t.Num(i, "decisions"), 3.0);
    EXPECT_GE(t.Num(i, "map_error"), 0.0);
    EXPECT_LE(t.Num(i, "map_error"), 1.0);
    EXPECT_GE(t.Num(i, "trajectory_error_m"), 0.0);
    EXPECT_LT(t.Num(i, "trajectory_error_m"), 5.0);
    EXPECT_GT(t.Num(i, "mean_decision_s"), 0.0);
  }
  EXPECT_EQ(trials, (std::set<std::pair<std::string, std::string>>{{"infogain", "1"},
                                                                   {"infogain", "2"},
                                                                   {"nearest-frontier", "1"},
                                                                   {"nearest-frontier", "2"}}));
}

TEST_F(StrategiesReportTest, TimelineGrowsWithDistanceAndMatchesTheTrials) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const Csv trials = ReadCsv(File("trials.csv"));
  const Csv t = ReadCsv(File("timeline.csv"));
  std::map<std::string, int> rows;  // per strategy/seed
  std::map<std::string, double> last_distance;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    const std::string key = t.rows[i].at("strategy") + "/" + t.rows[i].at("seed");
    EXPECT_EQ(t.Num(i, "decision"), rows[key]++);
    EXPECT_GE(t.Num(i, "distance_m"), last_distance[key]);
    last_distance[key] = t.Num(i, "distance_m");
    EXPECT_GE(t.Num(i, "explored_area_m2"), 0.0);
    EXPECT_TRUE(std::isfinite(t.Num(i, "map_entropy")));
  }
  for (size_t i = 0; i < trials.rows.size(); ++i) {
    const std::string key = trials.rows[i].at("strategy") + "/" + trials.rows[i].at("seed");
    EXPECT_EQ(rows[key], trials.Num(i, "decisions")) << key;
  }
}

TEST_F(StrategiesReportTest, SummaryAndReportStateMeansCommandVersionAndSeeds) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const Csv s = ReadCsv(File("summary.csv"));
  ASSERT_EQ(s.rows.size(), 2u);
  EXPECT_EQ(s.rows[0].at("strategy"), "infogain");
  EXPECT_EQ(s.rows[1].at("strategy"), "nearest-frontier");
  const Csv t = ReadCsv(File("trials.csv"));
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(s.Num(i, "trials"), 2.0);
    const double mean = (t.Num(2 * i, "distance_m") + t.Num(2 * i + 1, "distance_m")) / 2.0;
    EXPECT_NEAR(s.Num(i, "distance_m_mean"), mean, 1e-3 * mean);
    EXPECT_GE(s.Num(i, "distance_m_se"), 0.0);
  }
  const std::string md = ReadText(File("report.md"));
  EXPECT_NE(md.find("sightline report --suite strategies"), std::string::npos);
  EXPECT_NE(md.find(SIGHTLINE_VERSION), std::string::npos);
  EXPECT_NE(md.find("- seeds: 1 2"), std::string::npos);
  EXPECT_NE(md.find("skipped (--no-figures)"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(ReadText(File("suite.json")))["parameters"]["seeds"],
            nlohmann::json({1, 2}));
}

// paired.csv: per seed, infogain against nearest-frontier (the default
// baseline) at the shorter run's total distance: the shorter run's final
// state (trials.csv) against the other's last decision at or below it
// (timeline.csv). Alphas: each strategy's default (infogain 0.25).
TEST_F(StrategiesReportTest, PairedAgainstTheBaselineAtComparableDistance) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const Csv trials = ReadCsv(File("trials.csv"));
  const Csv timeline = ReadCsv(File("timeline.csv"));
  const Csv paired = ReadCsv(File("paired.csv"));
  ASSERT_EQ(paired.rows.size(), 2u);
  const auto trial = [&](const std::string& strategy, const std::string& seed) {
    for (size_t i = 0; i < trials.rows.size(); ++i)
      if (trials.rows[i].at("strategy") == strategy && trials.rows[i].at("seed") == seed) return i;
    ADD_FAILURE() << strategy << " " << seed;
    return size_t{0};
  };
  for (size_t k = 0; k < paired.rows.size(); ++k) {
    const auto& row = paired.rows[k];
    const std::string seed = row.at("seed");
    SCOPED_TRACE("seed " + seed);
    EXPECT_EQ(row.at("strategy"), "infogain");
    EXPECT_EQ(row.at("baseline"), "nearest-frontier");
    const size_t b = trial("nearest-frontier", seed), o = trial("infogain", seed);
    const double d = std::min(trials.Num(b, "distance_m"), trials.Num(o, "distance_m"));
    EXPECT_NEAR(paired.Num(k, "compared_at_m"), d, 1e-3 * d);
    for (const auto& [prefix, strategy, t] :
         {std::make_tuple(std::string("baseline_"), std::string("nearest-frontier"), b),
          std::make_tuple(std::string(""), std::string("infogain"), o)}) {
      const double total = trials.Num(t, "distance_m");
      if (total <= d + 1e-6) {  // the shorter run: its final state
        EXPECT_EQ(row.at(prefix + "distance_m"), trials.rows[t].at("distance_m"));
        EXPECT_EQ(row.at(prefix + "map_error"), trials.rows[t].at("map_error"));
        EXPECT_EQ(row.at(prefix + "explored_fraction"), trials.rows[t].at("explored_fraction"));
        continue;
      }
      // The longer run: its last decision at or below d.
      size_t last = timeline.rows.size();
      for (size_t i = 0; i < timeline.rows.size(); ++i) {
        if (timeline.rows[i].at("strategy") == strategy && timeline.rows[i].at("seed") == seed &&
            timeline.Num(i, "distance_m") <= d + 1e-6)
          last = i;
      }
      ASSERT_LT(last, timeline.rows.size());
      EXPECT_LE(paired.Num(k, prefix + "distance_m"), d + 1e-6);
      EXPECT_EQ(row.at(prefix + "distance_m"), timeline.rows[last].at("distance_m"));
      EXPECT_EQ(row.at(prefix + "map_error"), timeline.rows[last].at("map_error"));
      EXPECT_EQ(row.at(prefix + "explored_fraction"), timeline.rows[last].at("explored_fraction"));
    }
  }
  for (size_t i = 0; i < timeline.rows.size(); ++i) {
    EXPECT_GE(timeline.Num(i, "map_error"), 0.0);
    EXPECT_LE(timeline.Num(i, "map_error"), 1.0);
    EXPECT_GE(timeline.Num(i, "cameras_mapped"), 0.0);
  }
  const std::string md = ReadText(File("report.md"));
  EXPECT_NE(md.find("## Against nearest-frontier at comparable distance"), std::string::npos);
  // Each paired cell carries its significance: 2 seeds, so the sign test's
  // p is 1, 0.75 or 0.25.
  const size_t sign = md.find(", sign test p = ");
  ASSERT_NE(sign, std::string::npos) << md;
  const std::string p_text = md.substr(sign + 16, 5);
  EXPECT_TRUE(p_text == "1.000" || p_text == "0.750" || p_text == "0.250") << p_text;
  EXPECT_NE(md.find(", Wilcoxon z = ", sign), std::string::npos);
  EXPECT_NE(md.find("alpha: infogain 0.25 (each strategy's default)"), std::string::npos);
  const nlohmann::json p = nlohmann::json::parse(ReadText(File("suite.json")))["parameters"];
  EXPECT_TRUE(p["alpha"].is_null());
  EXPECT_EQ(p["alphas"]["infogain"], 0.25);
  EXPECT_EQ(p["baseline"], "nearest-frontier");
}

// The same pairs with the laser pose-graph back end, on the trials saved
// under runs/: each cell is what `sightline backend` gives on that saved run
// (the shorter run on the whole of it, the other up to compared_at_m).
TEST_F(StrategiesReportTest, PairedWithTheBackEndOfTheSavedTrials) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const Csv trials = ReadCsv(File("trials.csv"));
  const Csv paired = ReadCsv(File("paired.csv"));
  ASSERT_EQ(paired.rows.size(), 2u);
  const auto total = [&](const std::string& strategy, const std::string& seed) {
    for (size_t i = 0; i < trials.rows.size(); ++i)
      if (trials.rows[i].at("strategy") == strategy && trials.rows[i].at("seed") == seed)
        return trials.Num(i, "distance_m");
    ADD_FAILURE() << strategy << " " << seed;
    return 0.0;
  };
  for (size_t k = 0; k < paired.rows.size(); ++k) {
    const std::string seed = paired.rows[k].at("seed");
    SCOPED_TRACE("seed " + seed);
    for (const auto& [prefix, strategy, other] :
         {std::make_tuple(std::string("baseline_"), std::string("nearest-frontier"),
                          std::string("infogain")),
          std::make_tuple(std::string(""), std::string("infogain"),
                          std::string("nearest-frontier"))}) {
      const std::string cell = paired.rows[k].at(prefix + "backend_map_error");
      ASSERT_FALSE(cell.empty());
      const double map_error = paired.Num(k, prefix + "backend_map_error");
      EXPECT_GT(map_error, 0.0);
      EXPECT_LT(map_error, 1.0);
      const std::string run = File("runs/corridor_" + strategy + "_" + seed);
      EXPECT_TRUE(fs::exists(run + "/run.log.gz"));
      EXPECT_TRUE(fs::exists(run + "/map_smoothed_vs_" + other + ".yaml"));
      // The shorter run on the whole of it, the other at the pair's distance.
      const std::string d = paired.rows[k].at("compared_at_m");
      const bool shorter = total(strategy, seed) <= paired.Num(k, "compared_at_m") * (1 + 1e-5);
      std::vector<std::string> args = {"backend",
                                       "--run",
                                       run,
                                       "--threads",
                                       "1",
                                       "--out",
                                       testing::ScratchDir() + "/again_" + strategy + seed};
      if (!shorter) args.insert(args.end(), {"--at", d});
      const Result r = RunCli(args);
      ASSERT_EQ(r.code, 0) << r.err;
      const nlohmann::json b = nlohmann::json::parse(r.out)["laser_graph"];
      EXPECT_EQ(cell, io::FormatShort(b["map_error"].get<double>()));
      if (!paired.rows[k].at(prefix + "backend_camera_median_error_m").empty()) {
        EXPECT_EQ(paired.rows[k].at(prefix + "backend_camera_median_error_m"),
                  io::FormatShort(b["camera_median_error_m"].get<double>()));
      }
    }
  }
  const std::string md = ReadText(File("report.md"));
  const size_t section = md.find("### The same pairs with the laser pose-graph back end");
  ASSERT_NE(section, std::string::npos) << md;
  EXPECT_NE(md.find("| corridor | infogain | 2 |", section), std::string::npos) << md;
  EXPECT_EQ(md.find("Pairs without the back end"), std::string::npos);
  EXPECT_EQ(nlohmann::json::parse(ReadText(File("suite.json")))["parameters"]["laser_graph"], true);
}

TEST(StrategiesReport, WithoutTheBackEndNothingIsSavedAndItsColumnsStayEmpty) {
  setenv("SIGHTLINE_DATA_DIR", testing::DataPath("").c_str(), 1);
  const std::string out = testing::ScratchDir() + "/strategies_no_backend";
  const Result r =
      RunCli({"report", "--suite", "strategies", "--worlds", "corridor", "--strategies",
              "infogain,nearest-frontier", "--seeds", "1", "--max-decisions", "2", "--particles",
              "5", "--no-figures", "--no-laser-graph", "--out", out});
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_FALSE(fs::exists(out + "/runs"));
  const Csv paired = ReadCsv(out + "/paired.csv");
  ASSERT_EQ(paired.rows.size(), 1u);
  EXPECT_TRUE(paired.rows[0].at("backend_map_error").empty());
  EXPECT_FALSE(paired.rows[0].at("map_error").empty());
  const std::string md = ReadText(out + "/report.md");
  EXPECT_EQ(md.find("laser pose-graph back end"), std::string::npos);
  EXPECT_NE(md.find("--no-laser-graph"), std::string::npos);
}

TEST_F(StrategiesReportTest, ShardsMergeIntoTheUnshardedRun) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string base = testing::ScratchDir() + "/strategies_shards";
  for (const char* k : {"1/2", "2/2"}) {
    const Result r = RunCli(With(kTinyStrategies, {"--out", base + "/" + std::string(1, k[0]),
                                                   "--shard", k, "--threads", "2"}));
    ASSERT_EQ(r.code, 0) << r.err;
  }
  const Result m = RunCli(
      {"report", "merge", "--out", base + "/merged", base + "/1", base + "/2", "--no-figures"});
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(WithoutTimes(base + "/merged/trials.csv", "mean_decision_s"),
            WithoutTimes(File("trials.csv"), "mean_decision_s"));
  EXPECT_EQ(WithoutTimes(base + "/merged/timeline.csv", "decision_s"),
            WithoutTimes(File("timeline.csv"), "decision_s"));
  EXPECT_TRUE(fs::exists(base + "/merged/report.md"));
  // The back end of the pairs, from the runs the two shards saved.
  EXPECT_EQ(ReadText(base + "/merged/paired.csv"), ReadText(File("paired.csv")));
  // A shard given twice does not merge.
  EXPECT_EQ(RunCli({"report", "merge", "--out", base + "/bad", base + "/1", base + "/1"}).code,
            kExitInputError);
}

TEST(StachnissReport, EntropyTimelineUtilitiesAndActionKinds) {
  const std::string dir = testing::ScratchDir() + "/stachniss2005";
  const Result r =
      RunCli({"report", "--suite", "stachniss2005", "--world",
              testing::DataPath("worlds/corridor/world.yaml"), "--seed", "3", "--max-decisions",
              "4", "--particles", "5", "--no-figures", "--out", dir});
  ASSERT_EQ(r.code, 0) << r.err;
  const Csv e = ReadCsv(dir + "/entropy.csv");
  EXPECT_EQ(e.header,
            (std::vector<std::string>{"decision", "time_s", "distance_m", "map_entropy",
                                      "trajectory_entropy", "total_entropy", "chosen_kind"}));
  ASSERT_GE(e.rows.size(), 2u);
  EXPECT_LE(e.rows.size(), 4u);
  for (size_t i = 0; i < e.rows.size(); ++i) {
    if (i > 0) {
      EXPECT_GE(e.Num(i, "time_s"), e.Num(i - 1, "time_s"));
    }
    EXPECT_NEAR(e.Num(i, "total_entropy"), e.Num(i, "map_entropy") + e.Num(i, "trajectory_entropy"),
                1e-3 * std::abs(e.Num(i, "total_entropy")) + 1e-3);
  }
  EXPECT_GT(e.Num(e.rows.size() - 1, "time_s"), e.Num(0, "time_s"));

  const Csv u = ReadCsv(dir + "/utilities.csv");
  ASSERT_FALSE(u.rows.empty());
  std::map<std::string, int> chosen;
  for (size_t i = 0; i < u.rows.size(); ++i) {
    chosen[u.rows[i].at("decision")] += u.rows[i].at("chosen") == "1" ? 1 : 0;
    EXPECT_TRUE(std::isfinite(u.Num(i, "utility")));
  }
  EXPECT_LE(chosen.size(), 3u);
  for (const auto& [d, n] : chosen) EXPECT_EQ(n, 1) << "decision " << d;

  const Csv a = ReadCsv(dir + "/actions.csv");
  ASSERT_EQ(a.rows.size(), 2u);
  EXPECT_EQ(a.rows[0].at("strategy"), "infogain");
  EXPECT_EQ(a.rows[1].at("strategy"), "nearest-frontier");
  for (size_t i = 0; i < 2; ++i) {
    double sum = 0.0;
    for (const char* k :
         {"exploration", "place_revisit", "loop_closing", "camera_revisit", "origin"}) {
      EXPECT_GE(a.Num(i, k), 0.0);
      sum += a.Num(i, k);
    }
    // Every decision but a final "done" chose one action.
    EXPECT_GE(sum, a.Num(i, "decisions") - 1.0);
    EXPECT_LE(sum, a.Num(i, "decisions"));
  }
  // Nearest-frontier only ever explores.
  for (const char* k : {"place_revisit", "loop_closing", "camera_revisit", "origin"})
    EXPECT_EQ(a.Num(1, k), 0.0) << k;
  const std::string md = ReadText(dir + "/report.md");
  EXPECT_NE(md.find("sightline report --suite stachniss2005"), std::string::npos);
  EXPECT_NE(md.find("Fig. 7"), std::string::npos);
  // By default the paper's setting: a 4 m laser and 3x the odometry noise.
  const nlohmann::json suite = nlohmann::json::parse(ReadText(dir + "/suite.json"));
  EXPECT_DOUBLE_EQ(suite["parameters"]["laser_range_m"].get<double>(), 4.0);
  EXPECT_DOUBLE_EQ(suite["parameters"]["odometry_noise_scale"].get<double>(), 3.0);
  // The comparison with the paper quotes the trajectory entropy's range from
  // the timeline.
  double lo = e.Num(0, "trajectory_entropy"), hi = lo;
  for (size_t i = 0; i < e.rows.size(); ++i) {
    lo = std::min(lo, e.Num(i, "trajectory_entropy"));
    hi = std::max(hi, e.Num(i, "trajectory_entropy"));
  }
  const std::string key = "the trajectory entropy stays within ";
  const size_t at = md.find(key);
  ASSERT_NE(at, std::string::npos) << md;
  double md_lo = 0.0, md_hi = 0.0;
  ASSERT_EQ(std::sscanf(md.c_str() + at + key.size(), "%lf .. %lf", &md_lo, &md_hi), 2);
  EXPECT_NEAR(md_lo, lo, 0.006);
  EXPECT_NEAR(md_hi, hi, 0.006);
}

TEST(ExploreSuites, BadCommandLines) {
  const std::string out = testing::ScratchDir() + "/bad_explore";
  EXPECT_EQ(RunCli({"report", "--suite", "strategies", "--worlds", "nowhere", "--out", out}).code,
            kExitUsage);
  EXPECT_EQ(RunCli({"report", "--suite", "strategies", "--worlds",
                    testing::DataPath("worlds/corridor/world.yaml"), "--strategies", "teleport",
                    "--out", out})
                .code,
            kExitUsage);
  EXPECT_EQ(RunCli({"report", "--suite", "strategies", "--shard", "0/2", "--out", out}).code,
            kExitUsage);
  // The baseline must be one of the suite's strategies, and only it has one.
  EXPECT_EQ(RunCli({"report", "--suite", "strategies", "--strategies", "infogain,dfs", "--baseline",
                    "nearest-frontier", "--out", out})
                .code,
            kExitUsage);
  EXPECT_EQ(
      RunCli({"report", "--suite", "stachniss2005", "--baseline", "infogain", "--out", out}).code,
      kExitUsage);
  EXPECT_EQ(RunCli({"report", "--suite", "strategies", "--alpha", "nan", "--out", out}).code,
            kExitUsage);
  // The sensor overrides belong to stachniss2005, and a zero noise is no robot.
  EXPECT_EQ(RunCli({"report", "--suite", "strategies", "--laser-range", "4", "--out", out}).code,
            kExitUsage);
  EXPECT_EQ(
      RunCli({"report", "--suite", "stachniss2005", "--odometry-noise-scale", "0", "--out", out})
          .code,
      kExitUsage);
  // Negative or NaN values are refused, not taken for "the default".
  for (const char* v : {"-3", "nan"}) {
    EXPECT_EQ(RunCli({"report", "--suite", "stachniss2005", "--laser-range", v, "--out", out}).code,
              kExitUsage)
        << v;
  }
}

// The paper's setting (short laser, noisy odometry) reaches the run, its
// command and suite.json; the report quotes the timeline's largest fall of
// the trajectory entropy.
TEST(StachnissReport, SensorOverridesAndTheLargestEntropyFall) {
  const std::string dir = testing::ScratchDir() + "/stachniss2005_short";
  const Result r = RunCli({"report", "--suite", "stachniss2005", "--world",
                           testing::DataPath("worlds/corridor/world.yaml"), "--max-decisions", "5",
                           "--particles", "5", "--laser-range", "3", "--odometry-noise-scale", "2",
                           "--no-figures", "--out", dir});
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json p = nlohmann::json::parse(ReadText(dir + "/suite.json"));
  EXPECT_DOUBLE_EQ(p["parameters"]["laser_range_m"].get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(p["parameters"]["odometry_noise_scale"].get<double>(), 2.0);
  EXPECT_NE(p["command"].get<std::string>().find("--laser-range 3 --odometry-noise-scale 2"),
            std::string::npos)
      << p["command"];
  const Csv e = ReadCsv(dir + "/entropy.csv");
  ASSERT_GE(e.rows.size(), 2u);
  double fall = 0.0, before = 0.0, after = 0.0;
  for (size_t i = 1; i < e.rows.size(); ++i) {
    const double d = e.Num(i - 1, "trajectory_entropy") - e.Num(i, "trajectory_entropy");
    if (d > fall) {
      fall = d;
      before = e.Num(i - 1, "trajectory_entropy");
      after = e.Num(i, "trajectory_entropy");
    }
  }
  const std::string md = ReadText(dir + "/report.md");
  const std::string key = "Its largest fall, ";
  const size_t at = md.find(key);
  if (fall < 0.01) {
    EXPECT_EQ(at, std::string::npos) << md;
  } else {
    ASSERT_NE(at, std::string::npos) << md;
    double md_before = 0.0, md_after = 0.0;
    ASSERT_EQ(std::sscanf(md.c_str() + at + key.size(), "%lf -> %lf", &md_before, &md_after), 2);
    EXPECT_NEAR(md_before, before, 0.006);
    EXPECT_NEAR(md_after, after, 0.006);
  }
  // The filter's own spread is held against its true error.
  EXPECT_NE(md.find("where the particles' own position spread was"), std::string::npos) << md;
}

}  // namespace
}  // namespace sightline::cli
