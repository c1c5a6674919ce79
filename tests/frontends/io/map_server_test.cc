#include "frontends/io/map_server.h"

#include <gtest/gtest.h>

#include <array>
#include <filesystem>
#include <fstream>

#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

using ::sightline::testing::DataPath;
using ::sightline::testing::ScratchDir;
using ::sightline::testing::ThrowsInputError;
using ::sightline::testing::WriteScratchFile;

struct CellCounts {
  size_t free = 0, unknown = 0, occupied = 0, other = 0;
};

CellCounts Count(const OccupancyMap& map) {
  CellCounts n;
  for (int8_t v : map.cells()) {
    if (v == 0) {
      ++n.free;
    } else if (v == OccupancyMap::kUnknown) {
      ++n.unknown;
    } else if (v == 100) {
      ++n.occupied;
    } else {
      ++n.other;
    }
  }
  return n;
}

std::array<size_t, 256> Histogram(const GrayImage& image) {
  std::array<size_t, 256> h{};
  for (uint8_t v : image.pixels) ++h[v];
  return h;
}

const char kYaml[] =
    "image: map.pgm\n"
    "resolution: 0.5\n"
    "origin: [1.0, -2.0, 0.0]\n"
    "negate: 0\n"
    "occupied_thresh: 0.65\n"
    "free_thresh: 0.196\n";

// 3 x 2 image, top row first: 254 0 205 / 255 100 128.
const char kPgm2[] = "P2\n# a comment\n3 2\n# another\n255\n254 0 205\n255 100 128\n";

// ---------------------------------------------------------------- round trip

TEST(MapServerTest, RoundTripKeepsGeometryAndClasses) {
  GridGeometry g;
  g.resolution_m = 0.05;
  g.origin_m = Eigen::Vector2d(-3.25, 1.0 / 3.0);
  g.width = 7;
  g.height = 4;
  OccupancyMap map(g, OccupancyMap::kUnknown);
  map.set({0, 0}, 0);
  map.set({1, 0}, 100);
  map.set({6, 3}, 0);
  map.set({5, 3}, 100);
  map.set({2, 1}, 10);  // below free_thresh 0.196: free
  map.set({3, 1}, 80);  // above occupied_thresh 0.65: occupied
  map.set({4, 1}, 50);  // between: unknown
  const std::string yaml = ScratchDir() + "/out.yaml";
  WriteMapServer(map, yaml);

  const LoadedMap r = ReadMapServer(yaml);
  EXPECT_EQ(r.metadata.image, "out.pgm");
  EXPECT_EQ(r.image_path, (std::filesystem::path(yaml).parent_path() / "out.pgm").string());
  EXPECT_EQ(r.metadata.resolution_m, 0.05);
  EXPECT_EQ(r.metadata.origin_x_m, -3.25);
  EXPECT_EQ(r.metadata.origin_y_m, 1.0 / 3.0);
  EXPECT_EQ(r.metadata.occupied_thresh, 0.65);
  EXPECT_EQ(r.metadata.free_thresh, 0.196);
  EXPECT_EQ(r.metadata.mode, MapMetadata::Mode::kTrinary);
  EXPECT_FALSE(r.metadata.negate);
  ASSERT_EQ(r.map.width(), 7);
  ASSERT_EQ(r.map.height(), 4);
  EXPECT_EQ(r.map.geometry().origin_m, g.origin_m);
  for (int y = 0; y < 4; ++y) {
    for (int x = 0; x < 7; ++x) {
      const int8_t v = map.at({x, y});
      const int8_t expected = v < 0 ? -1 : v / 100.0 > 0.65 ? 100 : v / 100.0 < 0.196 ? 0 : -1;
      EXPECT_EQ(r.map.at({x, y}), expected) << x << "," << y;
    }
  }
  // Map row 0 is the bottom, image row 0 the top.
  const GrayImage image = ReadPgm(r.image_path);
  EXPECT_EQ(image.pixels[3 * 7 + 0], 254);  // map (0, 0): bottom-left
  EXPECT_EQ(image.pixels[3 * 7 + 1], 0);    // map (1, 0)
  EXPECT_EQ(image.pixels[0 * 7 + 6], 254);  // map (6, 3): top-right
  EXPECT_EQ(image.pixels[0 * 7 + 0], 205);
}

TEST(MapServerTest, WriterRefusesThresholdsThatLoseUnknown) {
  GridGeometry g;
  g.width = g.height = 2;
  const OccupancyMap map(g, OccupancyMap::kUnknown);
  const std::string yaml = ScratchDir() + "/t.yaml";
  // nav2's default 0.25 would read pixel 205 (p = 0.196) back as free.
  EXPECT_TRUE(ThrowsInputError([&] { WriteMapServer(map, yaml, 0.65, 0.25); },
                               {"t.yaml", "free_thresh <= 50/255"}));
  EXPECT_TRUE(ThrowsInputError([&] { WriteMapServer(map, yaml, 0.2, 0.3); },
                               {"t.yaml", "free_thresh < occupied_thresh"}));
  EXPECT_TRUE(
      ThrowsInputError([&] { WriteMapServer(OccupancyMap(), yaml); }, {"t.yaml", "empty map"}));
  EXPECT_FALSE(std::filesystem::exists(yaml));
}

TEST(MapServerTest, PgmRoundTripP5AndGzip) {
  GrayImage image;
  image.width = 3;
  image.height = 2;
  image.pixels = {0, 1, 2, 253, 254, 255};
  for (const char* name : {"/a.pgm", "/a.pgm.gz"}) {
    const std::string path = ScratchDir() + name;
    WritePgm(image, path);
    const GrayImage r = ReadPgm(path);
    EXPECT_EQ(r.width, 3);
    EXPECT_EQ(r.height, 2);
    EXPECT_EQ(r.pixels, image.pixels);
  }
}

TEST(MapServerTest, ReadsP2WithComments) {
  const GrayImage image = ReadPgm(WriteScratchFile("a.pgm", kPgm2));
  EXPECT_EQ(image.width, 3);
  EXPECT_EQ(image.height, 2);
  EXPECT_EQ(image.pixels, (std::vector<uint8_t>{254, 0, 205, 255, 100, 128}));
}

TEST(MapServerTest, ReadsP5WithCommentInHeader) {
  const std::string data =
      std::string("P5\n#Created with The GIMP\n2 2\n255\n") + std::string("\x00\xfe\xcd\x0a", 4);
  const GrayImage image = ReadPgm(WriteScratchFile("gimp.pgm", data));
  EXPECT_EQ(image.pixels, (std::vector<uint8_t>{0, 254, 205, 10}));
}

// ---------------------------------------------------------------- modes

LoadedMap LoadWith(const std::string& extra_yaml, const std::string& pgm = kPgm2) {
  WriteScratchFile("map.pgm", pgm);
  return ReadMapServer(WriteScratchFile("map.yaml", std::string(kYaml) + extra_yaml));
}

// Cells of the 3 x 2 test image, image rows flipped: map row 0 = image row 1.
std::vector<int8_t> Cells(const LoadedMap& m) { return m.map.cells(); }

TEST(MapServerTest, TrinaryIsTheDefault) {
  const LoadedMap m = LoadWith("");
  EXPECT_EQ(m.metadata.mode, MapMetadata::Mode::kTrinary);
  EXPECT_EQ(m.map.resolution_m(), 0.5);
  EXPECT_EQ(m.map.geometry().origin_m, Eigen::Vector2d(1.0, -2.0));
  // Bottom row (image row 1): 255 free, 100 (p 0.61) unknown, 128 (p 0.498) unknown.
  // Top row (image row 0): 254 free, 0 occupied, 205 (p 0.196 >= 0.196) unknown.
  EXPECT_EQ(Cells(m), (std::vector<int8_t>{0, -1, -1, 0, 100, -1}));
}

TEST(MapServerTest, ScaleKeepsValuesBetweenThresholds) {
  const LoadedMap m = LoadWith("mode: scale\n");
  // 100: p = 155/255 = 0.6078 -> rint(100 (0.6078 - 0.196) / (0.65 - 0.196)) = 91.
  // 128: p = 0.4980 -> 67; 205: p = 0.19608 -> 0.
  EXPECT_EQ(Cells(m), (std::vector<int8_t>{0, 91, 67, 0, 100, 0}));
}

TEST(MapServerTest, RawUsesPixelValues) {
  const LoadedMap m = LoadWith("mode: raw\n");
  // Values above 100 have no OccupancyGrid meaning: unknown.
  EXPECT_EQ(Cells(m), (std::vector<int8_t>{-1, 100, -1, -1, 0, -1}));
}

TEST(MapServerTest, NegateSwapsBlackAndWhite) {
  WriteScratchFile("map.pgm", kPgm2);
  std::string yaml = kYaml;
  yaml.replace(yaml.find("negate: 0"), 9, "negate: 1");
  const LoadedMap m = ReadMapServer(WriteScratchFile("map.yaml", yaml));
  EXPECT_TRUE(m.metadata.negate);
  // p = v / 255: 255 and 254 occupied, 0 free, 205 (0.80) occupied, 100 (0.39) unknown.
  EXPECT_EQ(Cells(m), (std::vector<int8_t>{100, -1, -1, 100, 0, 100}));
}

TEST(MapServerTest, ImagePathResolvesRelativeToYaml) {
  const std::string dir = ScratchDir();
  std::filesystem::create_directories(dir + "/img");
  std::ofstream(dir + "/img/m.pgm") << kPgm2;
  std::string yaml = kYaml;
  yaml.replace(yaml.find("map.pgm"), 7, "img/m.pgm");
  std::ofstream(dir + "/m.yaml") << yaml;
  const LoadedMap m = ReadMapServer(dir + "/m.yaml");
  EXPECT_EQ(m.image_path, dir + "/img/m.pgm");
  EXPECT_EQ(m.map.width(), 3);
}

// ---------------------------------------------------------------- malformed YAML

struct BadYaml {
  const char* name;
  std::string yaml;
  std::vector<std::string> fragments;  // besides "map.yaml"
};

void PrintTo(const BadYaml& c, std::ostream* os) { *os << c.name; }

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

class MapServerBadYamlTest : public ::testing::TestWithParam<BadYaml> {};

TEST_P(MapServerBadYamlTest, NamesFileLineAndProblem) {
  WriteScratchFile("map.pgm", kPgm2);
  const std::string path = WriteScratchFile("map.yaml", GetParam().yaml);
  std::vector<std::string> fragments = GetParam().fragments;
  fragments.push_back("map.yaml");
  EXPECT_TRUE(ThrowsInputError([&] { ReadMapServer(path); }, fragments));
}

const std::string kY = kYaml;

INSTANTIATE_TEST_SUITE_P(
    Cases, MapServerBadYamlTest,
    ::testing::Values(
        BadYaml{"empty", "", {"empty file"}},
        BadYaml{"comment_only", "# nothing\n", {"empty file"}},
        BadYaml{"not_a_mapping", "- 1\n- 2\n", {":1:", "expected a mapping"}},
        BadYaml{"syntax", "image: map.pgm\nresolution: [0.5\n", {"map.yaml:", "invalid YAML"}},
        BadYaml{"missing_image", Replace(kY, "image: map.pgm\n", ""), {"missing key 'image'"}},
        BadYaml{"missing_resolution",
                Replace(kY, "resolution: 0.5\n", ""),
                {"missing key 'resolution'"}},
        BadYaml{"missing_origin",
                Replace(kY, "origin: [1.0, -2.0, 0.0]\n", ""),
                {"missing key 'origin'"}},
        BadYaml{"missing_negate", Replace(kY, "negate: 0\n", ""), {"missing key 'negate'"}},
        BadYaml{
            "missing_free", Replace(kY, "free_thresh: 0.196\n", ""), {"missing key 'free_thresh'"}},
        BadYaml{"zero_resolution", Replace(kY, "0.5", "0"), {":2:", "'resolution' 0 must be > 0"}},
        BadYaml{"negative_resolution", Replace(kY, "0.5", "-0.05"), {":2:", "must be > 0"}},
        BadYaml{"nan_resolution", Replace(kY, "0.5", "nan"), {":2:", "not a finite number"}},
        BadYaml{
            "yaml_nan_resolution", Replace(kY, "0.5", ".nan"), {":2:", "'.nan' is not a number"}},
        BadYaml{"bad_resolution", Replace(kY, "0.5", "0.5m"), {":2:", "'0.5m' is not a number"}},
        BadYaml{"list_resolution", Replace(kY, "0.5", "[0.5]"), {":2:", "single value"}},
        BadYaml{"inf_origin",
                Replace(kY, "1.0, -2.0", "inf, -2.0"),
                {":3:", "origin x", "not a finite number"}},
        BadYaml{
            "short_origin", Replace(kY, "[1.0, -2.0, 0.0]", "[1.0, -2.0]"), {":3:", "[x, y, yaw]"}},
        BadYaml{
            "yaw", Replace(kY, "-2.0, 0.0", "-2.0, 1.57"), {":3:", "yaw 1.57 is not supported"}},
        BadYaml{
            "negate_2", Replace(kY, "negate: 0", "negate: 2"), {":4:", "'negate' must be 0 or 1"}},
        BadYaml{"occupied_above_1",
                Replace(kY, "0.65", "1.5"),
                {":5:", "'occupied_thresh' 1.5 is outside [0, 1]"}},
        BadYaml{"free_negative", Replace(kY, "0.196", "-0.1"), {":6:", "outside [0, 1]"}},
        BadYaml{"free_above_occupied",
                Replace(kY, "0.196", "0.7"),
                {":6:", "'free_thresh' 0.7 must be below 'occupied_thresh' 0.65"}},
        BadYaml{"bad_mode", kY + "mode: binary\n", {":7:", "trinary, scale or raw", "'binary'"}},
        BadYaml{"duplicate_key", kY + "resolution: 0.1\n", {":7:", "duplicate key 'resolution'"}},
        BadYaml{"null_resolution", Replace(kY, "0.5", ""), {":2:", "'resolution' has no value"}},
        BadYaml{"empty_image", Replace(kY, "map.pgm", "''"), {":1:", "'image' is empty"}},
        BadYaml{"missing_image_file",
                Replace(kY, "map.pgm", "nothere.pgm"),
                {":1:", "image 'nothere.pgm' not found"}}),
    [](const ::testing::TestParamInfo<BadYaml>& p) { return std::string(p.param.name); });

// ---------------------------------------------------------------- malformed PGM

struct BadPgm {
  const char* name;
  std::string data;
  std::vector<std::string> fragments;  // besides "bad.pgm"
};

void PrintTo(const BadPgm& c, std::ostream* os) { *os << c.name; }

class MapServerBadPgmTest : public ::testing::TestWithParam<BadPgm> {};

TEST_P(MapServerBadPgmTest, NamesFileAndProblem) {
  const std::string path = WriteScratchFile("bad.pgm", GetParam().data);
  std::vector<std::string> fragments = GetParam().fragments;
  fragments.push_back("bad.pgm");
  EXPECT_TRUE(ThrowsInputError([&] { ReadPgm(path); }, fragments));
}

INSTANTIATE_TEST_SUITE_P(
    Cases, MapServerBadPgmTest,
    ::testing::Values(
        BadPgm{"empty", "", {"empty file"}},
        BadPgm{"png", "\x89PNG\r\n", {":1:", "not a PGM image", "P5", "P2"}},
        BadPgm{"ppm", "P6\n1 1\n255\nabc", {":1:", "not a PGM image"}},
        BadPgm{"maxval_16bit",
               "P5\n1 1\n65535\n\x01\x02",
               {":3:", "maxval 65535 is not supported", "maxval 255"}},
        BadPgm{"maxval_15", "P2\n1 1\n15\n3\n", {":3:", "maxval 15 is not supported"}},
        BadPgm{"header_truncated", "P5\n12", {"header ends before the height", "truncated"}},
        BadPgm{"bad_width", "P5\nwide 2\n255\n", {":2:", "width 'wide'"}},
        BadPgm{"negative_width", "P5\n-3 2\n255\n", {":2:", "width '-3'"}},
        BadPgm{"zero_size", "P5\n0 0\n255\n", {":3:", "empty image (0 x 0"}},
        BadPgm{"too_large", "P5\n2000000000 2000000000\n255\n", {"too large"}},
        BadPgm{"truncated_p5",
               std::string("P5\n3 2\n255\n") + "abcd",
               {"truncated pixel data", "needs 6 bytes", "has 4"}},
        BadPgm{"trailing_p5",
               std::string("P5\n1 1\n255\n") + "abcd",
               {"3 bytes after the pixel data"}},
        BadPgm{"truncated_p2", "P2\n3 2\n255\n1 2 3\n4 5\n", {"truncated pixel data", "5 of 6"}},
        BadPgm{"p2_out_of_range", "P2\n2 1\n255\n1 256\n", {":4:", "pixel 1", "'256'", "[0, 255]"}},
        BadPgm{"p2_not_number", "P2\n2 1\n255\n1\nx\n", {":5:", "pixel 1", "'x'"}},
        BadPgm{"p2_extra", "P2\n1 1\n255\n1 2\n", {":4:", "more pixel values"}}),
    [](const ::testing::TestParamInfo<BadPgm>& p) { return std::string(p.param.name); });

TEST(MapServerTest, ReadMapServerNamesTheTruncatedImage) {
  WriteScratchFile("map.pgm", std::string("P5\n3 2\n255\n") + "ab");
  const std::string yaml = WriteScratchFile("map.yaml", kYaml);
  EXPECT_TRUE(ThrowsInputError([&] { ReadMapServer(yaml); }, {"map.pgm", "truncated pixel data"}));
}

// ---------------------------------------------------------------- real data

TEST(MapServerTest, HospitalMap) {
  const LoadedMap m = ReadMapServer(DataPath("maps/hospital/hospital.yaml"));
  EXPECT_EQ(m.map.width(), 531);
  EXPECT_EQ(m.map.height(), 1164);
  EXPECT_EQ(m.map.resolution_m(), 0.05);
  EXPECT_EQ(m.map.geometry().origin_m, Eigen::Vector2d(-13.4, -35.7));
  EXPECT_EQ(m.metadata.free_thresh, 0.25);

  // The image's pixel classes (data/maps/SOURCES.md).
  const std::array<size_t, 256> h = Histogram(ReadPgm(m.image_path));
  EXPECT_EQ(h[254], 472084u);
  EXPECT_EQ(h[205], 119064u);
  EXPECT_EQ(h[0], 26936u);

  // map_server semantics with the shipped free_thresh 0.25: pixel 205 has
  // p = 50/255 = 0.196 < 0.25, so it loads as FREE, not unknown
  // (slam_toolbox issue #587). See data/maps/SOURCES.md.
  const CellCounts n = Count(m.map);
  EXPECT_EQ(n.free, 472084u + 119064u);
  EXPECT_EQ(n.unknown, 0u);
  EXPECT_EQ(n.occupied, 26936u);
  EXPECT_EQ(n.other, 0u);

  // With ROS 1 map_saver's free_thresh 0.196 the three classes survive.
  std::ifstream in(DataPath("maps/hospital/hospital.yaml"));
  std::string yaml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  yaml = Replace(yaml, "free_thresh: 0.25", "free_thresh: 0.196");
  yaml = Replace(yaml, "image: hospital.pgm",
                 "image: " + std::filesystem::absolute(m.image_path).string());
  const LoadedMap m196 = ReadMapServer(WriteScratchFile("hospital196.yaml", yaml));
  const CellCounts n196 = Count(m196.map);
  EXPECT_EQ(n196.free, 472084u);
  EXPECT_EQ(n196.unknown, 119064u);
  EXPECT_EQ(n196.occupied, 26936u);

  // Image row 0 (the top) is map row height - 1.
  const GrayImage image = ReadPgm(m.image_path);
  for (int x : {0, 100, 265, 530}) {
    for (int r : {0, 300, 1163}) {
      const uint8_t v = image.pixels[static_cast<size_t>(r) * 531 + x];
      const int8_t expected = v == 0 ? 100 : 0;
      EXPECT_EQ(m.map.at({x, 1163 - r}), expected) << x << "," << r;
    }
  }
}

TEST(MapServerTest, WillowGarageMap) {
  const LoadedMap m = ReadMapServer(DataPath("maps/willow_garage/willow-full.yaml"));
  EXPECT_EQ(m.map.width(), 540);
  EXPECT_EQ(m.map.height(), 587);
  EXPECT_EQ(m.map.resolution_m(), 0.1);
  EXPECT_EQ(m.metadata.free_thresh, 0.15);
  EXPECT_EQ(m.metadata.mode, MapMetadata::Mode::kTrinary);
  // Counted from the image with p = (255 - v) / 255: free p < 0.15 (v > 216.75),
  // occupied p > 0.65 (v < 89.25), the rest unknown:
  //   python3 -c "import sys; d=open('willow-full.pgm','rb').read()[-540*587:];
  //     print(sum(v>216.75 for v in d), sum(v<89.25 for v in d))"
  const CellCounts n = Count(m.map);
  EXPECT_EQ(n.free, 139331u);
  EXPECT_EQ(n.occupied, 8419u);
  EXPECT_EQ(n.unknown, 169230u);
  EXPECT_EQ(n.free + n.occupied + n.unknown, 540u * 587u);
  const std::array<size_t, 256> h = Histogram(ReadPgm(m.image_path));
  EXPECT_EQ(h[255], 135271u);
  EXPECT_EQ(h[206], 160380u);
  EXPECT_EQ(h[0], 4854u);
  EXPECT_EQ(h[128], 1647u);
}

}  // namespace
}  // namespace sightline::io
