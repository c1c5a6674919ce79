// CARMEN run logs. The line layouts are documented in carmen.h; for the
// standard messages they are those the CARMEN logger writes (and lists in the
// "# CARMEN Logfile" header of each log). Every number a RunLog keeps must be finite; fields a
// RunLog drops (tv, rv, the safety fields, logger timestamps) are still checked
// so that a corrupt line is reported instead of half-read.
#include "frontends/io/carmen.h"

#include <algorithm>
#include <cctype>
#include <climits>
#include <cmath>
#include <optional>
#include <set>
#include <string_view>
#include <utility>

#include "estimation/geometry/pose3.h"
#include "frontends/io/text_io.h"

namespace sightline::io {

namespace {

constexpr double kDegToRad = M_PI / 180.0;

// FLASER carries neither the field of view nor the maximum range: CARMEN
// tools take them from the robot's parameters. Without PARAM lines the FOV is
// the SICK LMS's 180 degrees. SICK LMS logs mark beams without a return with
// codes just above the scanner's 80 m range: 81.91 m in the MIT CSAIL log,
// 81.83 m in the Intel log. A default maximum range of 81.0 m makes
// LaserScan::IsMaxRange() (range >= max_range_m) true for both codes and false
// for every real return (MRPT's CARMEN reader uses the same 81.0 m default).
constexpr double kFlaserDefaultFovDeg = 180.0;
constexpr double kFlaserDefaultMaxRangeM = 81.0;
constexpr const char* kFovParams[] = {"robot_front_laser_fov", "laser_front_laser_fov"};
constexpr const char* kMaxRangeParams[] = {"robot_front_laser_max", "laser_front_laser_max"};

// Rotations written as quaternions are rounded; anything further from unit
// norm than this is a corrupt or hand-typed wrong value, not rounding.
constexpr double kQuaternionNormTolerance = 1e-3;

// Sanity bound on declared counts, so a corrupt count fails with a message
// instead of a huge allocation.
constexpr long long kMaxCount = 1 << 20;

// The file-order fields of the laser messages after the ranges and, for
// ROBOTLASER1, the remissions.
constexpr size_t kFlaserTrailingFields = 9;       // 2 poses, timestamp host logger_ts
constexpr size_t kRobotLaserTrailingFields = 14;  // 2 poses, 5 motion fields, 3 time

bool IsWord(const std::string& s) {
  if (s.empty()) return false;
  for (char c : s) {
    if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\0') return false;
  }
  return true;
}

// CARMEN message names are identifiers (ODOM, ROBOTLASER1, NMEAGGA, ...). A
// first field that is not one (a number, say) means a corrupt or wrapped line,
// which is an error rather than an "unknown message type".
bool IsMessageTypeName(std::string_view s) {
  if (s.empty() || !std::isalpha(static_cast<unsigned char>(s[0]))) return false;
  for (char c : s) {
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') return false;
  }
  return true;
}

std::string Quote(std::string_view s) { return "'" + std::string(s) + "'"; }

// Checks the value of a PARAM this reader interprets. Returns an empty string
// when it is valid (and sets *out), otherwise the problem.
std::string CheckInterpretedParam(const std::string& name, const std::string& value, double* out) {
  double v = 0.0;
  const bool is_number = ParseDouble(value, &v) && std::isfinite(v);
  for (const char* fov : kFovParams) {
    if (name == fov) {
      if (!is_number || !(v > 0.0) || v > 360.0) {
        return name + " " + Quote(value) + " is not a field of view in degrees, (0, 360]";
      }
      *out = v;
      return {};
    }
  }
  for (const char* max_range : kMaxRangeParams) {
    if (name == max_range) {
      if (!is_number || !(v > 0.0)) {
        return name + " " + Quote(value) + " is not a range in metres > 0";
      }
      *out = v;
      return {};
    }
  }
  return {};
}

struct FlaserGeometry {
  double fov_rad = kFlaserDefaultFovDeg * kDegToRad;
  double max_range_m = kFlaserDefaultMaxRangeM;
  double angle_min_rad() const { return -0.5 * fov_rad; }
  double angle_increment_rad(size_t beams) const {
    return beams > 1 ? fov_rad / static_cast<double>(beams - 1) : 0.0;
  }
};

// The first PARAM of each name counts (RunLog::FindParam), wherever it is in
// the file, so reading does not depend on PARAM lines coming first.
FlaserGeometry FlaserGeometryFromParams(const RunLog& log) {
  FlaserGeometry g;
  double v = 0.0;
  for (const char* name : kFovParams) {
    const std::string* value = log.FindParam(name);
    if (value != nullptr && CheckInterpretedParam(name, *value, &v).empty()) {
      g.fov_rad = v * kDegToRad;
      break;
    }
  }
  for (const char* name : kMaxRangeParams) {
    const std::string* value = log.FindParam(name);
    if (value != nullptr && CheckInterpretedParam(name, *value, &v).empty()) {
      g.max_range_m = v;
      break;
    }
  }
  return g;
}

// ------------------------------------------------------------------ reading

class CarmenParser {
 public:
  CarmenParser(const std::string& path, RunLog* log, CarmenReadReport* report)
      : path_(path), log_(log), report_(report) {}

  // Parses one non-comment line into the log. Throws InputError when the line
  // is malformed, leaving the log unchanged.
  void ParseLine(const std::vector<std::string_view>& fields, int line);
  // File-level checks after the last line; the same contract as ParseLine.
  void Finish();

 private:
  void ParseParam(FieldCursor& c, size_t n_fields);
  void ParseOdom(FieldCursor& c);
  void ParseFlaser(FieldCursor& c, size_t n_fields);
  void ParseRobotLaser1(FieldCursor& c, size_t n_fields);
  void ParseTruePos(FieldCursor& c);
  void ParseCamera(FieldCursor& c, size_t n_fields);
  void ParseTarget(FieldCursor& c, int line);
  void ParseTargetTag(FieldCursor& c);
  void ParseTrueCamera(FieldCursor& c);
  void ParseDetection(FieldCursor& c, int line);
  void ParseImage(FieldCursor& c);

  std::string DeclaredCameraId(FieldCursor& c);
  Pose3 ReadPose3(FieldCursor& c);

  const std::string& path_;
  RunLog* log_;
  CarmenReadReport* report_;
  const std::vector<std::string_view>* fields_ = nullptr;
  std::vector<size_t> flaser_scans_;  // indices into log_->scans
  long long declared_tags_ = 0;
  int target_line_ = 0;
  int first_detection_line_ = 0;
};

// "timestamp host logger_timestamp", the end of every CARMEN message. The
// logger timestamp (time since the logger started) is checked but not kept.
double ReadStamp(FieldCursor& c) {
  const double time_s = c.Finite("timestamp");
  c.Word("host");
  c.Finite("logger timestamp");
  c.ExpectEnd();
  return time_s;
}

Pose2 ReadPose2(FieldCursor& c, const std::string& what) {
  const double x = c.Finite(what + " x");
  const double y = c.Finite(what + " y");
  const double theta = c.Finite(what + " theta");
  return Pose2(x, y, theta);  // in-range angles stay bit-exact (NormalizeAngle)
}

double ReadRange(FieldCursor& c, const std::vector<std::string_view>& fields, size_t i) {
  const double r = c.Finite("range " + std::to_string(i + 1));
  if (r < 0.0) {
    c.Fail("field " + std::to_string(c.position()) + " (range " + std::to_string(i + 1) +
           "): " + Quote(fields[c.position() - 1]) + " is negative");
  }
  return r;
}

void CarmenParser::ParseLine(const std::vector<std::string_view>& fields, int line) {
  fields_ = &fields;
  const std::string type(fields[0]);
  FieldCursor c(fields, path_, line, type);
  if (type == "PARAM") {
    ParseParam(c, fields.size());
  } else if (type == "ODOM") {
    ParseOdom(c);
  } else if (type == "FLASER") {
    ParseFlaser(c, fields.size());
  } else if (type == "ROBOTLASER1") {
    ParseRobotLaser1(c, fields.size());
  } else if (type == "TRUEPOS") {
    ParseTruePos(c);
  } else if (type == "SL_CAMERA") {
    ParseCamera(c, fields.size());
  } else if (type == "SL_TARGET") {
    ParseTarget(c, line);
  } else if (type == "SL_TARGET_TAG") {
    ParseTargetTag(c);
  } else if (type == "SL_TRUE_CAMERA") {
    ParseTrueCamera(c);
  } else if (type == "SL_DETECTION") {
    ParseDetection(c, line);
  } else if (type == "SL_IMAGE") {
    ParseImage(c);
  } else if (IsMessageTypeName(type)) {
    ++report_->skipped_types[type];
  } else {
    throw InputError(path_, line,
                     Quote(type) + " is not a message type (corrupt or wrapped line?)");
  }
}

void CarmenParser::ParseParam(FieldCursor& c, size_t n_fields) {
  if (n_fields != 3 && n_fields != 6) {
    c.Fail(
        "expected 3 or 6 fields (PARAM name value [ipc_timestamp host logger_timestamp]), "
        "found " +
        std::to_string(n_fields));
  }
  std::string name = c.Word("name");
  std::string value = c.Word("value");
  if (n_fields == 6) ReadStamp(c);
  double unused = 0.0;
  const std::string problem = CheckInterpretedParam(name, value, &unused);
  if (!problem.empty()) c.Fail(problem);
  log_->params.emplace_back(std::move(name), std::move(value));
}

void CarmenParser::ParseOdom(FieldCursor& c) {
  OdometryReading m;
  m.pose_odom_robot = ReadPose2(c, "odometry");
  m.tv_mps = c.Finite("tv");
  m.rv_radps = c.Finite("rv");
  m.accel_mps2 = c.Finite("accel");
  m.time_s = ReadStamp(c);
  log_->Add(m);
}

void CarmenParser::ParseFlaser(FieldCursor& c, size_t n_fields) {
  const long long n = c.IntegerIn("beam count", 1, kMaxCount);
  const size_t expected = 2 + static_cast<size_t>(n) + kFlaserTrailingFields;
  if (n_fields < expected) {
    c.Fail("declares " + std::to_string(n) + " beams, so expects " + std::to_string(expected) +
           " fields, found " + std::to_string(n_fields) +
           " (truncated line, or a beam count that does not match the ranges?)");
  }
  if (n_fields > expected) {
    // Too many fields: the trailing fields are most likely complete.
    c.Fail("declares " + std::to_string(n) + " beams but the line holds " +
           std::to_string(n_fields - 2 - kFlaserTrailingFields) + " ranges (expected " +
           std::to_string(expected) + " fields, found " + std::to_string(n_fields) + ")");
  }
  LaserScan scan;
  scan.ranges_m.resize(static_cast<size_t>(n));
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) scan.ranges_m[i] = ReadRange(c, *fields_, i);
  scan.pose_odom_laser = ReadPose2(c, "laser");
  scan.pose_odom_robot = ReadPose2(c, "odometry");
  scan.time_s = ReadStamp(c);
  // Angles and maximum range come from the PARAM lines, in Finish().
  flaser_scans_.push_back(log_->scans.size());
  log_->Add(scan);
}

void CarmenParser::ParseRobotLaser1(FieldCursor& c, size_t n_fields) {
  LaserScan scan;
  c.Integer("laser type");
  scan.angle_min_rad = c.Finite("start angle");
  c.Finite("fov");  // implied by the beam count and the resolution
  scan.angle_increment_rad = c.Finite("angular resolution");
  scan.max_range_m = c.Positive("max range");
  scan.accuracy_m = c.Finite("accuracy");
  if (scan.accuracy_m < 0.0) {
    c.Fail("field " + std::to_string(c.position()) +
           " (accuracy): " + Quote((*fields_)[c.position() - 1]) + " is negative");
  }
  c.Integer("remission mode");
  const long long n = c.IntegerIn("beam count", 1, kMaxCount);
  // At least the ranges, the remission count and the trailing fields.
  const size_t min_fields = c.position() + static_cast<size_t>(n) + 1 + kRobotLaserTrailingFields;
  if (n_fields < min_fields) {
    c.Fail("declares " + std::to_string(n) + " beams, so expects at least " +
           std::to_string(min_fields) + " fields, found " + std::to_string(n_fields) +
           " (truncated line or wrong beam count?)");
  }
  scan.ranges_m.resize(static_cast<size_t>(n));
  for (size_t i = 0; i < scan.ranges_m.size(); ++i) scan.ranges_m[i] = ReadRange(c, *fields_, i);
  const long long n_rem = c.IntegerIn("remission count", 0, kMaxCount);
  if (n_rem != 0 && n_rem != n) {
    c.Fail("remission count " + std::to_string(n_rem) + " must be 0 or the beam count " +
           std::to_string(n));
  }
  const size_t expected = c.position() + static_cast<size_t>(n_rem) + kRobotLaserTrailingFields;
  if (n_fields != expected) {
    c.Fail("declares " + std::to_string(n) + " beams and " + std::to_string(n_rem) +
           " remissions, so expects " + std::to_string(expected) + " fields, found " +
           std::to_string(n_fields) + (n_fields < expected ? " (truncated line?)" : ""));
  }
  scan.remissions.resize(static_cast<size_t>(n_rem));
  for (size_t i = 0; i < scan.remissions.size(); ++i) {
    scan.remissions[i] = c.Finite("remission " + std::to_string(i + 1));
  }
  scan.pose_odom_laser = ReadPose2(c, "laser");
  scan.pose_odom_robot = ReadPose2(c, "robot");
  c.Finite("tv");
  c.Finite("rv");
  c.Finite("forward safety");
  c.Finite("side safety");
  c.Finite("turn axis");
  scan.time_s = ReadStamp(c);
  log_->Add(scan);
}

void CarmenParser::ParseTruePos(FieldCursor& c) {
  TruePose m;
  m.pose_map_robot = ReadPose2(c, "true");
  m.pose_odom_robot = ReadPose2(c, "odometry");
  m.time_s = ReadStamp(c);
  log_->Add(m);
}

void CarmenParser::ParseCamera(FieldCursor& c, size_t n_fields) {
  if (n_fields != 4 && n_fields != 13) {
    c.Fail(
        "expected 4 or 13 fields (SL_CAMERA id width height [fx fy cx cy k1 k2 p1 p2 k3]), "
        "found " +
        std::to_string(n_fields));
  }
  DeclaredCamera camera;
  camera.id = c.Word("camera id");
  if (log_->FindCamera(camera.id) != nullptr) {
    c.Fail("camera " + Quote(camera.id) + " is declared twice");
  }
  camera.width = static_cast<int>(c.IntegerIn("width", 1, kMaxCount));
  camera.height = static_cast<int>(c.IntegerIn("height", 1, kMaxCount));
  if (n_fields == 13) {
    CameraIntrinsics k;
    k.width = camera.width;
    k.height = camera.height;
    k.fx = c.Positive("fx");
    k.fy = c.Positive("fy");
    k.cx = c.Finite("cx");
    k.cy = c.Finite("cy");
    const char* names[] = {"k1", "k2", "p1", "p2", "k3"};
    for (size_t i = 0; i < k.distortion.size(); ++i) k.distortion[i] = c.Finite(names[i]);
    camera.intrinsics = k;
  }
  c.ExpectEnd();
  log_->cameras.push_back(std::move(camera));
}

void CarmenParser::ParseTarget(FieldCursor& c, int line) {
  if (log_->target.has_value()) {
    c.Fail("a second target (the first is declared on line " + std::to_string(target_line_) + ")");
  }
  if (first_detection_line_ > 0) {
    c.Fail("declared after the first SL_DETECTION (line " + std::to_string(first_detection_line_) +
           "); declarations must come first");
  }
  TargetModel target;
  target.family = c.Word("family");
  const long long n_tags = c.IntegerIn("tag count", 1, kMaxCount);
  c.ExpectEnd();
  target.tags.reserve(static_cast<size_t>(n_tags));
  log_->target = std::move(target);
  declared_tags_ = n_tags;
  target_line_ = line;
}

Pose3 CarmenParser::ReadPose3(FieldCursor& c) {
  const TranslationQuaternion p = ReadTranslationQuaternion(c, kQuaternionNormTolerance);
  return MakePose3(p.translation, p.rotation);
}

void CarmenParser::ParseTargetTag(FieldCursor& c) {
  if (!log_->target.has_value()) c.Fail("no SL_TARGET line declares the target before this tag");
  if (first_detection_line_ > 0) {
    c.Fail("declared after the first SL_DETECTION (line " + std::to_string(first_detection_line_) +
           "); declarations must come first");
  }
  TargetModel& target = *log_->target;
  if (static_cast<long long>(target.tags.size()) >= declared_tags_) {
    c.Fail("the SL_TARGET on line " + std::to_string(target_line_) + " declares " +
           std::to_string(declared_tags_) + " tags; this would be tag " +
           std::to_string(target.tags.size() + 1));
  }
  TargetTag tag;
  tag.id = static_cast<int>(c.IntegerIn("tag id", 0, INT_MAX));
  if (target.FindTag(tag.id) != nullptr) {
    c.Fail("tag " + std::to_string(tag.id) + " is declared twice");
  }
  tag.size_m = c.Positive("size");
  tag.pose_robot_tag = ReadPose3(c);
  c.ExpectEnd();
  target.tags.push_back(tag);
}

std::string CarmenParser::DeclaredCameraId(FieldCursor& c) {
  std::string id = c.Word("camera id");
  if (log_->FindCamera(id) == nullptr) {
    c.Fail("camera " + Quote(id) + " is not declared by an earlier SL_CAMERA line");
  }
  return id;
}

void CarmenParser::ParseTrueCamera(FieldCursor& c) {
  const std::string id = DeclaredCameraId(c);
  if (log_->true_camera_poses.count(id) != 0) {
    c.Fail("the true pose of camera " + Quote(id) + " is given twice");
  }
  const Pose3 pose = ReadPose3(c);
  c.ExpectEnd();
  log_->true_camera_poses.emplace(id, pose);
}

void CarmenParser::ParseDetection(FieldCursor& c, int line) {
  TargetDetection m;
  m.camera_id = DeclaredCameraId(c);
  m.tag_id = static_cast<int>(c.IntegerIn("tag id", 0, INT_MAX));
  if (log_->target.has_value() && log_->target->FindTag(m.tag_id) == nullptr) {
    c.Fail("tag " + std::to_string(m.tag_id) +
           " is not declared by the SL_TARGET_TAG lines of the target (line " +
           std::to_string(target_line_) + ")");
  }
  for (size_t i = 0; i < m.corners_px.size(); ++i) {
    m.corners_px[i].x() = c.Finite("u" + std::to_string(i));
    m.corners_px[i].y() = c.Finite("v" + std::to_string(i));
  }
  const std::string image = c.Word("image");
  if (image != "-") m.image_path = image;
  m.time_s = ReadStamp(c);
  log_->Add(m);
  if (first_detection_line_ == 0) first_detection_line_ = line;
}

void CarmenParser::ParseImage(FieldCursor& c) {
  CameraImage m;
  m.camera_id = DeclaredCameraId(c);
  m.image_path = c.Word("image");
  if (m.image_path == "-") c.Fail("field 3 (image): an SL_IMAGE needs an image file, not '-'");
  m.time_s = ReadStamp(c);
  log_->Add(m);
}

void CarmenParser::Finish() {
  const FlaserGeometry g = FlaserGeometryFromParams(*log_);
  for (size_t index : flaser_scans_) {
    LaserScan& scan = log_->scans[index];
    scan.angle_min_rad = g.angle_min_rad();
    scan.angle_increment_rad = g.angle_increment_rad(scan.ranges_m.size());
    scan.max_range_m = g.max_range_m;
  }
  flaser_scans_.clear();
  if (log_->target.has_value() &&
      static_cast<long long>(log_->target->tags.size()) != declared_tags_) {
    throw InputError(path_, target_line_,
                     "SL_TARGET: declares " + std::to_string(declared_tags_) + " tags but " +
                         std::to_string(log_->target->tags.size()) + " SL_TARGET_TAG lines follow");
  }
}

// ------------------------------------------------------------------ writing

// Builds the lines of a log and checks that each value will read back as it
// is: a RunLog the reader would reject, or could not reproduce, is refused
// rather than written.
class CarmenFormatter {
 public:
  CarmenFormatter(const std::string& path, const CarmenWriteOptions& options)
      : path_(path), options_(options) {}

  [[noreturn]] void Fail(const std::string& problem) const {
    throw InputError(path_, 0, "cannot write: " + problem);
  }
  void Word(std::string* line, const std::string& value, const std::string& what) const {
    if (!IsWord(value)) Fail(what + " " + Quote(value) + " is empty or contains whitespace");
    *line += ' ';
    *line += value;
  }
  void Number(std::string* line, double v, const std::string& what) const {
    if (!std::isfinite(v)) Fail(what + " is not finite");
    *line += ' ';
    *line += FormatDouble(v);
  }
  void Range(std::string* line, double r_m, const std::string& what) const {
    if (!std::isfinite(r_m) || r_m < 0.0) Fail(what + " is negative or not finite");
    *line += ' ';
    *line += FormatFixed(r_m, 3);
  }
  void Pose(std::string* line, const Pose2& p, const std::string& what) const {
    if (!p.IsFinite()) Fail(what + " is not finite");
    Number(line, p.x, what);
    Number(line, p.y, what);
    Number(line, p.yaw, what);
  }
  void Pose(std::string* line, const Pose3& p, const std::string& what) const {
    if (!IsFinite(p)) Fail(what + " is not finite");
    const Eigen::Matrix3d r = p.linear();
    if (!(r.transpose() * r - Eigen::Matrix3d::Identity()).isZero(1e-6)) {
      Fail(what + " has a rotation that is not orthonormal");
    }
    const Eigen::Quaterniond q(r);
    const Eigen::Vector3d t = p.translation();
    for (double v : {t.x(), t.y(), t.z(), q.x(), q.y(), q.z(), q.w()}) Number(line, v, what);
  }
  // "timestamp host logger_timestamp" with both timestamps equal to time_s.
  void Stamp(std::string* line, double time_s, const std::string& what) const {
    Number(line, time_s, what + " timestamp");
    Word(line, options_.hostname, "hostname");
    *line += ' ';
    *line += FormatDouble(time_s);
  }

 private:
  const std::string& path_;
  const CarmenWriteOptions& options_;
};

std::string HeaderComment() {
  return "# CARMEN Logfile\n"
         "# Sightline run log: CARMEN logger format plus SL_* lines (frontends/io/carmen.h),\n"
         "# written by sightline " SIGHTLINE_VERSION
         ".\n"
         "# file format is one message per line\n"
         "# message_name [message contents] ipc_timestamp ipc_hostname logger_timestamp\n"
         "# (Sightline writes a message's time into both timestamps; PARAM lines have 0.)\n"
         "# PARAM param_name param_value\n"
         "# ODOM x y theta tv rv accel\n"
         "# FLASER num_readings [range_readings] x y theta odom_x odom_y odom_theta\n"
         "# ROBOTLASER1 laser_type start_angle field_of_view angular_resolution maximum_range "
         "accuracy remission_mode num_readings [range_readings] num_remissions "
         "[remission_values] laser_pose_x laser_pose_y laser_pose_theta robot_pose_x "
         "robot_pose_y robot_pose_theta laser_tv laser_rv forward_safety_dist "
         "side_safty_dist turn_axis\n"  // sic, as CARMEN spells it
         "# TRUEPOS true_x true_y true_theta odom_x odom_y odom_theta\n"
         "# SL_CAMERA id width height [fx fy cx cy k1 k2 p1 p2 k3]\n"
         "# SL_TARGET family n_tags\n"
         "# SL_TARGET_TAG tag_id size_m x y z qx qy qz qw\n"
         "# SL_TRUE_CAMERA camera_id x y z qx qy qz qw\n"
         "# SL_DETECTION camera_id tag_id u0 v0 u1 v1 u2 v2 u3 v3 image\n"
         "# SL_IMAGE camera_id image\n";
}

// Every message must be listed exactly once in 'order', or the file would
// silently lose or duplicate messages.
void CheckOrder(const RunLog& log, const CarmenFormatter& f) {
  using Type = RunLog::MessageType;
  const std::pair<Type, size_t> sizes[] = {{Type::kOdometry, log.odometry.size()},
                                           {Type::kLaser, log.scans.size()},
                                           {Type::kDetection, log.detections.size()},
                                           {Type::kImage, log.images.size()},
                                           {Type::kTruePose, log.true_poses.size()}};
  size_t total = 0;
  std::map<Type, std::vector<bool>> seen;
  for (const auto& [type, size] : sizes) {
    seen[type].assign(size, false);
    total += size;
  }
  for (const RunLog::MessageRef& ref : log.order) {
    std::vector<bool>& flags = seen[ref.type];
    if (ref.index >= flags.size() || flags[ref.index]) {
      f.Fail("RunLog::order refers to a missing or repeated message (use RunLog::Add)");
    }
    flags[ref.index] = true;
  }
  if (log.order.size() != total) {
    f.Fail("RunLog::order lists " + std::to_string(log.order.size()) + " of the " +
           std::to_string(total) + " messages (use RunLog::Add)");
  }
}

}  // namespace

RunLog ReadCarmenLog(const std::string& path, const CarmenReadOptions& options,
                     CarmenReadReport* report) {
  CarmenReadReport local_report;
  CarmenReadReport& rep = report != nullptr ? *report : local_report;
  rep = CarmenReadReport{};
  RunLog log;
  LineReader reader(path);
  CarmenParser parser(path, &log, &rep);
  int content_lines = 0;

  // A malformed line either ends the read or, when skipping, is recorded.
  const auto malformed = [&](const InputError& e) {
    if (!options.skip_malformed_lines) throw e;
    if (static_cast<int>(rep.errors.size()) >= options.max_errors) {
      throw InputError(e.file(), e.line(),
                       e.problem() + " (more than " + std::to_string(options.max_errors) +
                           " malformed lines; giving up)");
    }
    rep.errors.push_back(e.what());
  };

  std::string line;
  while (reader.Next(&line)) {
    ++rep.lines;
    if (IsBlankOrComment(line)) continue;
    ++content_lines;
    const std::vector<std::string_view> fields = SplitFields(line);
    try {
      parser.ParseLine(fields, reader.line_number());
      rep.message_lines.resize(log.order.size(), reader.line_number());
    } catch (const InputError& e) {
      malformed(reader.WithTruncationNote(e));
    }
  }
  try {
    parser.Finish();
  } catch (const InputError& e) {
    malformed(e);
  }
  if (log.order.empty()) {
    if (content_lines == 0) throw InputError(path, 0, "empty file (no CARMEN messages)");
    std::string problem =
        "no CARMEN messages (ODOM, FLASER, ROBOTLASER1, TRUEPOS, "
        "SL_DETECTION, SL_IMAGE) in " +
        std::to_string(rep.lines) + " lines";
    if (!rep.skipped_types.empty()) {
      problem += "; skipped types:";
      for (const auto& [type, count] : rep.skipped_types) {
        problem += " " + type + " (" + std::to_string(count) + ")";
      }
    }
    if (!rep.errors.empty()) problem += "; " + std::to_string(rep.errors.size()) + " malformed";
    throw InputError(path, 0, problem);
  }
  return log;
}

void WriteCarmenLog(const RunLog& log, const std::string& path, const CarmenWriteOptions& options) {
  const CarmenFormatter f(path, options);
  CheckOrder(log, f);
  const bool flaser = options.laser_format == CarmenWriteOptions::LaserFormat::kFlaser;

  TextWriter out(path);
  out.Write(HeaderComment());
  std::string line;
  line.reserve(8192);

  double unused = 0.0;
  for (const auto& [name, value] : log.params) {
    line = "PARAM";
    f.Word(&line, name, "PARAM name");
    f.Word(&line, value, "PARAM " + name + " value");
    const std::string problem = CheckInterpretedParam(name, value, &unused);
    if (!problem.empty()) f.Fail("PARAM " + problem);
    // PARAM lines carry no message time; the CARMEN logger's layout with zero
    // timestamps keeps them readable by tools that expect all five fields.
    line += " 0";
    f.Word(&line, options.hostname, "hostname");
    line += " 0";
    out.WriteLine(line);
  }

  std::set<std::string> camera_ids;
  for (const DeclaredCamera& camera : log.cameras) {
    const std::string what = "camera " + Quote(camera.id);
    line = "SL_CAMERA";
    f.Word(&line, camera.id, "camera id");
    if (!camera_ids.insert(camera.id).second) f.Fail(what + " is declared twice");
    if (camera.width <= 0 || camera.height <= 0) f.Fail(what + " has no image size");
    line += ' ' + std::to_string(camera.width) + ' ' + std::to_string(camera.height);
    if (camera.intrinsics.has_value()) {
      const CameraIntrinsics& k = *camera.intrinsics;
      // The reader takes the intrinsics' image size from the camera's.
      if ((k.width != 0 || k.height != 0) &&
          (k.width != camera.width || k.height != camera.height)) {
        f.Fail(what + ": intrinsics are for " + std::to_string(k.width) + "x" +
               std::to_string(k.height) + " images, the camera's are " +
               std::to_string(camera.width) + "x" + std::to_string(camera.height));
      }
      if (!(k.fx > 0.0) || !(k.fy > 0.0)) f.Fail(what + ": fx and fy must be > 0");
      for (double v : k.Params()) f.Number(&line, v, what + " intrinsics");
    }
    out.WriteLine(line);
  }

  if (log.target.has_value()) {
    const TargetModel& target = *log.target;
    if (target.tags.empty()) f.Fail("the target has no tags");
    line = "SL_TARGET";
    f.Word(&line, target.family, "target family");
    line += ' ' + std::to_string(target.tags.size());
    out.WriteLine(line);
    std::set<int> tag_ids;
    for (const TargetTag& tag : target.tags) {
      const std::string what = "tag " + std::to_string(tag.id);
      if (tag.id < 0) f.Fail(what + ": tag ids must be >= 0");
      if (!tag_ids.insert(tag.id).second) f.Fail(what + " is declared twice");
      if (!(tag.size_m > 0.0) || !std::isfinite(tag.size_m)) f.Fail(what + ": size must be > 0");
      line = "SL_TARGET_TAG " + std::to_string(tag.id);
      f.Number(&line, tag.size_m, what + " size");
      f.Pose(&line, tag.pose_robot_tag, what + " pose");
      out.WriteLine(line);
    }
  }

  for (const auto& [id, pose] : log.true_camera_poses) {
    if (camera_ids.count(id) == 0) f.Fail("true pose of undeclared camera " + Quote(id));
    line = "SL_TRUE_CAMERA";
    f.Word(&line, id, "camera id");
    f.Pose(&line, pose, "true pose of camera " + Quote(id));
    out.WriteLine(line);
  }

  const FlaserGeometry flaser_geometry = FlaserGeometryFromParams(log);
  const auto declared_camera = [&](const std::string& id, const std::string& what) {
    if (camera_ids.count(id) == 0) f.Fail(what + ": camera " + Quote(id) + " is not declared");
  };

  for (const RunLog::MessageRef& ref : log.order) {
    switch (ref.type) {
      case RunLog::MessageType::kOdometry: {
        const OdometryReading& m = log.odometry[ref.index];
        const std::string what = "odometry " + std::to_string(ref.index);
        line = "ODOM";
        f.Pose(&line, m.pose_odom_robot, what + " pose");
        f.Number(&line, m.tv_mps, what + " tv");
        f.Number(&line, m.rv_radps, what + " rv");
        f.Number(&line, m.accel_mps2, what + " accel");
        f.Stamp(&line, m.time_s, what);
        break;
      }
      case RunLog::MessageType::kLaser: {
        const LaserScan& m = log.scans[ref.index];
        const std::string what = "scan " + std::to_string(ref.index);
        if (m.ranges_m.empty()) f.Fail(what + " has no beams");
        if (flaser) {
          // FLASER cannot say what the reader will assume: refuse scans whose
          // geometry, accuracy or remissions it would not reproduce.
          const size_t n = m.ranges_m.size();
          constexpr double kTolerance = 1e-9;
          if (std::abs(m.angle_min_rad - flaser_geometry.angle_min_rad()) > kTolerance ||
              std::abs(m.angle_increment_rad - flaser_geometry.angle_increment_rad(n)) >
                  kTolerance ||
              std::abs(m.max_range_m - flaser_geometry.max_range_m) > kTolerance) {
            f.Fail(what + ": FLASER implies a centred FOV of " +
                   FormatDouble(flaser_geometry.fov_rad / kDegToRad) + " deg and max range " +
                   FormatDouble(flaser_geometry.max_range_m) +
                   " m (PARAM robot_front_laser_fov / robot_front_laser_max); the scan differs "
                   "(write ROBOTLASER1 or add those PARAMs)");
          }
          if (m.accuracy_m != 0.0 || !m.remissions.empty()) {
            f.Fail(what + ": FLASER has no accuracy or remission fields (write ROBOTLASER1)");
          }
          line = "FLASER " + std::to_string(n);
          for (double r : m.ranges_m) f.Range(&line, r, what + " range");
          f.Pose(&line, m.pose_odom_laser, what + " laser pose");
          f.Pose(&line, m.pose_odom_robot, what + " odometry pose");
        } else {
          if (!m.remissions.empty() && m.remissions.size() != m.ranges_m.size()) {
            f.Fail(what + ": remissions must be empty or one per beam");
          }
          if (!(m.max_range_m > 0.0) || !(m.accuracy_m >= 0.0)) {
            f.Fail(what + ": max range must be > 0 and accuracy >= 0");
          }
          // laser_type is not kept in a RunLog: 0; remission_mode 0 (none) or
          // 1 (CARMEN's REMISSION_DIRECT, the raw values).
          line = "ROBOTLASER1 0";
          f.Number(&line, m.angle_min_rad, what + " start angle");
          f.Number(&line, m.fov_rad(), what + " fov");
          f.Number(&line, m.angle_increment_rad, what + " angular resolution");
          f.Number(&line, m.max_range_m, what + " max range");
          f.Number(&line, m.accuracy_m, what + " accuracy");
          line += m.remissions.empty() ? " 0 " : " 1 ";
          line += std::to_string(m.ranges_m.size());
          for (double r : m.ranges_m) f.Range(&line, r, what + " range");
          line += ' ' + std::to_string(m.remissions.size());
          for (double v : m.remissions) f.Number(&line, v, what + " remission");
          f.Pose(&line, m.pose_odom_laser, what + " laser pose");
          f.Pose(&line, m.pose_odom_robot, what + " robot pose");
          line += " 0 0 0 0 0";  // tv rv forward_safety side_safety turn_axis: not kept
        }
        f.Stamp(&line, m.time_s, what);
        break;
      }
      case RunLog::MessageType::kDetection: {
        const TargetDetection& m = log.detections[ref.index];
        const std::string what = "detection " + std::to_string(ref.index);
        declared_camera(m.camera_id, what);
        if (log.target.has_value() ? log.target->FindTag(m.tag_id) == nullptr : m.tag_id < 0) {
          f.Fail(what + ": tag " + std::to_string(m.tag_id) + " is not a tag of the target");
        }
        line = "SL_DETECTION";
        f.Word(&line, m.camera_id, what + " camera id");
        line += ' ' + std::to_string(m.tag_id);
        for (const Eigen::Vector2d& corner : m.corners_px) {
          f.Number(&line, corner.x(), what + " corner");
          f.Number(&line, corner.y(), what + " corner");
        }
        if (m.image_path == "-") f.Fail(what + ": image path '-' means none");
        f.Word(&line, m.image_path.empty() ? std::string("-") : m.image_path, what + " image");
        f.Stamp(&line, m.time_s, what);
        break;
      }
      case RunLog::MessageType::kImage: {
        const CameraImage& m = log.images[ref.index];
        const std::string what = "image " + std::to_string(ref.index);
        declared_camera(m.camera_id, what);
        if (m.image_path == "-") f.Fail(what + ": image path '-' means none");
        line = "SL_IMAGE";
        f.Word(&line, m.camera_id, what + " camera id");
        f.Word(&line, m.image_path, what + " image path");
        f.Stamp(&line, m.time_s, what);
        break;
      }
      case RunLog::MessageType::kTruePose: {
        const TruePose& m = log.true_poses[ref.index];
        const std::string what = "true pose " + std::to_string(ref.index);
        line = "TRUEPOS";
        f.Pose(&line, m.pose_map_robot, what + " map pose");
        f.Pose(&line, m.pose_odom_robot, what + " odometry pose");
        f.Stamp(&line, m.time_s, what);
        break;
      }
    }
    out.WriteLine(line);
  }
  out.Commit();
}

}  // namespace sightline::io
