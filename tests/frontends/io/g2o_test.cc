#include "frontends/io/g2o.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "frontends/io/text_io.h"
#include "tests/support/test_support.h"

namespace sightline::io {
namespace {

using ::sightline::testing::DataPath;
using ::sightline::testing::Pose3Near;
using ::sightline::testing::ScratchDir;
using ::sightline::testing::ThrowsInputError;
using ::sightline::testing::WriteScratchFile;

// A valid EDGE_SE2 information tail (upper triangle of diag(10, 10, 20)).
constexpr char kInfo2[] = " 10 0 0 10 0 20";
// A valid EDGE_SE3:QUAT information tail (upper triangle of the identity).
constexpr char kInfo3[] = " 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 0 0 1 0 1";

G2oGraph SampleGraph2d() {
  G2oGraph g;
  g.dimension = 2;
  g.vertices2[0] = Pose2(0.0, 0.0, 0.0);
  g.vertices2[1] = Pose2(1.0 / 3.0, -2.5e-7, 3.0);
  g.vertices2[7] = Pose2(-1234.5678901234, 1e10, -M_PI);
  G2oEdge2 e;
  e.from = 0;
  e.to = 1;
  e.measurement = Pose2(0.1, 0.2, 0.3);
  e.information << 44.721359549995796, 1.5, -0.25, 1.5, 30.0, 0.125, -0.25, 0.125, 1e12;
  g.edges2.push_back(e);
  e.from = 1;
  e.to = 7;
  e.measurement = Pose2(-0.7, 1.0 / 7.0, -2.9);
  e.information = Eigen::Matrix3d::Identity() * 0.1;
  g.edges2.push_back(e);
  g.fixed.insert(0);
  return g;
}

G2oGraph SampleGraph3d() {
  G2oGraph g;
  g.dimension = 3;
  g.vertices3[0] = Pose3::Identity();
  g.vertices3[1] =
      MakePose3(Eigen::Vector3d(1.0 / 3.0, 2.0, -3.5),
                Eigen::Quaterniond(Eigen::AngleAxisd(2.5, Eigen::Vector3d(1, 2, 3).normalized())));
  g.vertices3[2] = MakePose3(Eigen::Vector3d(-1e-9, 5.0, 1e6),
                             Eigen::Quaterniond(0.1, -0.7, 0.5, 0.3).normalized());
  G2oEdge3 e;
  e.from = 1;
  e.to = 2;
  e.measurement = g.vertices3[1].inverse() * g.vertices3[2];
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Random();
  e.information = a * a.transpose() + Eigen::Matrix<double, 6, 6>::Identity();
  g.edges3.push_back(e);
  return g;
}

std::string ReadAll(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// ---------------------------------------------------------------- round trip

TEST(G2oTest, RoundTrip2dIsExact) {
  const G2oGraph g = SampleGraph2d();
  const std::string path = ScratchDir() + "/graph.g2o";
  WriteG2o(g, path);
  const G2oGraph r = ReadG2o(path);
  ASSERT_EQ(r.dimension, 2);
  ASSERT_EQ(r.vertices2.size(), g.vertices2.size());
  for (const auto& [id, p] : g.vertices2) {
    ASSERT_EQ(r.vertices2.count(id), 1u) << id;
    EXPECT_EQ(r.vertices2.at(id).x, p.x);
    EXPECT_EQ(r.vertices2.at(id).y, p.y);
    EXPECT_EQ(r.vertices2.at(id).yaw, p.yaw);
  }
  ASSERT_EQ(r.edges2.size(), g.edges2.size());
  for (size_t i = 0; i < g.edges2.size(); ++i) {
    EXPECT_EQ(r.edges2[i].from, g.edges2[i].from);
    EXPECT_EQ(r.edges2[i].to, g.edges2[i].to);
    EXPECT_EQ(r.edges2[i].measurement.vector(), g.edges2[i].measurement.vector());
    EXPECT_EQ(r.edges2[i].information, g.edges2[i].information);
    EXPECT_GT(r.edges2[i].line, 0);
  }
  EXPECT_EQ(r.fixed, g.fixed);
  // Writing what was read gives the same bytes.
  const std::string again = ScratchDir() + "/again.g2o";
  WriteG2o(r, again);
  EXPECT_EQ(ReadAll(path), ReadAll(again));
}

TEST(G2oTest, RoundTrip3dGzip) {
  const G2oGraph g = SampleGraph3d();
  const std::string path = ScratchDir() + "/graph.g2o.gz";
  WriteG2o(g, path);
  const G2oGraph r = ReadG2o(path);
  ASSERT_EQ(r.dimension, 3);
  ASSERT_EQ(r.vertices3.size(), g.vertices3.size());
  for (const auto& [id, p] : g.vertices3) {
    ASSERT_EQ(r.vertices3.count(id), 1u) << id;
    // Translations are exact; the rotation goes through a quaternion, so
    // only rounding-level differences remain.
    EXPECT_EQ(r.vertices3.at(id).translation(), p.translation());
    EXPECT_TRUE(Pose3Near(p, r.vertices3.at(id), 0.0, 1e-14));
  }
  ASSERT_EQ(r.edges3.size(), 1u);
  EXPECT_TRUE(Pose3Near(g.edges3[0].measurement, r.edges3[0].measurement, 1e-9, 1e-14));
  EXPECT_EQ(r.edges3[0].information, g.edges3[0].information);
}

TEST(G2oTest, ReadsUpperTriangleIntoSymmetricMatrix) {
  const std::string path = WriteScratchFile(
      "tri.g2o", "VERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nEDGE_SE2 0 1 1 0 0  4 1 2 5 3 6\n");
  const G2oGraph g = ReadG2o(path);
  Eigen::Matrix3d expected;
  expected << 4, 1, 2, 1, 5, 3, 2, 3, 6;
  ASSERT_EQ(g.edges2.size(), 1u);
  EXPECT_EQ(g.edges2[0].information, expected);
  EXPECT_EQ(g.edges2[0].line, 3);
}

TEST(G2oTest, NormalisesYawAndQuaternion) {
  const std::string p2 = WriteScratchFile("yaw.g2o", "VERTEX_SE2 0 1 2 7\n");
  EXPECT_NEAR(ReadG2o(p2).vertices2.at(0).yaw, 7.0 - 2.0 * M_PI, 1e-12);
  // Printed with 4 decimals (norm 0.99998): accepted and normalised.
  const std::string p3 = WriteScratchFile("q.g2o", "VERTEX_SE3:QUAT 0 1 2 3 0 0 0.7071 0.7071\n");
  const Pose3 v = ReadG2o(p3).vertices3.at(0);
  EXPECT_NEAR((v.linear().transpose() * v.linear() - Eigen::Matrix3d::Identity()).norm(), 0.0,
              1e-15);
  EXPECT_TRUE(Pose3Near(
      MakePose3(Eigen::Vector3d(1, 2, 3),
                Eigen::Quaterniond(Eigen::AngleAxisd(M_PI / 2, Eigen::Vector3d::UnitZ()))),
      v, 0.0, 1e-4));
}

TEST(G2oTest, CountsAndSkipsUnknownRecords) {
  const std::string content =
      "# a comment\n"
      "PARAMS_SE2OFFSET 0 0 0 0\n"
      "VERTEX_SE2 0 0 0 0\n"
      "VERTEX_XY 5 1 2\n"
      "VERTEX_XY 6 1 2\n"
      "\n"
      "VERTEX_SE2 1 1 0 0\r\n"
      "EDGE_SE2 0 1 1 0 0 10 0 0 10 0 20\n"
      "EDGE_SE2_XY 0 5 1 2 1 0 1\n";
  const std::string path = WriteScratchFile("mixed.g2o", content);
  G2oReadReport report;
  const G2oGraph g = ReadG2o(path, {}, &report);
  EXPECT_EQ(g.num_vertices(), 2u);
  EXPECT_EQ(g.num_edges(), 1u);
  EXPECT_EQ(report.created_vertices, 0);
  EXPECT_EQ(report.skipped_types.at("PARAMS_SE2OFFSET"), 1);
  EXPECT_EQ(report.skipped_types.at("VERTEX_XY"), 2);
  EXPECT_EQ(report.skipped_types.at("EDGE_SE2_XY"), 1);
}

TEST(G2oTest, EdgeOnlyFileCreatesVerticesAtIdentity) {
  const std::string path =
      WriteScratchFile("edges.g2o", "EDGE_SE2 3 4 1 0 0" + std::string(kInfo2) +
                                        "\nEDGE_SE2 4 9 1 0 0" + std::string(kInfo2) + "\n");
  G2oReadReport report;
  const G2oGraph g = ReadG2o(path, {}, &report);
  EXPECT_EQ(report.created_vertices, 3);
  ASSERT_EQ(g.vertices2.size(), 3u);
  EXPECT_EQ(g.vertices2.at(9).vector(), Eigen::Vector3d::Zero());
  EXPECT_TRUE(ThrowsInputError([&] { ReadG2o(path, {/*allow_missing_vertices=*/false}); },
                               {"edges.g2o:1:", "EDGE_SE2 3->4", "vertex 3", "no VERTEX_SE2"}));
}

TEST(G2oTest, EdgesMayPrecedeVerticesAndFix) {
  const std::string path =
      WriteScratchFile("order.g2o", "FIX 1\nEDGE_SE2 0 1 1 0 0" + std::string(kInfo2) +
                                        "\nVERTEX_SE2 0 0 0 0\nVERTEX_SE2 1 1 0 0\nFIX 0 1\n");
  G2oReadReport report;
  const G2oGraph g = ReadG2o(path, {false}, &report);
  EXPECT_EQ(report.created_vertices, 0);
  EXPECT_EQ(g.fixed, (std::set<int>{0, 1}));
}

// ---------------------------------------------------------------- malformed

struct BadCase {
  const char* name;
  std::string content;
  std::vector<std::string> fragments;  // besides the file name
};

// gtest prints parameters in test listings; without these it dumps bytes.
void PrintTo(const BadCase& c, std::ostream* os) { *os << c.name; }

class G2oMalformedTest : public ::testing::TestWithParam<BadCase> {};

TEST_P(G2oMalformedTest, NamesFileLineAndProblem) {
  const BadCase& c = GetParam();
  const std::string file = std::string(c.name) + ".g2o";
  const std::string path = WriteScratchFile(file, c.content);
  std::vector<std::string> fragments = c.fragments;
  fragments.push_back(file);
  EXPECT_TRUE(ThrowsInputError([&] { ReadG2o(path); }, fragments));
}

const std::string kV0 = "VERTEX_SE2 0 0 0 0\n";
const std::string kV1 = "VERTEX_SE2 1 1 0 0\n";
const std::string kQ0 = "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 1\n";
const std::string kQ1 = "VERTEX_SE3:QUAT 1 1 0 0 0 0 0 1\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, G2oMalformedTest,
    ::testing::Values(
        BadCase{"empty", "", {"empty file"}},
        BadCase{"blank", "\n  \n# only a comment\n", {"empty file"}},
        BadCase{"only_unknown",
                "VERTEX_XY 1 2 3\nVERTEX_XY 2 2 3\n",
                {"no VERTEX_SE2", "VERTEX_XY x2"}},
        BadCase{
            "truncated_vertex", "VERTEX_SE2 0 1 2", {":1:", "VERTEX_SE2", "theta", "truncated"}},
        BadCase{"truncated_edge",
                kV0 + kV1 + "EDGE_SE2 0 1 1 0 0 10 0 0 10 0\n",
                {":3:", "EDGE_SE2", "I33", "truncated"}},
        BadCase{"extra_field",
                kV0 + "VERTEX_SE2 1 1 0 0 9\n",
                {":2:", "VERTEX_SE2", "expected 5 fields, found 6", "'9'"}},
        BadCase{"extra_field_3d",
                kQ0 + kQ1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1" + kInfo3 + " 1\n",
                {":3:", "EDGE_SE3:QUAT", "expected 31 fields, found 32"}},
        BadCase{"truncated_3d",
                kQ0 + "VERTEX_SE3:QUAT 1 1 0 0 0 0 0\n",
                {":2:", "VERTEX_SE3:QUAT", "qw", "truncated"}},
        BadCase{"nan", kV0 + "VERTEX_SE2 1 nan 0 0\n", {":2:", "field 3 (x)", "not a finite"}},
        BadCase{"inf_info",
                kV0 + kV1 + "EDGE_SE2 0 1 1 0 0 inf 0 0 10 0 20\n",
                {":3:", "I11", "'inf' is not a finite number"}},
        BadCase{"bad_number", kV0 + "VERTEX_SE2 1 1.0.0 0 0\n", {":2:", "'1.0.0' is not a number"}},
        BadCase{"bad_id", "VERTEX_SE2 x1 0 0 0\n", {":1:", "id", "'x1' is not an integer"}},
        BadCase{"fractional_id", "VERTEX_SE2 1.5 0 0 0\n", {":1:", "'1.5' is not an integer"}},
        BadCase{"huge_id", "VERTEX_SE2 99999999999 0 0 0\n", {":1:", "outside"}},
        BadCase{"duplicate_vertex",
                kV0 + kV1 + "VERTEX_SE2 0 5 5 0\n",
                {":3:", "duplicate vertex id 0", "line 1"}},
        BadCase{"self_loop",
                kV0 + "EDGE_SE2 0 0 1 0 0" + std::string(kInfo2) + "\n",
                {":2:", "EDGE_SE2 0->0", "self-loop"}},
        BadCase{
            "fix_unknown", kV0 + kV1 + "FIX 0\nFIX 1 42\n", {":4:", "FIX", "unknown vertex id 42"}},
        BadCase{"fix_empty", kV0 + "FIX\n", {":2:", "FIX: no vertex id"}},
        BadCase{"mixed_2d_3d",
                kV0 + kQ1,
                {":2:", "VERTEX_SE3:QUAT", "3D record in a 2D graph", "line 1", "mixed"}},
        BadCase{"mixed_3d_2d",
                kQ0 + kQ1 + "EDGE_SE2 0 1 1 0 0" + std::string(kInfo2) + "\n",
                {":3:", "EDGE_SE2", "2D record in a 3D graph"}},
        BadCase{"not_pd_2d",
                kV0 + kV1 + "EDGE_SE2 0 1 1 0 0 1 2 0 1 0 1\n",
                {":3:", "EDGE_SE2 0->1", "not positive definite", "-1"}},
        BadCase{"zero_info",
                kV0 + kV1 + "EDGE_SE2 0 1 1 0 0 0 0 0 0 0 0\n",
                {":3:", "not positive definite"}},
        BadCase{"not_pd_3d",
                kQ0 + kQ1 +
                    "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 1 1 0 0 0 0 0 1 0 0 0 0 1 0 0 0 1 "
                    "0 0 -1 0 1\n",
                {":3:", "EDGE_SE3:QUAT 0->1", "not positive definite"}},
        BadCase{"quaternion_norm",
                "VERTEX_SE3:QUAT 0 0 0 0 0 0 0 0.5\n",
                {":1:", "VERTEX_SE3:QUAT 0", "norm 0.5", "expected 1"}},
        BadCase{"quaternion_zero",
                kQ0 + kQ1 + "EDGE_SE3:QUAT 0 1 1 0 0 0 0 0 0" + kInfo3 + "\n",
                {":3:", "EDGE_SE3:QUAT 0->1", "norm 0"}},
        BadCase{"quaternion_rpy",
                "VERTEX_SE3:QUAT 0 0 0 0 0.1 0.2 1.5 1\n",
                {":1:", "quaternion", "expected 1"}}),
    [](const ::testing::TestParamInfo<BadCase>& p) { return std::string(p.param.name); });

TEST(G2oTest, MissingFileIsInputError) {
  EXPECT_TRUE(ThrowsInputError([] { ReadG2o(ScratchDir() + "/missing.g2o"); },
                               {"missing.g2o", "cannot open"}));
}

TEST(G2oTest, WriterRefusesWhatTheReaderWouldReject) {
  const std::string dir = ScratchDir();
  EXPECT_TRUE(ThrowsInputError([&] { WriteG2o(G2oGraph(), dir + "/empty.g2o"); },
                               {"empty.g2o", "dimension 0"}));
  G2oGraph g = SampleGraph2d();
  g.edges2[0].information(0, 1) = 7.0;
  EXPECT_TRUE(ThrowsInputError([&] { WriteG2o(g, dir + "/asym.g2o"); },
                               {"asym.g2o", "EDGE_SE2 0->1", "not symmetric"}));
  g = SampleGraph2d();
  g.vertices2[1].x = NAN;
  EXPECT_TRUE(ThrowsInputError([&] { WriteG2o(g, dir + "/nan.g2o"); },
                               {"nan.g2o", "VERTEX_SE2 1", "non-finite"}));
  // Nothing is left behind by a failed write.
  EXPECT_FALSE(std::ifstream(dir + "/nan.g2o").good());
  EXPECT_FALSE(std::ifstream(dir + "/nan.g2o.tmp").good());
}

// ---------------------------------------------------------------- real data

struct ShippedFile {
  const char* file;
  int dimension;
  size_t vertex_lines;  // zcat F | grep -c '^VERTEX'
  size_t edges;         // zcat F | grep -c '^EDGE'
  size_t poses;         // distinct ids: zcat F | awk '$1 ~ /^(VERTEX|EDGE)/ {print $2}
                        //   $1 ~ /^EDGE/ {print $3}' | sort -u | wc -l
};

void PrintTo(const ShippedFile& f, std::ostream* os) { *os << f.file; }

class G2oShippedDataTest : public ::testing::TestWithParam<ShippedFile> {};

TEST_P(G2oShippedDataTest, ReadsWithTheCountsOfTheOriginal) {
  const ShippedFile& f = GetParam();
  G2oReadReport report;
  const G2oGraph g = ReadG2o(DataPath(std::string("posegraph/") + f.file), {}, &report);
  EXPECT_EQ(g.dimension, f.dimension);
  EXPECT_EQ(g.num_vertices(), f.poses);
  EXPECT_EQ(g.num_edges(), f.edges);
  EXPECT_EQ(static_cast<size_t>(report.created_vertices), f.poses - f.vertex_lines);
  EXPECT_TRUE(report.skipped_types.empty());
  EXPECT_TRUE(g.fixed.empty());
}

// Counts from the originals in /work/shared/data/posegraph (they match
// data/posegraph/SOURCES.md and SE-Sync's pose counts: CSAIL 1045,
// manhattan 3500).
INSTANTIATE_TEST_SUITE_P(
    Files, G2oShippedDataTest,
    ::testing::Values(ShippedFile{"input_INTEL_g2o.g2o.gz", 2, 1228, 1483, 1228},
                      ShippedFile{"input_M3500_g2o.g2o.gz", 2, 3500, 5453, 3500},
                      ShippedFile{"input_MITb_g2o.g2o.gz", 2, 808, 827, 808},
                      ShippedFile{"sesync_CSAIL.g2o.gz", 2, 0, 1172, 1045},
                      ShippedFile{"sesync_intel.g2o.gz", 2, 1728, 2512, 1728},
                      ShippedFile{"sesync_manhattan.g2o.gz", 2, 0, 5453, 3500},
                      ShippedFile{"sphere2500.g2o.gz", 3, 2500, 4949, 2500},
                      ShippedFile{"smallGrid3D.g2o.gz", 3, 125, 297, 125}),
    [](const ::testing::TestParamInfo<ShippedFile>& p) {
      std::string name = p.param.file;
      name = name.substr(0, name.find('.'));
      return name;
    });

TEST(G2oTest, ShippedSphereValuesAsPrinted) {
  // sphere2500.g2o line 2: VERTEX_SE3:QUAT 1 0.341895 -0.0416997 0.0330394
  //   -0.00189341 0.00395691 0.0899835 0.995934
  // line 2501: EDGE_SE3:QUAT 0 1 ... 10 0 0 0 0 0 10 0 0 0 0 10 0 0 0 400.021 0.00193512 2.06612
  //   399.993 0.496977 99.203
  const G2oGraph g = ReadG2o(DataPath("posegraph/sphere2500.g2o.gz"));
  const Pose3& v = g.vertices3.at(1);
  EXPECT_EQ(v.translation(), Eigen::Vector3d(0.341895, -0.0416997, 0.0330394));
  const Eigen::Quaterniond q(v.linear());
  EXPECT_NEAR(std::abs(q.w()), 0.995934, 1e-6);
  const Eigen::Matrix<double, 6, 6>& info = g.edges3[0].information;
  EXPECT_EQ(info(3, 3), 400.021);
  EXPECT_EQ(info(3, 5), 2.06612);
  EXPECT_EQ(info(5, 3), 2.06612);
  EXPECT_EQ(info(5, 5), 99.203);
  EXPECT_EQ(g.edges3[0].line, 2501);
}

}  // namespace
}  // namespace sightline::io
