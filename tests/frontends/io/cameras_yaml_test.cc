#include "frontends/io/cameras_yaml.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>

#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

using ::sightline::testing::Pose3Near;
using ::sightline::testing::ScratchDir;
using ::sightline::testing::ThrowsInputError;
using ::sightline::testing::WriteScratchFile;

CameraRecord SampleCamera(const std::string& id) {
  CameraRecord r;
  r.camera.id = id;
  CameraIntrinsics& k = r.camera.intrinsics;
  k.width = 640;
  k.height = 480;
  k.fx = 525.0 + 1.0 / 3.0;
  k.fy = 524.25;
  k.cx = 319.5;
  k.cy = 239.5e0 + 1e-9;
  k.distortion = {-0.28340811, 0.07395907, 0.00019359, 1.76187114e-05, -1.0 / 7.0};
  r.camera.pose_map_camera = MakePose3(
      Eigen::Vector3d(2.5, -1.0 / 3.0, 2.75),
      Eigen::Quaterniond(Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, -2, 0.5).normalized())));
  r.camera.max_detection_range_m = 6.5;
  Eigen::Matrix<double, 6, 6> a;
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) a(i, j) = std::sin(1.0 + i * 6 + j);
  }
  const Eigen::Matrix<double, 6, 6> c =
      1e-4 * (a * a.transpose()) + 1e-6 * Eigen::Matrix<double, 6, 6>::Identity();
  // The product is symmetric only up to rounding; make it exactly so.
  r.covariance = 0.5 * (c + c.transpose());
  r.num_detections = 12;
  return r;
}

// A minimal valid file; tests edit it with Replace().
const char kValid[] =
    "cameras:\n"
    "  - id: cam01\n"
    "    status: calibrated\n"
    "    resolution: [640, 480]\n"
    "    camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
    "    distortion: [0.1, -0.2, 0.001, 0.002, 0.05]\n"
    "    T_map_camera:\n"
    "      position: [1, 2, 3]\n"
    "      quaternion: [0, 0, 0, 1]\n"
    "    detections: 3\n"
    "    max_range: 7.5\n";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---------------------------------------------------------------- round trip

TEST(CamerasYamlTest, RoundTrip) {
  std::vector<CameraRecord> cams = {SampleCamera("cam01"), SampleCamera("hall-east 2")};
  cams[1].seen = false;
  cams[1].covariance.reset();
  cams[1].num_detections = 0;
  cams[1].camera.pose_map_camera = Pose3::Identity();
  const std::string path = ScratchDir() + "/cameras.yaml";
  WriteCamerasYaml(cams, path);

  const std::vector<CameraRecord> r = ReadCamerasYaml(path);
  ASSERT_EQ(r.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    const CameraSpec& e = cams[i].camera;
    const CameraSpec& a = r[i].camera;
    EXPECT_EQ(a.id, e.id);
    EXPECT_EQ(r[i].seen, cams[i].seen);
    EXPECT_EQ(a.intrinsics.width, e.intrinsics.width);
    EXPECT_EQ(a.intrinsics.height, e.intrinsics.height);
    EXPECT_EQ(a.intrinsics.Params(), e.intrinsics.Params());  // exact
    EXPECT_EQ(a.pose_map_camera.translation(), e.pose_map_camera.translation());
    EXPECT_TRUE(Pose3Near(e.pose_map_camera, a.pose_map_camera, 0.0, 1e-14));
    EXPECT_EQ(a.max_detection_range_m, e.max_detection_range_m);
    EXPECT_EQ(r[i].num_detections, cams[i].num_detections);
    ASSERT_EQ(r[i].covariance.has_value(), cams[i].covariance.has_value());
    if (cams[i].covariance) {
      EXPECT_EQ(*r[i].covariance, *cams[i].covariance);
    }
  }
  // The text is plain YAML a person can read and edit.
  const std::string text = ReadAll(path);
  EXPECT_NE(text.find("  - id: cam01\n    status: calibrated\n    resolution: [640, 480]\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("status: unseen"), std::string::npos);
}

TEST(CamerasYamlTest, EmptyNetworkRoundTrips) {
  const std::string path = ScratchDir() + "/none.yaml";
  WriteCamerasYaml({}, path);
  EXPECT_TRUE(ReadCamerasYaml(path).empty());
  EXPECT_TRUE(ReadCamerasYaml(WriteScratchFile("null.yaml", "cameras:\n")).empty());
}

TEST(CamerasYamlTest, ReadsHandWrittenFile) {
  const std::vector<CameraRecord> r = ReadCamerasYaml(WriteScratchFile("c.yaml", kValid));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].camera.id, "cam01");
  EXPECT_TRUE(r[0].seen);
  EXPECT_EQ(r[0].camera.intrinsics.fx, 500.0);
  EXPECT_EQ(r[0].camera.intrinsics.cy, 240.0);
  EXPECT_EQ(r[0].camera.intrinsics.distortion[4], 0.05);
  EXPECT_EQ(r[0].camera.pose_map_camera.translation(), Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(r[0].num_detections, 3);
  EXPECT_EQ(r[0].camera.max_detection_range_m, 7.5);
  EXPECT_FALSE(r[0].covariance.has_value());
}

TEST(CamerasYamlTest, OptionalKeysAndNearUnitQuaternion) {
  std::string yaml = kValid;
  yaml = Replace(yaml, "    detections: 3\n    max_range: 7.5\n", "");
  // 4 decimals (norm 0.99998): accepted and normalised.
  yaml = Replace(yaml, "[0, 0, 0, 1]", "[0, 0, 0.7071, 0.7071]");
  const std::vector<CameraRecord> r = ReadCamerasYaml(WriteScratchFile("c.yaml", yaml));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_EQ(r[0].num_detections, 0);
  EXPECT_EQ(r[0].camera.max_detection_range_m, CameraSpec().max_detection_range_m);
  const Eigen::Matrix3d rot = r[0].camera.pose_map_camera.linear();
  EXPECT_NEAR((rot.transpose() * rot - Eigen::Matrix3d::Identity()).norm(), 0.0, 1e-15);
}

TEST(CamerasYamlTest, UnseenCameraMayOmitPose) {
  std::string yaml = Replace(kValid, "calibrated", "unseen");
  yaml = Replace(
      yaml, "    T_map_camera:\n      position: [1, 2, 3]\n      quaternion: [0, 0, 0, 1]\n", "");
  const std::vector<CameraRecord> r = ReadCamerasYaml(WriteScratchFile("c.yaml", yaml));
  ASSERT_EQ(r.size(), 1u);
  EXPECT_FALSE(r[0].seen);
  EXPECT_TRUE(r[0].camera.pose_map_camera.isApprox(Pose3::Identity()));
}

TEST(CamerasYamlTest, AcceptsRoundingLevelCovarianceAsymmetry) {
  std::string cov = "[";
  for (int i = 0; i < 6; ++i) {
    for (int j = 0; j < 6; ++j) {
      double v = i == j ? 0.01 : 0.0;
      if (i == 0 && j == 1) v = 1e-3;
      if (i == 1 && j == 0) v = 1e-3 + 1e-15;  // as printed by a tool with 16 digits
      std::ostringstream s;
      s.precision(17);
      s << v;
      cov += (i + j == 0 ? "" : ", ") + s.str();
    }
  }
  cov += "]";
  const std::string yaml = std::string(kValid) + "    covariance: " + cov + "\n";
  const std::vector<CameraRecord> r = ReadCamerasYaml(WriteScratchFile("c.yaml", yaml));
  ASSERT_TRUE(r[0].covariance.has_value());
  EXPECT_EQ((*r[0].covariance)(0, 1), (*r[0].covariance)(1, 0));
}

// ---------------------------------------------------------------- malformed

struct BadCase {
  const char* name;
  std::string yaml;
  std::vector<std::string> fragments;  // besides "cameras.yaml"
};

void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class CamerasYamlBadTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(CamerasYamlBadTest, NamesFileLineAndProblem) {
  const std::string path = WriteScratchFile("cameras.yaml", GetParam().yaml);
  std::vector<std::string> fragments = GetParam().fragments;
  fragments.push_back("cameras.yaml");
  EXPECT_TRUE(ThrowsInputError([&] { ReadCamerasYaml(path); }, fragments));
}

std::string Covariance(const std::string& first, const std::string& second) {
  // diag(1) with entries (0, 1) and (1, 0) set.
  std::string s = "    covariance: [";
  for (int i = 0; i < 36; ++i) {
    std::string v = i % 7 == 0 ? "1" : "0";
    if (i == 1) v = first;
    if (i == 6) v = second;
    s += (i == 0 ? "" : ", ") + v;
  }
  return s + "]\n";
}

const std::string kV = kValid;
const std::string kSecond =
    "  - id: cam01\n"
    "    status: unseen\n"
    "    resolution: [640, 480]\n"
    "    camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n"
    "    distortion: [0, 0, 0, 0, 0]\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, CamerasYamlBadTest,
    ::testing::Values(
        BadCase{"empty", "", {"empty file"}},
        BadCase{"no_cameras_key", "other: 1\n", {"missing key 'cameras'"}},
        BadCase{"cameras_not_list", "cameras: 3\n", {":1:", "'cameras' must be a list"}},
        BadCase{"syntax", "cameras:\n  - id: [cam01\n", {"invalid YAML"}},
        BadCase{
            "renamed_id", Replace(kV, "id: cam01", "name: cam01"), {":2:", "unknown key 'name'"}},
        BadCase{"missing_id",
                Replace(kV, "  - id: cam01\n    status", "  - status"),
                {":2:", "missing key 'id'"}},
        BadCase{"missing_status",
                Replace(kV, "    status: calibrated\n", ""),
                {":2:", "camera 'cam01': missing key 'status'"}},
        BadCase{"bad_status",
                Replace(kV, "calibrated", "maybe"),
                {":3:", "'status' must be calibrated or unseen"}},
        BadCase{"missing_matrix",
                Replace(kV, "    camera_matrix: [500, 0, 320, 0, 500, 240, 0, 0, 1]\n", ""),
                {":2:", "missing key 'camera_matrix'"}},
        BadCase{
            "missing_pose",
            Replace(
                kV,
                "    T_map_camera:\n      position: [1, 2, 3]\n      quaternion: [0, 0, 0, 1]\n",
                ""),
            {":2:", "missing key 'T_map_camera'"}},
        BadCase{
            "skew", Replace(kV, "[500, 0, 320", "[500, 0.5, 320"), {":5:", "skew 0.5 is not 0"}},
        BadCase{"bottom_row", Replace(kV, "240, 0, 0, 1]", "240, 0, 0, 2]"), {":5:", "[0, 0, 1]"}},
        BadCase{"lower_entry", Replace(kV, "320, 0, 500", "320, 1, 500"), {":5:", "[0, fy, cy]"}},
        BadCase{"negative_focal",
                Replace(kV, "[500, 0, 320", "[-500, 0, 320"),
                {":5:", "fx -500", "must be > 0"}},
        BadCase{"matrix_short",
                Replace(kV, ", 0, 0, 1]", ", 0, 0]"),
                {":5:", "'camera_matrix' must be a list of 9 numbers (found 8)"}},
        BadCase{"matrix_nan",
                Replace(kV, "[500, 0, 320", "[nan, 0, 320"),
                {":5:", "camera_matrix[0]", "not a finite number"}},
        BadCase{"matrix_yaml_inf",
                Replace(kV, "[500, 0, 320", "[.inf, 0, 320"),
                {":5:", "'.inf' is not a number"}},
        BadCase{"distortion_text",
                Replace(kV, "0.1, -0.2", "0.1, abc"),
                {":6:", "distortion[1]", "'abc' is not a number"}},
        BadCase{"distortion_4", Replace(kV, ", 0.05]", "]"), {":6:", "list of 5 numbers"}},
        BadCase{"resolution_zero",
                Replace(kV, "[640, 480]", "[0, 480]"),
                {":4:", "resolution width", "outside"}},
        BadCase{"resolution_float",
                Replace(kV, "[640, 480]", "[640.5, 480]"),
                {":4:", "'640.5' is not an integer"}},
        BadCase{"quaternion_norm",
                Replace(kV, "[0, 0, 0, 1]", "[0, 0, 0, 0.9]"),
                {":9:", "norm 0.9", "expected 1"}},
        BadCase{"quaternion_zero", Replace(kV, "[0, 0, 0, 1]", "[0, 0, 0, 0]"), {":9:", "norm 0"}},
        BadCase{"position_short", Replace(kV, "[1, 2, 3]", "[1, 2]"), {":8:", "list of 3"}},
        BadCase{"pose_unknown_key",
                Replace(kV, "position:", "positon:"),
                {":8:", "unknown key 'positon'"}},
        BadCase{"detections_negative",
                Replace(kV, "detections: 3", "detections: -1"),
                {":10:", "'detections': -1 is outside"}},
        BadCase{"max_range_zero",
                Replace(kV, "max_range: 7.5", "max_range: 0"),
                {":11:", "'max_range' 0 must be > 0"}},
        BadCase{"unknown_key", kV + "    max_rnage: 3\n", {":12:", "unknown key 'max_rnage'"}},
        BadCase{
            "duplicate_key", kV + "    detections: 4\n", {":12:", "duplicate key 'detections'"}},
        BadCase{"null_value",
                Replace(kV, "status: calibrated", "status:"),
                {":3:", "'status' has no value"}},
        BadCase{"duplicate_id", kV + kSecond, {":12:", "duplicate camera id 'cam01'", "line 2"}},
        BadCase{"covariance_short",
                kV + "    covariance: [1, 2, 3]\n",
                {":12:", "list of 36 numbers (found 3)"}},
        BadCase{"covariance_asymmetric",
                kV + Covariance("0.5", "0.4"),
                {":12:", "covariance is not symmetric"}},
        BadCase{"covariance_indefinite",
                kV + Covariance("2", "2"),
                {":12:", "not positive semi-definite", "-1"}},
        BadCase{
            "entry_not_map", "cameras:\n  - cam01\n", {":2:", "each camera must be a mapping"}}),
    [](const ::testing::TestParamInfo<BadCase>& p) { return std::string(p.param.name); });

TEST(CamerasYamlTest, MissingFileIsInputError) {
  EXPECT_TRUE(ThrowsInputError([] { ReadCamerasYaml(ScratchDir() + "/none.yaml"); },
                               {"none.yaml", "cannot open"}));
}

TEST(CamerasYamlTest, WriterRefusesWhatTheReaderWouldReject) {
  const std::string dir = ScratchDir();
  std::vector<CameraRecord> cams = {SampleCamera("a"), SampleCamera("a")};
  EXPECT_TRUE(ThrowsInputError([&] { WriteCamerasYaml(cams, dir + "/dup.yaml"); },
                               {"dup.yaml", "duplicate camera id 'a'"}));
  cams.pop_back();
  cams[0].camera.intrinsics.distortion[2] = NAN;
  EXPECT_TRUE(ThrowsInputError([&] { WriteCamerasYaml(cams, dir + "/nan.yaml"); },
                               {"nan.yaml", "camera 'a'", "non-finite"}));
  EXPECT_FALSE(std::filesystem::exists(dir + "/nan.yaml"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/nan.yaml.tmp"));
}

}  // namespace
}  // namespace sightline::io
