// `sightline posegraph`, driven in-process as a user would from the shell.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>
#include <sstream>

#include "frontends/io/g2o.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

using Result = testing::CliResult;
using testing::RunCli;

TEST(PosegraphCli, SolvesCsailAndWritesTheResult) {
  const std::string out = testing::ScratchDir() + "/csail_opt.g2o";
  const Result r = RunCli({"posegraph", "--g2o", testing::DataPath("posegraph/sesync_CSAIL.g2o.gz"),
                           "--init", "chordal", "--cost", "sesync", "--out", out, "--threads", "1",
                           "--max-iterations", "50"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dimension"], 2);
  EXPECT_EQ(j["vertices"], 1045);
  EXPECT_EQ(j["edges"], 1172);
  EXPECT_EQ(j["created_vertices"], 1045);  // the file has edges only
  EXPECT_EQ(j["init"], "chordal");
  EXPECT_EQ(j["cost"], "sesync");
  EXPECT_NEAR(j["final_cost"].get<double>(), 31.7037, 31.7037e-4);
  EXPECT_GE(j["initial_cost"].get<double>(), j["final_cost"].get<double>());
  EXPECT_GT(j["iterations"].get<int>(), 0);
  EXPECT_GT(j["solve_time_s"].get<double>(), 0.0);
  EXPECT_EQ(j["termination"], "CONVERGENCE");
  // The written graph reads back and is at the optimum: solving it again
  // from its own vertices starts where the first solve ended.
  const io::G2oGraph written = io::ReadG2o(out);
  EXPECT_EQ(written.vertices2.size(), 1045u);
  const Result again = RunCli({"posegraph", "--g2o", out, "--init", "file", "--cost", "sesync"});
  ASSERT_EQ(again.code, kExitOk) << again.err;
  const auto j2 = nlohmann::json::parse(again.out);
  EXPECT_NEAR(j2["initial_cost"].get<double>(), j["final_cost"].get<double>(), 1e-6);
}

TEST(PosegraphCli, Solves3DMahalanobis) {
  const Result r = RunCli({"posegraph", "--g2o", testing::DataPath("posegraph/smallGrid3D.g2o.gz"),
                           "--init", "odometry", "--cost", "mahalanobis", "--loss", "huber",
                           "--loss-scale", "10", "--trust-region", "lm"});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["dimension"], 3);
  EXPECT_EQ(j["vertices"], 125);
  EXPECT_EQ(j["edges"], 297);
  EXPECT_LT(j["final_cost"].get<double>(), j["initial_cost"].get<double>());
}

TEST(PosegraphCli, BadFileIsAnInputErrorNamingTheLine) {
  const std::string bad = testing::WriteScratchFile(
      "bad.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0 1 0 0 -1 0 1\n");
  const Result r = RunCli({"posegraph", "--g2o", bad});
  EXPECT_EQ(r.code, kExitInputError);
  EXPECT_NE(r.err.find("bad.g2o:3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("positive definite"), std::string::npos) << r.err;

  const Result missing = RunCli({"posegraph", "--g2o", testing::ScratchDir() + "/none.g2o"});
  EXPECT_EQ(missing.code, kExitInputError);

  const std::string split = testing::WriteScratchFile(
      "split.g2o", "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\nEDGE_SE2 2 3 1 0 0 1 0 0 1 0 1\n");
  const Result disconnected = RunCli({"posegraph", "--g2o", split});
  EXPECT_EQ(disconnected.code, kExitInputError);
  EXPECT_NE(disconnected.err.find("not connected"), std::string::npos) << disconnected.err;
}

TEST(PosegraphCli, UnknownRecordsAreReported) {
  const std::string path =
      testing::WriteScratchFile("extra.g2o",
                                "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nPARAMS_SE2OFFSET 0 0 0 0\n"
                                "EDGE_SE2 0 1 1 0 0 1 0 0 1 0 1\n");
  const Result r = RunCli({"posegraph", "--g2o", path});
  ASSERT_EQ(r.code, kExitOk) << r.err;
  EXPECT_NE(r.err.find("skipped 1 'PARAMS_SE2OFFSET'"), std::string::npos) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["skipped_records"]["PARAMS_SE2OFFSET"], 1);
}

TEST(PosegraphCli, BadOptionsAreUsageErrors) {
  const std::string g2o = testing::DataPath("posegraph/sesync_CSAIL.g2o.gz");
  EXPECT_EQ(RunCli({"posegraph", "--g2o", g2o, "--cost", "chi2"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"posegraph", "--g2o", g2o, "--init", "random"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"posegraph", "--g2o", g2o, "--threads", "0"}).code, kExitUsage);
  EXPECT_EQ(RunCli({"posegraph"}).code, kExitUsage);
}

}  // namespace
}  // namespace sightline::cli
