// World files: see world_file.h for the format. The reader is deliberately
// strict: every key must be known (a typo such as 'pixle_noise' would
// otherwise silently fall back to a default and change an experiment), every
// number must be finite and in range, and every error names the world file
// and the line yaml-cpp recorded for the offending node (YAML::Mark).
#include "frontends/io/world_file.h"

#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "estimation/geometry/error.h"
#include "frontends/io/map_server.h"
#include "frontends/io/text_io.h"
#include "frontends/io/yaml_fields.h"

namespace sightline::io {

namespace {

constexpr double kDegToRad = M_PI / 180.0;
constexpr double kRadToDeg = 180.0 / M_PI;
// 'intrinsics' and 'hfov_deg' may both be given when they agree this well.
constexpr double kHfovToleranceDeg = 0.5;

// The families AprilTag 3 ships (apriltag/tag*.h); anything else is a typo.
const std::set<std::string>& KnownTagFamilies() {
  static const std::set<std::string> families = {
      "tag36h11",       "tag25h9",          "tag16h5",          "tagCircle21h7",
      "tagCircle49h12", "tagStandard41h12", "tagStandard52h13", "tagCustom48h12"};
  return families;
}

// The context every reading function needs: the file name for errors.
class Reader {
 public:
  explicit Reader(std::string path) : file_(std::move(path)) {}

  [[noreturn]] void Fail(const YAML::Node& at, const std::string& problem) const {
    file_.Fail(at, problem);
  }

  // A finite number. Quoted scalars are strings, not numbers.
  double Number(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar()) Fail(node, what + ": expected a number, found " + Describe(node));
    const std::string& s = node.Scalar();
    if (node.Tag() == "!") Fail(node, what + ": expected a number, found the string \"" + s + "\"");
    std::string lower = s;
    std::transform(lower.begin(), lower.end(), lower.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    // YAML 1.2 spells the special values .nan and .inf; from_chars spells
    // them nan and inf. Both are rejected: no world quantity may be infinite.
    if (lower == ".nan" || lower == ".inf" || lower == "-.inf" || lower == "+.inf") {
      Fail(node, what + ": '" + s + "' is not a finite number");
    }
    return file_.FiniteNumber(node, s, what);
  }
  double Positive(const YAML::Node& node, const std::string& what) const {
    const double v = Number(node, what);
    if (!(v > 0.0)) Fail(node, what + ": " + FormatDouble(v) + " must be > 0");
    return v;
  }
  double NonNegative(const YAML::Node& node, const std::string& what) const {
    const double v = Number(node, what);
    if (!(v >= 0.0)) Fail(node, what + ": " + FormatDouble(v) + " must be >= 0");
    return v;
  }
  double InRange(const YAML::Node& node, const std::string& what, double lo_exclusive,
                 double hi_inclusive) const {
    const double v = Number(node, what);
    if (!(v > lo_exclusive && v <= hi_inclusive)) {
      Fail(node, what + ": " + FormatDouble(v) + " must be in (" + FormatDouble(lo_exclusive) +
                     ", " + FormatDouble(hi_inclusive) + "]");
    }
    return v;
  }
  long long Integer(const YAML::Node& node, const std::string& what, long long lo,
                    long long hi) const {
    if (!node.IsScalar() || node.Tag() == "!") {
      Fail(node, what + ": expected an integer, found " + Describe(node));
    }
    return file_.IntegerIn(node, node.Scalar(), what, lo, hi);
  }
  std::string String(const YAML::Node& node, const std::string& what) const {
    if (!node.IsScalar() || node.Scalar().empty()) {
      Fail(node, what + ": expected a non-empty string, found " + Describe(node));
    }
    return node.Scalar();
  }
  // A sequence of exactly 'n' finite numbers.
  std::vector<double> Numbers(const YAML::Node& node, const std::string& what, size_t n) const {
    if (!node.IsSequence() || node.size() != n) {
      Fail(node, what + ": expected a list of " + std::to_string(n) + " numbers, found " +
                     Describe(node));
    }
    std::vector<double> out;
    for (size_t i = 0; i < n; ++i) {
      out.push_back(Number(node[i], what + "[" + std::to_string(i) + "]"));
    }
    return out;
  }
  Eigen::Vector3d Vector3(const YAML::Node& node, const std::string& what) const {
    const std::vector<double> v = Numbers(node, what, 3);
    return {v[0], v[1], v[2]};
  }

  static std::string Describe(const YAML::Node& node) {
    switch (node.Type()) {
      case YAML::NodeType::Null:
        return "nothing (null)";
      case YAML::NodeType::Scalar:
        return "'" + node.Scalar() + "'";
      case YAML::NodeType::Sequence:
        return "a list of " + std::to_string(node.size());
      case YAML::NodeType::Map:
        return "a mapping";
      case YAML::NodeType::Undefined:
        return "nothing";
    }
    return "?";
  }

 private:
  YamlFile file_;
};

// One YAML mapping whose keys are checked against the allowed set on
// construction: unknown and repeated keys are errors (yaml-cpp keeps both
// entries of a repeated key and operator[] silently returns the first).
class Section {
 public:
  Section(const Reader& reader, const YAML::Node& node, std::string name,
          const std::vector<std::string>& allowed)
      : reader_(reader), node_(node), name_(std::move(name)) {
    if (!node.IsMap()) {
      reader.Fail(node, name_ + ": expected a mapping of keys, found " + Reader::Describe(node));
    }
    std::set<std::string> seen;
    for (const auto& entry : node) {
      const YAML::Node key = entry.first;
      if (!key.IsScalar()) reader.Fail(key, name_ + ": keys must be plain words");
      const std::string& k = key.Scalar();
      if (std::find(allowed.begin(), allowed.end(), k) == allowed.end()) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        reader.Fail(key, name_ + ": unknown key '" + k + "' (expected one of: " + list + ")");
      }
      if (!seen.insert(k).second) reader.Fail(key, name_ + ": key '" + k + "' given twice");
    }
  }

  bool Has(const std::string& key) const { return static_cast<bool>(node_[key]); }
  YAML::Node Get(const std::string& key) const { return node_[key]; }
  YAML::Node Required(const std::string& key) const {
    const YAML::Node v = node_[key];
    if (!v) reader_.Fail(node_, name_ + ": missing key '" + key + "'");
    return v;
  }
  std::string What(const std::string& key) const { return name_ + "." + key; }
  const std::string& name() const { return name_; }

  double Positive(const std::string& key, double fallback) const {
    return Has(key) ? reader_.Positive(Get(key), What(key)) : fallback;
  }
  double NonNegative(const std::string& key, double fallback) const {
    return Has(key) ? reader_.NonNegative(Get(key), What(key)) : fallback;
  }

 private:
  const Reader& reader_;
  YAML::Node node_;
  std::string name_;
};

// Rotation of a vertical tag whose printed face looks along robot-frame
// heading 'facing_rad'. The face normal is -z of the tag frame and y points
// down, which is exactly the frame of a camera looking into the face
// (OpenCV and AprilTag frames agree when the tag is seen head-on).
Eigen::Matrix3d VerticalTagRotation(double facing_rad) {
  const Eigen::Vector3d facing(std::cos(facing_rad), std::sin(facing_rad), 0.0);
  return LookAt(Eigen::Vector3d::Zero(), -facing).linear();
}

// Inverse of VerticalTagRotation, when 'r' is one.
bool FacingOfVerticalTag(const Eigen::Matrix3d& r, double* facing_rad) {
  const double f = std::atan2(-r(1, 2), -r(0, 2));
  if (!r.isApprox(VerticalTagRotation(f), 1e-9)) return false;
  *facing_rad = f;
  return true;
}

void ReadRobot(const Reader& reader, const YAML::Node& node, World* world, YAML::Node* start_node) {
  const Section s(reader, node, "robot", {"start", "radius"});
  *start_node = s.Required("start");
  const std::vector<double> start = reader.Numbers(*start_node, s.What("start"), 3);
  world->start_pose_map_robot = Pose2(start[0], start[1], start[2] * kDegToRad);
  world->robot_radius_m = s.Positive("radius", world->robot_radius_m);
}

void ReadLaser(const Reader& reader, const YAML::Node& node, LaserSpec* laser) {
  const Section s(reader, node, "laser",
                  {"beams", "fov_deg", "max_range", "range_noise", "rate_hz", "pose_on_robot"});
  if (s.Has("beams")) {
    laser->beams = static_cast<int>(reader.Integer(s.Get("beams"), s.What("beams"), 1, 100000));
  }
  if (s.Has("fov_deg")) {
    laser->fov_rad = reader.InRange(s.Get("fov_deg"), s.What("fov_deg"), 0.0, 360.0) * kDegToRad;
  }
  laser->max_range_m = s.Positive("max_range", laser->max_range_m);
  laser->range_noise_stddev_m = s.NonNegative("range_noise", laser->range_noise_stddev_m);
  laser->rate_hz = s.Positive("rate_hz", laser->rate_hz);
  if (s.Has("pose_on_robot")) {
    const std::vector<double> p =
        reader.Numbers(s.Get("pose_on_robot"), s.What("pose_on_robot"), 3);
    laser->pose_robot_laser = Pose2(p[0], p[1], p[2] * kDegToRad);
  }
}

void ReadOdometry(const Reader& reader, const YAML::Node& node, OdometryNoise* noise) {
  const Section s(reader, node, "odometry", {"alphas"});
  if (!s.Has("alphas")) return;
  const YAML::Node alphas = s.Get("alphas");
  const std::vector<double> a = reader.Numbers(alphas, s.What("alphas"), 4);
  for (size_t i = 0; i < 4; ++i) {
    if (a[i] < 0.0) reader.Fail(alphas[i], s.What("alphas") + ": alphas must be >= 0");
    noise->alphas[i] = a[i];
  }
}

void ReadTarget(const Reader& reader, const YAML::Node& node, TargetModel* target) {
  const Section s(reader, node, "target", {"family", "tags"});
  if (s.Has("family")) {
    target->family = reader.String(s.Get("family"), s.What("family"));
    if (KnownTagFamilies().count(target->family) == 0) {
      reader.Fail(s.Get("family"),
                  s.What("family") + ": unknown AprilTag family '" + target->family + "'");
    }
  }
  const YAML::Node tags = s.Required("tags");
  if (!tags.IsSequence() || tags.size() == 0) {
    reader.Fail(tags,
                "target.tags: expected a non-empty list of tags, found " + Reader::Describe(tags));
  }
  target->tags.clear();
  for (size_t i = 0; i < tags.size(); ++i) {
    const Section t(reader, tags[i], "target.tags[" + std::to_string(i) + "]",
                    {"id", "size", "position", "facing_deg", "rpy_deg"});
    TargetTag tag;
    tag.id = static_cast<int>(reader.Integer(t.Required("id"), t.What("id"), 0, 1 << 20));
    if (target->FindTag(tag.id) != nullptr) {
      reader.Fail(t.Get("id"), t.What("id") + ": duplicate tag id " + std::to_string(tag.id));
    }
    tag.size_m = reader.Positive(t.Required("size"), t.What("size"));
    const Eigen::Vector3d position = reader.Vector3(t.Required("position"), t.What("position"));
    if (t.Has("facing_deg") == t.Has("rpy_deg")) {
      reader.Fail(tags[i], t.name() + ": give exactly one of 'facing_deg' and 'rpy_deg'");
    }
    Eigen::Matrix3d rotation;
    if (t.Has("facing_deg")) {
      rotation =
          VerticalTagRotation(reader.Number(t.Get("facing_deg"), t.What("facing_deg")) * kDegToRad);
    } else {
      const Eigen::Vector3d rpy = reader.Vector3(t.Get("rpy_deg"), t.What("rpy_deg")) * kDegToRad;
      rotation = RotationFromRpy(rpy.x(), rpy.y(), rpy.z());
    }
    tag.pose_robot_tag = Pose3::Identity();
    tag.pose_robot_tag.linear() = rotation;
    tag.pose_robot_tag.translation() = position;
    target->tags.push_back(tag);
  }
}

void ReadDetection(const Reader& reader, const YAML::Node& node, World* world) {
  const Section s(reader, node, "detection",
                  {"pixel_noise", "max_view_angle_deg", "rate_hz", "min_tag_px"});
  world->pixel_noise_stddev_px = s.NonNegative("pixel_noise", world->pixel_noise_stddev_px);
  if (s.Has("max_view_angle_deg")) {
    world->max_view_angle_rad =
        reader.InRange(s.Get("max_view_angle_deg"), s.What("max_view_angle_deg"), 0.0, 90.0) *
        kDegToRad;
  }
  world->camera_rate_hz = s.Positive("rate_hz", world->camera_rate_hz);
  world->min_tag_size_px = s.NonNegative("min_tag_px", world->min_tag_size_px);
}

// The keys shared by cameras and camera_defaults.
const std::vector<std::string>& IntrinsicKeys() {
  static const std::vector<std::string> keys = {"resolution", "hfov_deg", "intrinsics",
                                                "distortion", "max_range"};
  return keys;
}

// Looks a camera key up in the camera, then in camera_defaults. 'hfov_deg'
// and 'intrinsics' are one choice: when a camera gives either, neither
// default applies (a default hfov must not contradict a camera's own
// intrinsics).
std::optional<YAML::Node> CameraKey(const Section& camera, const Section* defaults,
                                    const std::string& key) {
  if (camera.Has(key)) return camera.Get(key);
  const bool lens_key = key == "hfov_deg" || key == "intrinsics";
  if (lens_key && (camera.Has("hfov_deg") || camera.Has("intrinsics"))) return std::nullopt;
  if (defaults != nullptr && defaults->Has(key)) return defaults->Get(key);
  return std::nullopt;
}

CameraSpec ReadCamera(const Reader& reader, const YAML::Node& node, size_t index,
                      const Section* defaults) {
  std::vector<std::string> keys = {"id", "position", "look_at", "rpy_deg"};
  keys.insert(keys.end(), IntrinsicKeys().begin(), IntrinsicKeys().end());
  const Section s(reader, node, "cameras[" + std::to_string(index) + "]", keys);
  CameraSpec camera;
  camera.id = reader.String(s.Required("id"), s.What("id"));
  if (camera.id.find_first_of(" \t\r\n#") != std::string::npos) {
    // Run logs write the id as one whitespace-separated field.
    reader.Fail(s.Get("id"), s.What("id") + ": '" + camera.id + "' must not contain blanks or '#'");
  }

  CameraIntrinsics& k = camera.intrinsics;
  k.width = 640;
  k.height = 480;
  if (const auto res_key = CameraKey(s, defaults, "resolution")) {
    const YAML::Node& res = *res_key;
    if (!res.IsSequence() || res.size() != 2) {
      reader.Fail(
          res, s.What("resolution") + ": expected [width, height], found " + Reader::Describe(res));
    }
    k.width = static_cast<int>(reader.Integer(res[0], s.What("resolution[0]"), 1, 100000));
    k.height = static_cast<int>(reader.Integer(res[1], s.What("resolution[1]"), 1, 100000));
  }
  const auto intrinsics = CameraKey(s, defaults, "intrinsics");
  const auto hfov = CameraKey(s, defaults, "hfov_deg");
  std::optional<double> hfov_deg;
  if (hfov) hfov_deg = reader.InRange(*hfov, s.What("hfov_deg"), 0.0, 179.0);
  if (intrinsics) {
    const std::vector<double> v = reader.Numbers(*intrinsics, s.What("intrinsics"), 4);
    if (!(v[0] > 0.0) || !(v[1] > 0.0)) {
      reader.Fail(*intrinsics, s.What("intrinsics") + ": fx and fy must be > 0");
    }
    k.fx = v[0];
    k.fy = v[1];
    k.cx = v[2];
    k.cy = v[3];
    if (hfov_deg) {
      const double implied_deg = k.HorizontalFov() * kRadToDeg;
      if (std::abs(implied_deg - *hfov_deg) > kHfovToleranceDeg) {
        reader.Fail(*hfov, s.What("hfov_deg") + ": " + FormatDouble(*hfov_deg) +
                               " deg disagrees with the intrinsics, whose fx gives " +
                               FormatFixed(implied_deg, 2) + " deg for a width of " +
                               std::to_string(k.width) + " px");
      }
    }
  } else {
    // An ideal pinhole with square pixels, principal point at the image
    // centre (pixel centres at integers, so the centre is (w-1)/2).
    const double fov_rad = (hfov_deg ? *hfov_deg : 70.0) * kDegToRad;
    k.fx = k.fy = 0.5 * k.width / std::tan(0.5 * fov_rad);
    k.cx = 0.5 * (k.width - 1);
    k.cy = 0.5 * (k.height - 1);
  }
  if (const auto d = CameraKey(s, defaults, "distortion")) {
    const std::vector<double> v = reader.Numbers(*d, s.What("distortion"), 5);
    std::copy(v.begin(), v.end(), k.distortion.begin());
  }
  if (const auto r = CameraKey(s, defaults, "max_range")) {
    camera.max_detection_range_m = reader.Positive(*r, s.What("max_range"));
  }

  const YAML::Node position_node = s.Required("position");
  const Eigen::Vector3d position = reader.Vector3(position_node, s.What("position"));
  if (s.Has("look_at") == s.Has("rpy_deg")) {
    reader.Fail(node, s.name() + ": give exactly one of 'look_at' and 'rpy_deg'");
  }
  if (s.Has("look_at")) {
    const Eigen::Vector3d target = reader.Vector3(s.Get("look_at"), s.What("look_at"));
    const Eigen::Vector3d d = target - position;
    // LookAt keeps image "up" toward world +z, undefined for a vertical view.
    if (d.norm() < 1e-6 || std::hypot(d.x(), d.y()) < 1e-6 * d.norm()) {
      reader.Fail(s.Get("look_at"), s.What("look_at") +
                                        ": must differ from the position and not be straight "
                                        "above or below it (use rpy_deg)");
    }
    camera.pose_map_camera = LookAt(position, target);
  } else {
    const Eigen::Vector3d rpy = reader.Vector3(s.Get("rpy_deg"), s.What("rpy_deg")) * kDegToRad;
    camera.pose_map_camera = Pose3::Identity();
    camera.pose_map_camera.linear() = RotationFromRpy(rpy.x(), rpy.y(), rpy.z());
    camera.pose_map_camera.translation() = position;
  }
  return camera;
}

bool InsideMap(const OccupancyMap& map, double x, double y) {
  return map.geometry().Contains(map.geometry().WorldToCell(Eigen::Vector2d(x, y)));
}

}  // namespace

World ReadWorldFile(const std::string& path) {
  const Reader reader(path);
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, 0, "cannot open the world file");
  } catch (const YAML::Exception& e) {
    throw InputError(path, YamlFile::Line(e.mark), "YAML: " + e.msg);
  }
  if (!root || root.IsNull()) throw InputError(path, 0, "empty world file");
  const Section top(reader, root, "world",
                    {"name", "map", "robot", "laser", "odometry", "target", "detection",
                     "camera_defaults", "cameras"});

  World world;
  world.name = reader.String(top.Required("name"), "name");
  const YAML::Node map_node = top.Required("map");
  const std::string map_yaml = reader.String(map_node, "map");
  world.map_path = ResolveRelativeTo(path, map_yaml);

  YAML::Node start_node;
  ReadRobot(reader, top.Required("robot"), &world, &start_node);
  if (top.Has("laser")) ReadLaser(reader, top.Get("laser"), &world.laser);
  if (top.Has("odometry")) ReadOdometry(reader, top.Get("odometry"), &world.odometry_noise);
  ReadTarget(reader, top.Required("target"), &world.target);
  if (top.Has("detection")) ReadDetection(reader, top.Get("detection"), &world);

  std::optional<Section> defaults;
  if (top.Has("camera_defaults")) {
    defaults.emplace(reader, top.Get("camera_defaults"), "camera_defaults", IntrinsicKeys());
  }
  const YAML::Node cameras = top.Required("cameras");
  if (!cameras.IsSequence()) {
    reader.Fail(cameras, "cameras: expected a list of cameras, found " + Reader::Describe(cameras));
  }
  std::vector<YAML::Node> camera_nodes;
  for (size_t i = 0; i < cameras.size(); ++i) {
    CameraSpec camera = ReadCamera(reader, cameras[i], i, defaults ? &*defaults : nullptr);
    if (world.FindCamera(camera.id) != nullptr) {
      reader.Fail(cameras[i]["id"],
                  "cameras[" + std::to_string(i) + "].id: duplicate camera id '" + camera.id + "'");
    }
    world.cameras.push_back(std::move(camera));
    camera_nodes.push_back(cameras[i]);
  }

  // The map last, so that format errors are reported before a slow load.
  try {
    world.map = ReadMapServer(world.map_path).map;
  } catch (const InputError& e) {
    throw InputError(path, YamlFile::Line(map_node),
                     std::string("cannot load the map: ") + e.what());
  }
  if (world.map.empty()) reader.Fail(map_node, "map: the map is empty");

  const Pose2& start = world.start_pose_map_robot;
  if (!InsideMap(world.map, start.x, start.y)) {
    reader.Fail(start_node, "robot.start: (" + FormatDouble(start.x) + ", " +
                                FormatDouble(start.y) + ") is outside the map");
  }
  if (!world.map.IsFreeAt(start.translation())) {
    reader.Fail(start_node, "robot.start: (" + FormatDouble(start.x) + ", " +
                                FormatDouble(start.y) +
                                ") is not in free space (a wall or unknown cell)");
  }
  for (size_t i = 0; i < world.cameras.size(); ++i) {
    const Eigen::Vector3d p = world.cameras[i].pose_map_camera.translation();
    if (!InsideMap(world.map, p.x(), p.y())) {
      reader.Fail(camera_nodes[i]["position"], "cameras[" + std::to_string(i) +
                                                   "].position: camera '" + world.cameras[i].id +
                                                   "' at (" + FormatDouble(p.x()) + ", " +
                                                   FormatDouble(p.y()) + ") is outside the map");
    }
  }
  return world;
}

namespace {

// Numbers for people to read and edit: 15 significant digits (so that
// 7.3e-18 from cos(pi/2) and -90.00000000000001 from atan2 come out as 0 and
// -90) and no negative zero. Reading back loses at most 1e-15 relative.
std::string Clean(double v) {
  if (std::abs(v) < 1e-12) return "0";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.15g", v);
  return buf;
}

void EmitNumbers(YAML::Emitter& out, std::initializer_list<double> values) {
  out << YAML::Flow << YAML::BeginSeq;
  for (double v : values) out << Clean(v);
  out << YAML::EndSeq;
}

}  // namespace

void WriteWorldFile(const World& world, const std::string& path, const std::string& map_yaml) {
  YAML::Emitter out;
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << world.name;
  out << YAML::Key << "map" << YAML::Value << map_yaml;

  out << YAML::Key << "robot" << YAML::Value << YAML::BeginMap;
  const Pose2& start = world.start_pose_map_robot;
  out << YAML::Key << "start" << YAML::Value;
  EmitNumbers(out, {start.x, start.y, start.yaw * kRadToDeg});
  out << YAML::Key << "radius" << YAML::Value << Clean(world.robot_radius_m);
  out << YAML::EndMap;

  const LaserSpec& laser = world.laser;
  out << YAML::Key << "laser" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "beams" << YAML::Value << laser.beams;
  out << YAML::Key << "fov_deg" << YAML::Value << Clean(laser.fov_rad * kRadToDeg);
  out << YAML::Key << "max_range" << YAML::Value << Clean(laser.max_range_m);
  out << YAML::Key << "range_noise" << YAML::Value << Clean(laser.range_noise_stddev_m);
  out << YAML::Key << "rate_hz" << YAML::Value << Clean(laser.rate_hz);
  out << YAML::Key << "pose_on_robot" << YAML::Value;
  EmitNumbers(out, {laser.pose_robot_laser.x, laser.pose_robot_laser.y,
                    laser.pose_robot_laser.yaw * kRadToDeg});
  out << YAML::EndMap;

  const auto& a = world.odometry_noise.alphas;
  out << YAML::Key << "odometry" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "alphas" << YAML::Value;
  EmitNumbers(out, {a[0], a[1], a[2], a[3]});
  out << YAML::EndMap;

  out << YAML::Key << "target" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "family" << YAML::Value << world.target.family;
  out << YAML::Key << "tags" << YAML::Value << YAML::BeginSeq;
  for (const TargetTag& tag : world.target.tags) {
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << tag.id;
    out << YAML::Key << "size" << YAML::Value << Clean(tag.size_m);
    const Eigen::Vector3d t = tag.pose_robot_tag.translation();
    out << YAML::Key << "position" << YAML::Value;
    EmitNumbers(out, {t.x(), t.y(), t.z()});
    double facing_rad;
    if (FacingOfVerticalTag(tag.pose_robot_tag.linear(), &facing_rad)) {
      out << YAML::Key << "facing_deg" << YAML::Value << Clean(facing_rad * kRadToDeg);
    } else {
      const Eigen::Vector3d rpy = RpyFromRotation(tag.pose_robot_tag.linear()) * kRadToDeg;
      out << YAML::Key << "rpy_deg" << YAML::Value;
      EmitNumbers(out, {rpy.x(), rpy.y(), rpy.z()});
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;

  out << YAML::Key << "detection" << YAML::Value << YAML::BeginMap;
  out << YAML::Key << "pixel_noise" << YAML::Value << Clean(world.pixel_noise_stddev_px);
  out << YAML::Key << "max_view_angle_deg" << YAML::Value
      << Clean(world.max_view_angle_rad * kRadToDeg);
  out << YAML::Key << "rate_hz" << YAML::Value << Clean(world.camera_rate_hz);
  out << YAML::Key << "min_tag_px" << YAML::Value << Clean(world.min_tag_size_px);
  out << YAML::EndMap;

  out << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const CameraSpec& camera : world.cameras) {
    const CameraIntrinsics& k = camera.intrinsics;
    out << YAML::BeginMap;
    out << YAML::Key << "id" << YAML::Value << camera.id;
    out << YAML::Key << "resolution" << YAML::Value << YAML::Flow << YAML::BeginSeq << k.width
        << k.height << YAML::EndSeq;
    out << YAML::Key << "intrinsics" << YAML::Value;
    EmitNumbers(out, {k.fx, k.fy, k.cx, k.cy});
    out << YAML::Key << "distortion" << YAML::Value;
    const auto& d = k.distortion;
    EmitNumbers(out, {d[0], d[1], d[2], d[3], d[4]});
    out << YAML::Key << "max_range" << YAML::Value << Clean(camera.max_detection_range_m);
    const Eigen::Vector3d p = camera.pose_map_camera.translation();
    out << YAML::Key << "position" << YAML::Value;
    EmitNumbers(out, {p.x(), p.y(), p.z()});
    const Eigen::Vector3d rpy = RpyFromRotation(camera.pose_map_camera.linear()) * kRadToDeg;
    out << YAML::Key << "rpy_deg" << YAML::Value;
    EmitNumbers(out, {rpy.x(), rpy.y(), rpy.z()});
    out << YAML::EndMap;
  }
  out << YAML::EndSeq;
  out << YAML::EndMap;
  if (!out.good()) throw InputError(path, 0, "cannot write the world: " + out.GetLastError());

  TextWriter writer(path);
  writer.WriteLine("# Sightline world (format: frontends/io/world_file.h)");
  writer.WriteLine(out.c_str());
  writer.Commit();
}

}  // namespace sightline::io
