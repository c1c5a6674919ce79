// `sightline report --suite meger2008` on reduced sizes, driven in-process:
// the CSVs' content (columns, row counts, plausible values, the paper's
// trends), the report, determinism over thread counts, and shards merged
// back into the unsharded run.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/support/cli_runner.h"
#include "tests/support/report_files.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

namespace fs = std::filesystem;
using Result = testing::CliResult;
using testing::RunCli;

// Sizes 5 and 10, three instances (one of each graph kind).
const std::vector<std::string> kSmall = {"--suite", "meger2008",   "--sizes",
                                         "5,10",    "--instances", "3"};

using testing::Csv;
using testing::ReadCsv;
using testing::ReadText;

std::vector<std::string> With(std::vector<std::string> args, const std::vector<std::string>& more) {
  args.insert(args.begin(), "report");
  args.insert(args.end(), more.begin(), more.end());
  return args;
}

class ReportCliTest : public ::testing::Test {
 protected:
  // One full small run (with figures, when matplotlib is there) shared by
  // the tests.
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::ScratchDir() + "/meger2008");
    result_ = new Result(RunCli(With(kSmall, {"--out", *dir_, "--threads", "2"})));
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete result_;
  }
  static std::string File(const std::string& name) { return *dir_ + "/" + name; }
  static std::string* dir_;
  static Result* result_;
};
std::string* ReportCliTest::dir_ = nullptr;
Result* ReportCliTest::result_ = nullptr;

TEST_F(ReportCliTest, WritesEveryFileAndAJsonSummary) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const nlohmann::json summary = nlohmann::json::parse(result_->out);
  EXPECT_EQ(summary["tasks"], 2 * 3 * 5);
  for (const char* f :
       {"single_path.csv", "exploration.csv", "steps.csv", "summary_single_path.csv",
        "summary_exploration.csv", "summary_exploration_by_graph.csv", "suite.json", "report.md"}) {
    EXPECT_TRUE(fs::exists(File(f))) << f;
  }
  const nlohmann::json suite = nlohmann::json::parse(ReadText(File("suite.json")));
  EXPECT_EQ(suite["version"], SIGHTLINE_VERSION);
  EXPECT_EQ(suite["parameters"]["instance_seeds"], nlohmann::json({1, 2, 3}));
  EXPECT_EQ(suite["parameters"]["sizes"], nlohmann::json({5, 10}));
}

TEST_F(ReportCliTest, SinglePathRowsArePlausibleAndShowTheTradeOff) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const Csv csv = ReadCsv(File("single_path.csv"));
  const std::vector<std::string> expected = {"size",
                                             "instance",
                                             "instance_seed",
                                             "world_seed",
                                             "graph",
                                             "alpha",
                                             "start",
                                             "goal",
                                             "known_nodes",
                                             "route_hops",
                                             "route",
                                             "distance_m",
                                             "shortest_distance_m",
                                             "planned_final_trace",
                                             "final_robot_trace",
                                             "final_map_sqrt_trace",
                                             "expansions",
                                             "traversals",
                                             "termination"};
  EXPECT_EQ(csv.header, expected);
  ASSERT_EQ(csv.rows.size(), 2u * 3u * 4u);
  std::map<std::string, double> distance, trace;
  for (size_t i = 0; i < csv.rows.size(); ++i) {
    const auto& r = csv.rows[i];
    const int size = static_cast<int>(csv.Num(i, "size"));
    EXPECT_TRUE(size == 5 || size == 10);
    EXPECT_EQ(csv.Num(i, "known_nodes"), std::ceil(size / 2.0));
    for (const char* c : {"distance_m", "shortest_distance_m", "planned_final_trace",
                          "final_robot_trace", "final_map_sqrt_trace"}) {
      EXPECT_TRUE(std::isfinite(csv.Num(i, c))) << c;
      EXPECT_GT(csv.Num(i, c), 0.0) << c;
    }
    EXPECT_GE(csv.Num(i, "distance_m"), csv.Num(i, "shortest_distance_m") - 1e-9);
    EXPECT_LT(csv.Num(i, "distance_m"), 200.0);
    EXPECT_LT(csv.Num(i, "final_robot_trace"), 1.0);  // m^2 + rad^2
    EXPECT_NEAR(csv.Num(i, "planned_final_trace"), csv.Num(i, "final_robot_trace"),
                0.3 * csv.Num(i, "final_robot_trace"));
    EXPECT_TRUE(r.at("termination") == "goal_reached" || r.at("termination") == "budget_exhausted");
    // The route runs from start to goal, one hop per '-'.
    const std::string& route = r.at("route");
    EXPECT_EQ(route.substr(0, route.find('-')), r.at("start"));
    EXPECT_EQ(route.substr(route.rfind('-') + 1), r.at("goal"));
    EXPECT_EQ(std::count(route.begin(), route.end(), '-'), csv.Num(i, "route_hops"));
    if (r.at("alpha") == "1") {
      EXPECT_EQ(r.at("distance_m"), r.at("shortest_distance_m"));
    }
    distance[r.at("alpha")] += csv.Num(i, "distance_m");
    trace[r.at("alpha")] += csv.Num(i, "final_robot_trace");
  }
  ASSERT_EQ(distance.size(), 4u);
  EXPECT_GE(distance["0.1"], distance["0.5"] - 1e-9);
  EXPECT_GE(distance["0.5"], distance["0.9"] - 1e-9);
  EXPECT_GE(distance["0.9"], distance["1"] - 1e-9);
  EXPECT_LT(trace["0.1"], trace["1"]);
  // The summary holds the means.
  const Csv summary = ReadCsv(File("summary_single_path.csv"));
  ASSERT_EQ(summary.rows.size(), 2u * 4u);
  EXPECT_EQ(summary.rows[0].at("n"), "3");
}

TEST_F(ReportCliTest, ExplorationRowsArePlausibleAndOrderTheStrategiesLikeThePaper) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const Csv csv = ReadCsv(File("exploration.csv"));
  EXPECT_EQ(csv.header.size(), 22u);
  ASSERT_EQ(csv.rows.size(), 2u * 3u * 4u);
  std::map<std::string, double> distance, map;
  std::map<std::string, int> graphs;
  for (size_t i = 0; i < csv.rows.size(); ++i) {
    const auto& r = csv.rows[i];
    EXPECT_EQ(r.at("nodes"), r.at("size"));
    EXPECT_EQ(r.at("nodes_visited"), r.at("size"));
    EXPECT_EQ(r.at("cameras_mapped"), r.at("size"));
    EXPECT_GT(csv.Num(i, "distance_m"), 0.0);
    EXPECT_GT(csv.Num(i, "final_map_sqrt_trace"), 0.0);
    EXPECT_LT(csv.Num(i, "final_map_sqrt_trace"), 5.0);
    EXPECT_LT(csv.Num(i, "camera_position_error_mean_m"), 1.0);
    EXPECT_GE(csv.Num(i, "camera_position_error_max_m"),
              csv.Num(i, "camera_position_error_mean_m"));
    EXPECT_GE(csv.Num(i, "edges_driven"), csv.Num(i, "nodes") - 1);
    const bool astar = r.at("strategy") == "astar";
    EXPECT_EQ(csv.Num(i, "planner_calls") > 0, astar) << r.at("strategy");
    distance[r.at("strategy")] += csv.Num(i, "distance_m");
    map[r.at("strategy")] += csv.Num(i, "final_map_sqrt_trace");
    ++graphs[r.at("graph")];
  }
  EXPECT_EQ(graphs,
            (std::map<std::string, int>{{"complete", 8}, {"delaunay", 8}, {"hospital", 8}}));
  for (const char* s : {"return-to-origin", "return-to-nearest", "astar"}) {
    EXPECT_LT(distance["dfs"], distance[s]) << s;
    EXPECT_GT(map["dfs"], map[s]) << s;
  }
  EXPECT_GT(distance["return-to-origin"], distance["return-to-nearest"]);
  EXPECT_GT(distance["return-to-origin"], distance["astar"]);
  // The per-step log of instance 0 ends where the trials end.
  const Csv steps = ReadCsv(File("steps.csv"));
  ASSERT_FALSE(steps.rows.empty());
  for (size_t i = 0; i < steps.rows.size(); ++i) EXPECT_EQ(steps.rows[i].at("instance"), "0");
}

TEST_F(ReportCliTest, ReportStatesCommandVersionSeedsFindingsAndFigures) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string md = ReadText(File("report.md"));
  EXPECT_NE(md.find("sightline report --suite meger2008 --out " + *dir_ +
                    " --sizes 5,10 "
                    "--instances 3 --threads 2"),
            std::string::npos);
  EXPECT_NE(md.find(std::string("sightline ") + SIGHTLINE_VERSION), std::string::npos);
  EXPECT_NE(md.find("instance seeds: 1, 2, 3"), std::string::npos);
  EXPECT_NE(md.find("## Findings of the paper, checked"), std::string::npos);
  EXPECT_NE(md.find("depth-first travels least"), std::string::npos);
  EXPECT_NE(md.find("| 10 |"), std::string::npos);
  EXPECT_NE(md.find(" ± "), std::string::npos);
  if (md.find("Figures: skipped") == std::string::npos) {
    for (const char* f :
         {"fig6_distance", "fig6_uncertainty", "fig7_distance", "fig7_uncertainty"}) {
      EXPECT_GT(fs::file_size(File(std::string(f) + ".png")), 1000u) << f;
      EXPECT_GT(fs::file_size(File(std::string(f) + ".svg")), 1000u) << f;
      EXPECT_NE(md.find(std::string(f) + ".png"), std::string::npos);
    }
  } else {
    EXPECT_NE(result_->err.find("figures skipped"), std::string::npos);
  }
}

TEST_F(ReportCliTest, SameResultsWithOneThreadAndShardsMergeIntoTheUnshardedRun) {
  ASSERT_EQ(result_->code, 0) << result_->err;
  const std::string base = testing::ScratchDir();
  const Result one =
      RunCli(With(kSmall, {"--out", base + "/one", "--threads", "1", "--no-figures"}));
  ASSERT_EQ(one.code, 0) << one.err;
  for (const char* f : {"single_path.csv", "exploration.csv", "steps.csv"}) {
    EXPECT_EQ(ReadText(base + "/one/" + f), ReadText(File(f))) << f;
  }
  for (const char* k : {"1/2", "2/2"}) {
    const std::string out = base + "/shard" + std::string(1, k[0]);
    const Result r =
        RunCli(With(kSmall, {"--out", out, "--shard", k, "--threads", "2", "--no-figures"}));
    ASSERT_EQ(r.code, 0) << r.err;
    EXPECT_FALSE(fs::exists(out + "/report.md")) << "a shard is not a report";
  }
  EXPECT_LT(ReadCsv(base + "/shard1/exploration.csv").rows.size(), 24u);
  const Result m = RunCli({"report", "merge", "--out", base + "/merged", "--no-figures",
                           base + "/shard2", base + "/shard1"});
  ASSERT_EQ(m.code, 0) << m.err;
  for (const char* f :
       {"single_path.csv", "exploration.csv", "steps.csv", "summary_single_path.csv",
        "summary_exploration.csv", "summary_exploration_by_graph.csv"}) {
    EXPECT_EQ(ReadText(base + "/merged/" + f), ReadText(File(f))) << f;
  }
  EXPECT_NE(ReadText(base + "/merged/report.md").find("## Findings of the paper, checked"),
            std::string::npos);
  // A shard missing, or given twice, is an error naming it.
  Result bad = RunCli({"report", "merge", "--out", base + "/bad", base + "/shard1"});
  EXPECT_EQ(bad.code, kExitInputError);
  EXPECT_NE(bad.err.find("shards missing: 2/2"), std::string::npos) << bad.err;
  bad = RunCli({"report", "merge", "--out", base + "/bad", base + "/shard1", base + "/shard1"});
  EXPECT_EQ(bad.code, kExitInputError);
  EXPECT_NE(bad.err.find("given twice"), std::string::npos) << bad.err;
  // Parts of different suites do not merge.
  bad = RunCli({"report", "merge", "--out", base + "/bad", base + "/shard1", base + "/one"});
  EXPECT_EQ(bad.code, kExitInputError);
}

TEST(ReportCli, BadCommandLines) {
  const std::string out = testing::ScratchDir() + "/x";
  EXPECT_EQ(RunCli({"report", "--suite", "meger2008", "--out", out, "--sizes", "5:x"}).code,
            kExitUsage);
  EXPECT_EQ(RunCli({"report", "--suite", "meger2008", "--out", out, "--shard", "3/2"}).code,
            kExitUsage);
  EXPECT_EQ(RunCli({"report", "--suite", "tetris", "--out", out}).code, kExitUsage);
  EXPECT_EQ(RunCli({"report", "--out", out}).code, kExitUsage);
  EXPECT_EQ(RunCli({"report", "merge", "--out", out}).code, kExitUsage);
}

}  // namespace
}  // namespace sightline::cli
