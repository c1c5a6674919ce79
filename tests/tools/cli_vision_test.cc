// sightline detect and sightline intrinsics, driven in-process as a user
// would from the shell, on the real images in data/apriltag and data/calib.
#include <gtest/gtest.h>

#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "frontends/io/cameras_yaml.h"
#include "tests/support/cli_runner.h"
#include "tests/support/test_support.h"
#include "tools/sightline/command.h"

namespace sightline::cli {
namespace {

using ::sightline::testing::DataPath;

using Result = testing::CliResult;
using testing::RunCli;

TEST(CliVision, DetectPrintsEveryTagWithCornersInAprilTagOrder) {
  const std::string image = DataPath("apriltag/33369213973_9d9bb4cc96_c.jpg");
  const Result r = RunCli({"detect", "--image", image});
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["family"], "tag36h11");
  EXPECT_EQ(j["width"], 799);
  EXPECT_EQ(j["height"], 533);
  EXPECT_EQ(j["count"], 12);
  ASSERT_EQ(j["detections"].size(), 12u);
  // The leftmost tag: the reference's first line
  // (data/apriltag/33369213973_9d9bb4cc96_c.txt), in libapriltag's pixel
  // convention (+0.5); detections are sorted by id, then centre x.
  const auto& first = j["detections"][0];
  EXPECT_EQ(first["id"], 0);
  EXPECT_EQ(first["hamming"], 0);
  const double expected[4][2] = {
      {277.9247, 327.4884}, {250.3570, 329.7265}, {251.6721, 357.3356}, {279.4720, 354.6839}};
  ASSERT_EQ(first["corners"].size(), 4u);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(first["corners"][k][0].get<double>() + 0.5, expected[k][0], 0.25) << k;
    EXPECT_NEAR(first["corners"][k][1].get<double>() + 0.5, expected[k][1], 0.25) << k;
  }
  EXPECT_NE(r.err.find("12 tag36h11 tags"), std::string::npos) << r.err;
}

TEST(CliVision, DetectRejectsBadImagesFamiliesAndOptions) {
  const Result missing = RunCli({"detect", "--image", "/nonexistent/x.png"});
  EXPECT_EQ(missing.code, kExitInputError);
  EXPECT_NE(missing.err.find("/nonexistent/x.png: cannot read the image"), std::string::npos)
      << missing.err;
  const std::string image = DataPath("apriltag/33369213973_9d9bb4cc96_c.jpg");
  const Result family = RunCli({"detect", "--image", image, "--family", "tag37h11"});
  EXPECT_EQ(family.code, kExitInputError);
  EXPECT_NE(family.err.find("unknown tag family 'tag37h11'"), std::string::npos) << family.err;
  const Result decimate = RunCli({"detect", "--image", image, "--decimate", "0"});
  EXPECT_EQ(decimate.code, kExitInputError);
  EXPECT_EQ(RunCli({"detect"}).code, kExitUsage);
  // Other families find nothing here; decimation finds fewer tags.
  const Result other = RunCli({"detect", "--image", image, "--family", "tag25h9"});
  ASSERT_EQ(other.code, 0) << other.err;
  EXPECT_EQ(nlohmann::json::parse(other.out)["count"], 0);
  const Result fast =
      RunCli({"detect", "--image", image, "--decimate", "2", "--refine-edges", "--threads", "2"});
  ASSERT_EQ(fast.code, 0) << fast.err;
  const auto jf = nlohmann::json::parse(fast.out);
  EXPECT_LE(jf["count"].get<int>(), 12);
  EXPECT_EQ(jf["options"]["decimate"], 2.0);
  EXPECT_EQ(jf["options"]["refine_edges"], true);
}

TEST(CliVision, IntrinsicsCalibratesTheOpenCvChessboardAndWritesTheCameraYaml) {
  std::vector<std::string> args = {"intrinsics", "--board", "chessboard:9x6:0.025", "--images"};
  for (int i : {1, 2, 3, 4, 5, 6, 7, 8, 9, 11, 12, 13, 14}) {
    char name[32];
    std::snprintf(name, sizeof(name), "calib/left%02d.jpg", i);
    args.push_back(DataPath(name));
  }
  const std::string missing = ::sightline::testing::ScratchDir() + "/left10.jpg";
  args.push_back(missing);  // OpenCV's samples have no left10
  const std::string yaml = ::sightline::testing::ScratchDir() + "/camera.yaml";
  args.insert(args.end(), {"--out", yaml, "--camera-id", "left"});
  const Result r = RunCli(args);
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["views_used"], 13);
  EXPECT_EQ(j["views_rejected"], 1);
  EXPECT_NEAR(j["rms_px"].get<double>(), 0.196, 0.01);
  EXPECT_NEAR(j["camera_matrix"][0].get<double>(), 532.8, 0.005 * 532.8);
  EXPECT_NEAR(j["camera_matrix"][4].get<double>(), 532.9, 0.005 * 532.9);
  EXPECT_EQ(j["distortion"].size(), 5u);
  EXPECT_EQ(j["views"][13]["image"], missing);
  EXPECT_EQ(j["views"][13]["used"], false);
  EXPECT_EQ(j["views"][13]["reason"], "cannot read the image");
  EXPECT_NE(r.err.find("warning: " + missing + ": skipped, cannot read the image"),
            std::string::npos)
      << r.err;

  const std::vector<io::CameraRecord> cams = io::ReadCamerasYaml(yaml);
  ASSERT_EQ(cams.size(), 1u);
  EXPECT_EQ(cams[0].camera.id, "left");
  EXPECT_TRUE(cams[0].intrinsics_only);
  EXPECT_FALSE(cams[0].seen);
  EXPECT_EQ(cams[0].camera.intrinsics.width, 640);
  EXPECT_DOUBLE_EQ(cams[0].camera.intrinsics.fx, j["camera_matrix"][0].get<double>());
  EXPECT_DOUBLE_EQ(cams[0].camera.intrinsics.distortion[4], j["distortion"][4].get<double>());
  // sightline check accepts what intrinsics wrote.
  EXPECT_EQ(RunCli({"check", yaml}).code, 0);
}

TEST(CliVision, IntrinsicsWithoutAUsableViewOrWithABadBoardFails) {
  const std::string image = DataPath("apriltag/33369213973_9d9bb4cc96_c.jpg");
  const Result none =
      RunCli({"intrinsics", "--board", "chessboard:9x6:0.025", "--images", image, "/nope.jpg"});
  EXPECT_EQ(none.code, kExitInputError);
  EXPECT_NE(none.err.find("no usable view"), std::string::npos) << none.err;
  const Result board = RunCli({"intrinsics", "--board", "chessboard:9x6", "--images", image});
  EXPECT_EQ(board.code, kExitInputError);
  EXPECT_NE(board.err.find("chessboard:COLSxROWS:SQUARE_M"), std::string::npos) << board.err;
  EXPECT_EQ(RunCli({"intrinsics", "--images", image}).code, kExitUsage);
}

}  // namespace
}  // namespace sightline::cli
