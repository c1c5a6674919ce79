#include "frontends/io/world_file.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "frontends/io/map_server.h"
#include "frontends/io/path_file.h"
#include "frontends/sim/world_gen.h"
#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

namespace fs = std::filesystem;
using ::sightline::testing::DataPath;
using ::sightline::testing::Pose3Near;
using ::sightline::testing::ScratchDir;
using ::sightline::testing::ThrowsInputError;

std::string ReadAll(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ------------------------------------------------------------ shipped worlds

std::vector<std::string> ShippedWorldFiles() {
  std::vector<std::string> out;
  for (const auto& entry : fs::directory_iterator(DataPath("worlds"))) {
    const fs::path world = entry.path() / "world.yaml";
    if (entry.is_directory() && fs::exists(world)) out.push_back(world.string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(WorldFileTest, ReadsEveryShippedWorld) {
  const std::vector<std::string> files = ShippedWorldFiles();
  std::set<std::string> names;
  for (const std::string& f : files) names.insert(fs::path(f).parent_path().filename().string());
  for (const char* expected : {"corridor", "hospital", "loop", "willow"}) {
    EXPECT_EQ(names.count(expected), 1u) << "data/worlds/" << expected << "/world.yaml missing";
  }
  for (const std::string& file : files) {
    SCOPED_TRACE(file);
    const World world = ReadWorldFile(file);
    EXPECT_FALSE(world.name.empty());
    EXPECT_FALSE(world.map.empty());
    EXPECT_TRUE(fs::exists(world.map_path)) << world.map_path;
    EXPECT_TRUE(world.map.IsFreeAt(world.start_pose_map_robot.translation()));
    EXPECT_GE(world.cameras.size(), 5u);
    EXPECT_EQ(world.target.tags.size(), 4u);
    std::set<std::string> ids;
    for (const CameraSpec& c : world.cameras) {
      EXPECT_TRUE(ids.insert(c.id).second) << c.id;
      EXPECT_TRUE(c.intrinsics.IsValid()) << c.id;
      EXPECT_TRUE(IsFinite(c.pose_map_camera)) << c.id;
      const double z = c.pose_map_camera.translation().z();
      EXPECT_GE(z, 2.0) << c.id << " hangs on a wall, above people";
      EXPECT_LE(z, 3.0) << c.id;
      EXPECT_LT(c.pose_map_camera.linear().col(2).z(), 0.0) << c.id << " looks down";
    }
    // Every shipped world has a demo path that reads.
    const std::string path = (fs::path(file).parent_path() / "demo_path.txt").string();
    EXPECT_GE(ReadPathFile(path).size(), 2u);
  }
}

TEST(WorldFileTest, HospitalMatchesItsDocumentedMap) {
  const World world = ReadWorldFile(DataPath("worlds/hospital/world.yaml"));
  EXPECT_EQ(world.name, "hospital");
  EXPECT_DOUBLE_EQ(world.map.resolution_m(), 0.05);
  EXPECT_NEAR(world.map.width() * 0.05, 26.6, 0.06);
  EXPECT_NEAR(world.map.height() * 0.05, 58.2, 0.06);
  EXPECT_NEAR(world.map.geometry().origin_m.x(), -13.4, 1e-9);
  EXPECT_NEAR(world.map.geometry().origin_m.y(), -35.7, 1e-9);
  // The derived YAML keeps the image's three classes (data/maps/SOURCES.md).
  size_t free = 0, unknown = 0, occupied = 0;
  for (const int8_t v : world.map.cells()) {
    if (v < 0)
      ++unknown;
    else if (v > 65)
      ++occupied;
    else if (v < 20)
      ++free;
  }
  EXPECT_EQ(free, 472084u);
  EXPECT_EQ(unknown, 119064u);
  EXPECT_EQ(occupied, 26936u);
  EXPECT_GE(world.cameras.size(), 9u);
  EXPECT_LE(world.cameras.size(), 12u);
  // camera_defaults apply; per-camera keys override them.
  const CameraSpec* cam01 = world.FindCamera("cam01");
  ASSERT_NE(cam01, nullptr);
  EXPECT_NEAR(cam01->intrinsics.HorizontalFov(), 70.0 * M_PI / 180.0, 1e-9);
  EXPECT_DOUBLE_EQ(cam01->intrinsics.distortion[0], -0.08);
  const CameraSpec* cam05 = world.FindCamera("cam05");
  ASSERT_NE(cam05, nullptr);
  EXPECT_EQ(cam05->intrinsics.width, 800);
  EXPECT_DOUBLE_EQ(cam05->intrinsics.fx, 571.26);
}

// The generated worlds in data/ are what GenerateWorld makes today.
TEST(WorldFileTest, ShippedGeneratedWorldsMatchTheGenerator) {
  using Kind = sim::GeneratedWorldOptions::Kind;
  for (const Kind kind : {Kind::kCorridor, Kind::kLoop}) {
    sim::GeneratedWorldOptions options;
    options.kind = kind;
    const World expected = sim::GenerateWorld(options);
    SCOPED_TRACE(expected.name);
    const World shipped = ReadWorldFile(DataPath("worlds/" + expected.name + "/world.yaml"));
    EXPECT_EQ(shipped.map.cells(), expected.map.cells());
    EXPECT_EQ(shipped.map.width(), expected.map.width());
    EXPECT_TRUE(shipped.map.geometry().origin_m.isApprox(expected.map.geometry().origin_m, 1e-9));
    ASSERT_EQ(shipped.cameras.size(), expected.cameras.size());
    for (size_t i = 0; i < expected.cameras.size(); ++i) {
      EXPECT_EQ(shipped.cameras[i].id, expected.cameras[i].id);
      EXPECT_TRUE(Pose3Near(expected.cameras[i].pose_map_camera, shipped.cameras[i].pose_map_camera,
                            1e-9, 1e-9));
    }
  }
}

// ---------------------------------------------------------------- round trip

void ExpectWorldsEqual(const World& a, const World& b) {
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.map.cells(), b.map.cells());
  EXPECT_NEAR(a.start_pose_map_robot.x, b.start_pose_map_robot.x, 1e-12);
  EXPECT_NEAR(a.start_pose_map_robot.y, b.start_pose_map_robot.y, 1e-12);
  EXPECT_NEAR(a.start_pose_map_robot.yaw, b.start_pose_map_robot.yaw, 1e-12);
  EXPECT_DOUBLE_EQ(a.robot_radius_m, b.robot_radius_m);
  EXPECT_EQ(a.laser.beams, b.laser.beams);
  EXPECT_NEAR(a.laser.fov_rad, b.laser.fov_rad, 1e-12);
  EXPECT_DOUBLE_EQ(a.laser.max_range_m, b.laser.max_range_m);
  EXPECT_DOUBLE_EQ(a.laser.range_noise_stddev_m, b.laser.range_noise_stddev_m);
  EXPECT_DOUBLE_EQ(a.laser.rate_hz, b.laser.rate_hz);
  EXPECT_NEAR(a.laser.pose_robot_laser.x, b.laser.pose_robot_laser.x, 1e-12);
  EXPECT_NEAR(a.laser.pose_robot_laser.yaw, b.laser.pose_robot_laser.yaw, 1e-12);
  EXPECT_EQ(a.odometry_noise.alphas, b.odometry_noise.alphas);
  EXPECT_DOUBLE_EQ(a.pixel_noise_stddev_px, b.pixel_noise_stddev_px);
  EXPECT_NEAR(a.max_view_angle_rad, b.max_view_angle_rad, 1e-12);
  EXPECT_DOUBLE_EQ(a.camera_rate_hz, b.camera_rate_hz);
  EXPECT_EQ(a.target.family, b.target.family);
  ASSERT_EQ(a.target.tags.size(), b.target.tags.size());
  for (size_t i = 0; i < a.target.tags.size(); ++i) {
    EXPECT_EQ(a.target.tags[i].id, b.target.tags[i].id);
    EXPECT_DOUBLE_EQ(a.target.tags[i].size_m, b.target.tags[i].size_m);
    EXPECT_TRUE(
        Pose3Near(a.target.tags[i].pose_robot_tag, b.target.tags[i].pose_robot_tag, 1e-12, 1e-12));
  }
  ASSERT_EQ(a.cameras.size(), b.cameras.size());
  for (size_t i = 0; i < a.cameras.size(); ++i) {
    const CameraSpec& ca = a.cameras[i];
    const CameraSpec& cb = b.cameras[i];
    EXPECT_EQ(ca.id, cb.id);
    EXPECT_EQ(ca.intrinsics.width, cb.intrinsics.width);
    EXPECT_EQ(ca.intrinsics.height, cb.intrinsics.height);
    for (int k = 0; k < CameraIntrinsics::kNumParams; ++k) {
      EXPECT_NEAR(ca.intrinsics.Params()[k], cb.intrinsics.Params()[k], 1e-12) << k;
    }
    EXPECT_DOUBLE_EQ(ca.max_detection_range_m, cb.max_detection_range_m);
    EXPECT_TRUE(Pose3Near(ca.pose_map_camera, cb.pose_map_camera, 1e-12, 1e-12));
  }
}

TEST(WorldFileTest, RoundTrip) {
  sim::GeneratedWorldOptions options;
  options.length_m = 16.0;
  options.resolution_m = 0.1;
  World world = sim::GenerateWorld(options);
  world.name = "round trip";
  world.start_pose_map_robot = Pose2(2.0, 1.1, 0.3);
  world.laser.pose_robot_laser = Pose2(0.12, -0.02, 0.05);
  world.laser.beams = 181;
  world.odometry_noise.alphas = {0.1, 0.02, 0.3, 0.04};
  world.pixel_noise_stddev_px = 0.8;
  world.camera_rate_hz = 7.5;
  world.cameras[0].intrinsics.distortion = {-0.2, 0.05, 0.001, -0.002, 0.01};
  world.cameras[1].max_detection_range_m = 6.0;
  // A tilted tag needs rpy_deg in the file; the vertical ones use facing_deg.
  world.target.tags[1].pose_robot_tag.linear() = RotationFromRpy(-1.2, 0.3, 0.4);

  const std::string dir = ScratchDir();
  WriteMapServer(world.map, dir + "/map.yaml");
  WriteWorldFile(world, dir + "/world.yaml", "map.yaml");
  const World back = ReadWorldFile(dir + "/world.yaml");
  ExpectWorldsEqual(world, back);
  EXPECT_EQ(back.map_path, dir + "/map.yaml");
  const std::string text = ReadAll(dir + "/world.yaml");
  EXPECT_NE(text.find("facing_deg"), std::string::npos);
  EXPECT_NE(text.find("rpy_deg"), std::string::npos);

  // Writing what was read gives the same file.
  WriteWorldFile(back, dir + "/again.yaml", "map.yaml");
  EXPECT_EQ(ReadAll(dir + "/again.yaml"), text);
}

// ------------------------------------------------------------- bad input

// A small valid world; the tests below break one line of it at a time. The
// line numbers in the comments are the ones the errors must name.
const char kBaseWorld[] =
    "name: test\n"                                                           // 1
    "map: map.yaml\n"                                                        // 2
    "robot:\n"                                                               // 3
    "  start: [1.0, 1.0, 0]\n"                                               // 4
    "  radius: 0.25\n"                                                       // 5
    "laser:\n"                                                               // 6
    "  beams: 181\n"                                                         // 7
    "  range_noise: 0.01\n"                                                  // 8
    "detection:\n"                                                           // 9
    "  pixel_noise: 0.5\n"                                                   // 10
    "target:\n"                                                              // 11
    "  tags:\n"                                                              // 12
    "    - {id: 0, size: 0.2, position: [0.1, 0, 0.6], facing_deg: 0}\n"     // 13
    "    - {id: 1, size: 0.2, position: [-0.1, 0, 0.6], facing_deg: 180}\n"  // 14
    "camera_defaults:\n"                                                     // 15
    "  hfov_deg: 60\n"                                                       // 16
    "cameras:\n"                                                             // 17
    "  - id: cam01\n"                                                        // 18
    "    position: [9.7, 3.0, 2.5]\n"                                        // 19
    "    look_at: [5.0, 3.0, 1.0]\n"                                         // 20
    "  - id: cam02\n"                                                        // 21
    "    position: [0.3, 5.7, 2.5]\n"                                        // 22
    "    look_at: [4.0, 3.0, 1.0]\n"                                         // 23
    "    intrinsics: [457.0, 457.0, 319.5, 239.5]\n";                        // 24

// A 10 m x 6 m room at 0.1 m: free inside, a wall of one cell around it.
std::string WriteRoomMap(const std::string& dir) {
  GridGeometry g;
  g.resolution_m = 0.1;
  g.width = 100;
  g.height = 60;
  OccupancyMap map(g, 0);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (x == 0 || y == 0 || x == g.width - 1 || y == g.height - 1) map.set({x, y}, 100);
    }
  }
  map.set(g.WorldToCell({5.05, 5.05}), 100);  // a pillar
  WriteMapServer(map, dir + "/map.yaml");
  return dir;
}

// Writes 'text' as world.yaml next to a room map and returns its path.
std::string WriteWorld(const std::string& text) {
  const std::string dir = WriteRoomMap(ScratchDir());
  const std::string path = dir + "/world.yaml";
  std::ofstream(path) << text;
  return path;
}

// kBaseWorld with line 'line' (1-based) replaced by 'replacement' (which may
// hold several lines, or be empty to delete the line).
std::string ReplaceLine(int line, const std::string& replacement) {
  std::istringstream in(kBaseWorld);
  std::string out, l;
  for (int i = 1; std::getline(in, l); ++i) {
    if (i == line) {
      if (!replacement.empty()) out += replacement + "\n";
    } else {
      out += l + "\n";
    }
  }
  return out;
}

::testing::AssertionResult FailsWith(const std::string& text, int line,
                                     const std::string& problem) {
  const std::string path = WriteWorld(text);
  return ThrowsInputError([&] { ReadWorldFile(path); },
                          {path + ":" + std::to_string(line) + ":", problem});
}

TEST(WorldFileTest, BaseWorldIsValid) {
  const World world = ReadWorldFile(WriteWorld(kBaseWorld));
  ASSERT_EQ(world.cameras.size(), 2u);
  // camera_defaults' hfov applies to cam01 ...
  EXPECT_NEAR(world.cameras[0].intrinsics.HorizontalFov(), 60.0 * M_PI / 180.0, 1e-12);
  EXPECT_EQ(world.cameras[0].intrinsics.width, 640);
  EXPECT_DOUBLE_EQ(world.cameras[0].intrinsics.cx, 319.5);
  // ... but not to cam02, whose own intrinsics imply 70 deg.
  EXPECT_DOUBLE_EQ(world.cameras[1].intrinsics.fx, 457.0);
  EXPECT_EQ(world.laser.beams, 181);
  EXPECT_DOUBLE_EQ(world.laser.max_range_m, LaserSpec().max_range_m);  // default
  // look_at puts the target point on the optical axis, image up toward +z.
  const Pose3& c = world.cameras[0].pose_map_camera;
  const Eigen::Vector3d axis = c.linear().col(2);
  EXPECT_TRUE(axis.isApprox((Eigen::Vector3d(5.0, 3.0, 1.0) - c.translation()).normalized()));
  EXPECT_LT(c.linear().col(1).z(), 0.0);
  // facing_deg 0: the printed face (-z) looks along robot +x.
  EXPECT_TRUE((-world.target.tags[0].pose_robot_tag.linear().col(2))
                  .isApprox(Eigen::Vector3d::UnitX(), 1e-12));
}

TEST(WorldFileTest, MissingKeyNamesFileAndLine) {
  EXPECT_TRUE(FailsWith(ReplaceLine(1, ""), 1, "missing key 'name'"));
  EXPECT_TRUE(FailsWith(ReplaceLine(19, ""), 18, "cameras[0]: missing key 'position'"));
  EXPECT_TRUE(FailsWith(ReplaceLine(4, ""), 4, "robot: missing key 'start'"));
  EXPECT_TRUE(FailsWith(ReplaceLine(13, "    - {id: 0, position: [0.1, 0, 0.6], facing_deg: 0}"),
                        13, "missing key 'size'"));
  EXPECT_TRUE(FailsWith(ReplaceLine(20, ""), 18, "exactly one of 'look_at' and 'rpy_deg'"));
}

TEST(WorldFileTest, UnknownKeyIsAnError) {
  EXPECT_TRUE(
      FailsWith(ReplaceLine(10, "  pixle_noise: 0.5"), 10, "detection: unknown key 'pixle_noise'"));
  EXPECT_TRUE(FailsWith(ReplaceLine(1, "name: test\nfloor: 2"), 2, "unknown key 'floor'"));
  EXPECT_TRUE(FailsWith(ReplaceLine(19, "    position: [9.7, 3.0, 2.5]\n    fov: 70"), 20,
                        "cameras[0]: unknown key 'fov'"));
  // A key given twice would otherwise silently use the first.
  EXPECT_TRUE(FailsWith(ReplaceLine(5, "  radius: 0.25\n  radius: 0.3"), 6, "given twice"));
}

TEST(WorldFileTest, WrongTypeIsAnError) {
  EXPECT_TRUE(FailsWith(ReplaceLine(5, "  radius: [1, 2]"), 5, "robot.radius: expected a number"));
  EXPECT_TRUE(FailsWith(ReplaceLine(7, "  beams: 180.5"), 7, "not an integer"));
  EXPECT_TRUE(FailsWith(ReplaceLine(5, "  radius: abc"), 5, "'abc' is not a number"));
  EXPECT_TRUE(FailsWith(ReplaceLine(5, "  radius: \"0.25\""), 5, "found the string"));
  EXPECT_TRUE(FailsWith(ReplaceLine(4, "  start: [1.0, 1.0]"), 4, "list of 3 numbers"));
  EXPECT_TRUE(
      FailsWith(ReplaceLine(1, "name: test\nodometry: 5"), 2, "odometry: expected a mapping"));
  EXPECT_TRUE(FailsWith(ReplaceLine(5, "  radius: -0.25"), 5, "must be > 0"));
  EXPECT_TRUE(
      FailsWith(ReplaceLine(11, "target:\n  family: tag99h1"), 12, "unknown AprilTag family"));
}

TEST(WorldFileTest, NanIsAnError) {
  EXPECT_TRUE(FailsWith(ReplaceLine(8, "  range_noise: .nan"), 8, "not a finite number"));
  EXPECT_TRUE(FailsWith(ReplaceLine(19, "    position: [nan, 3.0, 2.5]"), 19,
                        "cameras[0].position[0]: 'nan' is not a finite number"));
  EXPECT_TRUE(FailsWith(ReplaceLine(4, "  start: [1.0, .inf, 0]"), 4, "not a finite number"));
}

TEST(WorldFileTest, DuplicateIdsAreErrors) {
  EXPECT_TRUE(FailsWith(ReplaceLine(21, "  - id: cam01"), 21, "duplicate camera id 'cam01'"));
  EXPECT_TRUE(FailsWith(
      ReplaceLine(14, "    - {id: 0, size: 0.2, position: [-0.1, 0, 0.6], facing_deg: 180}"), 14,
      "duplicate tag id 0"));
}

TEST(WorldFileTest, StartPoseMustBeFreeAndCamerasInsideTheMap) {
  // x = 0.05 is the wall cell of the room; (5.05, 5.05) is the pillar.
  EXPECT_TRUE(FailsWith(ReplaceLine(4, "  start: [0.05, 3.0, 0]"), 4, "not in free space"));
  EXPECT_TRUE(FailsWith(ReplaceLine(4, "  start: [5.05, 5.05, 0]"), 4, "not in free space"));
  EXPECT_TRUE(FailsWith(ReplaceLine(4, "  start: [15.0, 3.0, 0]"), 4, "outside the map"));
  EXPECT_TRUE(FailsWith(ReplaceLine(19, "    position: [12.0, 3.0, 2.5]"), 19,
                        "camera 'cam01' at (12, 3) is outside the map"));
}

TEST(WorldFileTest, IntrinsicsAndHfovMustAgree) {
  // fx 457 for 640 px is a 70 deg field of view.
  EXPECT_TRUE(FailsWith(ReplaceLine(24,
                                    "    intrinsics: [457.0, 457.0, 319.5, 239.5]\n"
                                    "    hfov_deg: 60"),
                        25, "disagrees with the intrinsics"));
  const World world = ReadWorldFile(WriteWorld(
      ReplaceLine(24, "    intrinsics: [457.0, 457.0, 319.5, 239.5]\n    hfov_deg: 70.2")));
  EXPECT_DOUBLE_EQ(world.cameras[1].intrinsics.fx, 457.0);
}

TEST(WorldFileTest, YamlSyntaxAndMissingFiles) {
  // yaml-cpp notices the unclosed bracket a few lines later; the error
  // still names the file and a line.
  const std::string broken =
      WriteWorld(ReplaceLine(13, "    - {id: 0, size: 0.2, position: [0.1, 0, 0.6"));
  try {
    ReadWorldFile(broken);
    ADD_FAILURE() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), broken);
    EXPECT_GE(e.line(), 13);
    EXPECT_NE(e.problem().find("YAML"), std::string::npos) << e.what();
  }
  const std::string missing = ScratchDir() + "/nope.yaml";
  EXPECT_TRUE(ThrowsInputError([&] { ReadWorldFile(missing); }, {missing, "cannot open"}));
  // A missing map names the world file's 'map' line and the map file.
  const std::string path = WriteWorld(ReplaceLine(2, "map: elsewhere/map.yaml"));
  EXPECT_TRUE(ThrowsInputError([&] { ReadWorldFile(path); },
                               {path + ":2:", "cannot load the map", "elsewhere/map.yaml"}));
}

TEST(WorldFileTest, LookAtMustNotBeVertical) {
  EXPECT_TRUE(FailsWith(ReplaceLine(20, "    look_at: [9.7, 3.0, 0.0]"), 20, "straight"));
  const World world = ReadWorldFile(WriteWorld(ReplaceLine(20, "    rpy_deg: [-90, 0, -90]")));
  // rpy (-90, 0, -90) is the OpenCV frame looking along map +x, level.
  EXPECT_TRUE(
      world.cameras[0].pose_map_camera.linear().col(2).isApprox(Eigen::Vector3d::UnitX(), 1e-12));
}

}  // namespace
}  // namespace sightline::io
