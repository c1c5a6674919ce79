// The laser_graph_replay experiment tool (tools/bench) on a finished
// `sightline explore` run: its figures match the run's own back end where
// they should, its flags reach the back end, and bad arguments are usage
// errors naming the flag.
#include <gtest/gtest.h>

#include <array>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

struct ToolResult {
  int code = -1;
  std::vector<std::string> lines;  // stdout
  std::string err;
};

ToolResult RunReplay(const std::string& args) {
  const std::string err_file = testing::ScratchDir() + "/replay_stderr.txt";
  const std::string command = std::string(LASER_GRAPH_REPLAY) + " " + args + " 2>" + err_file;
  ToolResult r;
  FILE* pipe = popen(command.c_str(), "r");
  if (pipe == nullptr) return r;
  std::string out;
  std::array<char, 4096> buffer;
  for (size_t n; (n = fread(buffer.data(), 1, buffer.size(), pipe)) > 0;)
    out.append(buffer.data(), n);
  const int status = pclose(pipe);
  r.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  std::istringstream in(out);
  for (std::string line; std::getline(in, line);) {
    if (!line.empty()) r.lines.push_back(line);
  }
  std::ifstream e(err_file);
  r.err.assign(std::istreambuf_iterator<char>(e), std::istreambuf_iterator<char>());
  return r;
}

// One explore run on the loop world, shared by the tests below.
const std::string& LoopRun() {
  static const std::string dir = [] {
    const std::string out = testing::ScratchDir() + "/replay_loop_run";
    const testing::CliResult r =
        testing::RunCli({"explore", "--world", testing::DataPath("worlds/loop/world.yaml"),
                         "--strategy", "nearest-frontier", "--max-distance", "150", "--particles",
                         "10", "--threads", "1", "--laser-graph-at", "100", "--out", out});
    EXPECT_EQ(r.code, kExitOk) << r.err;
    return out;
  }();
  return dir;
}

nlohmann::json Summary(const std::string& dir) {
  std::ifstream in(dir + "/summary.json");
  return nlohmann::json::parse(in);
}

TEST(LaserGraphReplay, ReplaysTheRunsBackEndOnResimulatedScans) {
  const std::string run = LoopRun();
  const nlohmann::json s = Summary(run);
  const std::string world = testing::DataPath("worlds/loop/world.yaml");
  const ToolResult r =
      RunReplay("--world " + world + " --up-to-m 100 --visits 1 --closures " + run);
  ASSERT_EQ(r.code, 0) << r.err;
  ASSERT_FALSE(r.lines.empty());
  const nlohmann::json j = nlohmann::json::parse(r.lines.back());
  // The same keyframes as the run's back end at 100 m (one per filter
  // update of the best particle up to there), the same counts' identity.
  EXPECT_EQ(j["up_to_m"].get<double>(), 100.0);
  EXPECT_EQ(j["keyframes"].get<int>(), s["laser_graph_at"]["keyframes"].get<int>());
  EXPECT_EQ(j["visits_per_attempt"].get<int>(), 1);
  EXPECT_GT(j["attempts"].get<int>(), 0);
  EXPECT_EQ(j["attempts"].get<int>(),
            j["accepted"].get<int>() + j["rejected_inconsistent"].get<int>() +
                j["refused_score"].get<int>() + j["refused_ambiguous"].get<int>() +
                j["refused_reciprocal"].get<int>() + j["refused_unsupported"].get<int>());
  // One closure line per accepted novel closure before the run's line.
  EXPECT_EQ(static_cast<int>(r.lines.size()) - 1,
            j["accepted"].get<int>() - j["agreed"].get<int>());
  // The scans are simulated again with their own noise, the geometry is the
  // run's: the map before the back end is the run's map within noise.
  EXPECT_NEAR(j["map_error_before"].get<double>(), s["laser_graph_at"]["map_error"].get<double>(),
              0.02);
  EXPECT_EQ(j["run_map_error"].get<double>(), s["map_error"].get<double>());

  // The whole run, the default three visits per attempt: at least as many
  // attempts as with one.
  const ToolResult all = RunReplay("--world " + world + " " + run);
  ASSERT_EQ(all.code, 0) << all.err;
  const nlohmann::json k = nlohmann::json::parse(all.lines.back());
  EXPECT_EQ(k["up_to_m"], nullptr);
  EXPECT_EQ(k["keyframes"].get<int>(), s["laser_graph"]["keyframes"].get<int>());
  EXPECT_EQ(k["visits_per_attempt"].get<int>(), 3);
  const ToolResult one = RunReplay("--world " + world + " --visits 1 " + run);
  ASSERT_EQ(one.code, 0) << one.err;
  EXPECT_GE(k["attempts"].get<int>(),
            nlohmann::json::parse(one.lines.back())["attempts"].get<int>());
}

TEST(LaserGraphReplay, BadArgumentsAreUsageErrorsNamingTheFlag) {
  const std::string world = testing::DataPath("worlds/loop/world.yaml");
  const std::string run = testing::ScratchDir();
  ToolResult r = RunReplay("--world " + world + " --visits 0 " + run);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--visits"), std::string::npos) << r.err;
  r = RunReplay("--world " + world + " --up-to-m ten " + run);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--up-to-m needs a finite number, not 'ten'"), std::string::npos) << r.err;
  r = RunReplay("--world " + world + " --info-scale");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--info-scale"), std::string::npos) << r.err;
  r = RunReplay(run + " --world");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--world needs a world file"), std::string::npos) << r.err;
  r = RunReplay("--world " + world + " --no-such-flag " + run);
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("unknown option --no-such-flag"), std::string::npos) << r.err;
  // A folder without a run is skipped with a message; a malformed world is
  // an error naming the file.
  r = RunReplay("--world " + world + " " + run);
  EXPECT_EQ(r.code, 0);
  EXPECT_TRUE(r.lines.empty());
  EXPECT_NE(r.err.find("no summary.json"), std::string::npos) << r.err;
  const std::string bad = testing::WriteScratchFile("replay_bad_world.yaml", "robot: [1, 2\n");
  r = RunReplay("--world " + bad + " " + run);
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("replay_bad_world.yaml"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace sightline::cli
