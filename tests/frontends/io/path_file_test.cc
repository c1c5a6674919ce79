#include "frontends/io/path_file.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "frontends/io/text_io.h"
#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

using sightline::testing::ScratchDir;
using sightline::testing::ThrowsInputError;
using sightline::testing::WriteScratchFile;

Waypoint Make(double x, double y, std::optional<double> yaw_rad = std::nullopt) {
  Waypoint w;
  w.position_m = {x, y};
  w.yaw_rad = yaw_rad;
  return w;
}

TEST(PathFileTest, RoundTrip) {
  const std::vector<Waypoint> path = {Make(0.1, -2.5), Make(1.0 / 3.0, 7.25, M_PI / 2),
                                      Make(-4, 0, -2.9), Make(1e3, 1e-3, 0.0)};
  const std::string file = ScratchDir() + "/route.path";
  WritePathFile(path, file);
  const std::vector<Waypoint> back = ReadPathFile(file);
  ASSERT_EQ(back.size(), path.size());
  for (size_t i = 0; i < path.size(); ++i) {
    EXPECT_EQ(back[i].position_m, path[i].position_m) << i;  // exact
    ASSERT_EQ(back[i].yaw_rad.has_value(), path[i].yaw_rad.has_value()) << i;
    if (path[i].yaw_rad) {
      EXPECT_NEAR(*back[i].yaw_rad, *path[i].yaw_rad, 1e-14) << i;
    }
  }
}

TEST(PathFileTest, YawIsWrittenInDegrees) {
  const std::string file = ScratchDir() + "/deg.path";
  WritePathFile({Make(1, 2), Make(3, 4, M_PI)}, file);
  const std::string text = ReadTextFile(file);
  EXPECT_NE(text.find("\n1 2\n3 4 180\n"), std::string::npos) << text;
  EXPECT_EQ(text[0], '#');
}

TEST(PathFileTest, ReadsHandWrittenFile) {
  const std::string file = WriteScratchFile("hand.path",
                                            "# corridor loop\n"
                                            "\n"
                                            "0 0\n"
                                            "  5.5\t0   # trailing words are not comments\n");
  // A trailing comment is an extra field: reported, not silently ignored.
  EXPECT_TRUE(ThrowsInputError([&] { ReadPathFile(file); },
                               {file, ":4:", "waypoint", "expected 2 or 3 fields", "found 8"}));
  const std::string ok = WriteScratchFile("ok.path", "# loop\n\n0 0\n  5.5\t0 \r\n5.5 3 -90\n");
  const std::vector<Waypoint> w = ReadPathFile(ok);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_EQ(w[1].position_m, Eigen::Vector2d(5.5, 0));
  EXPECT_FALSE(w[1].yaw_rad.has_value());
  ASSERT_TRUE(w[2].yaw_rad.has_value());
  EXPECT_DOUBLE_EQ(*w[2].yaw_rad, -M_PI / 2);
}

struct BadPath {
  const char* name;
  const char* content;
  std::vector<std::string> fragments;
};

void PrintTo(const BadPath& bad, std::ostream* os) { *os << bad.name; }

class PathFileMalformedTest : public ::testing::TestWithParam<BadPath> {};

TEST_P(PathFileMalformedTest, ThrowsNamingFileLineAndProblem) {
  const BadPath& bad = GetParam();
  const std::string file = WriteScratchFile(std::string(bad.name) + ".path", bad.content);
  std::vector<std::string> fragments = bad.fragments;
  fragments.push_back(file);
  EXPECT_TRUE(ThrowsInputError([&] { ReadPathFile(file); }, fragments));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, PathFileMalformedTest,
    ::testing::Values(
        BadPath{"one_field",
                "0 0\n1\n",
                {":2:", "waypoint", "expected 2 or 3 fields (x y [yaw_deg]), found 1"}},
        BadPath{"truncated", "0 0\n1", {":2:", "found 1", "without a newline"}},
        BadPath{"four_fields", "0 0 0 0\n", {":1:", "found 4"}},
        BadPath{"nan", "0 0\nnan 1\n", {":2:", "field 1 (x)", "not a finite number"}},
        BadPath{"inf_yaw", "0 0 inf\n", {":1:", "(yaw_deg)", "not a finite number"}},
        BadPath{"bad_number", "# x y\n0 1..5\n", {":2:", "(y): '1..5' is not a number"}},
        BadPath{"empty", "", {"no waypoints"}},
        BadPath{"only_comments", "# nothing\n\n   \n", {"no waypoints"}}),
    [](const ::testing::TestParamInfo<BadPath>& p) { return std::string(p.param.name); });

TEST(PathFileTest, WriterRejectsBadInputAndLeavesNoFile) {
  const std::string file = ScratchDir() + "/bad.path";
  EXPECT_TRUE(ThrowsInputError([&] { WritePathFile({}, file); }, {file, "no waypoints"}));
  EXPECT_TRUE(ThrowsInputError(
      [&] {
        WritePathFile({Make(0, 0), Make(NAN, 1)}, file);
      },
      {file, "waypoint 1", "not finite"}));
  EXPECT_TRUE(
      ThrowsInputError([&] { WritePathFile({Make(0, 0, INFINITY)}, file); }, {file, "waypoint 0"}));
  EXPECT_FALSE(std::filesystem::exists(file));
}

}  // namespace
}  // namespace sightline::io
