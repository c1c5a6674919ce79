// Kümmerle et al. 2009 relation metric; see relations.h for the definition and
// the reference implementation (metricEvaluator) whose choices it follows.
#include "tools/eval/relations.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <string_view>

#include "frontends/io/carmen.h"
#include "frontends/io/text_io.h"

namespace sightline::eval {

namespace {

constexpr size_t kRelationFields = 8;
constexpr double kRadToDeg = 180.0 / M_PI;

// The part of 'line' before a '#'.
std::string_view StripComment(std::string_view line) {
  const size_t hash = line.find('#');
  return hash == std::string_view::npos ? line : line.substr(0, hash);
}

Relation ParseRelation(const std::vector<std::string_view>& fields, const std::string& path,
                       int line) {
  io::FieldCursor c(fields, path, line, "relation", 0);
  if (fields.size() != kRelationFields) {
    c.Fail("expected 8 fields (t1 t2 x y z roll pitch yaw), found " +
           std::to_string(fields.size()) +
           (fields.size() < kRelationFields ? " (truncated line?)" : ""));
  }
  Relation r;
  r.t1_s = c.Finite("t1");
  r.t2_s = c.Finite("t2");
  r.x_m = c.Finite("x");
  r.y_m = c.Finite("y");
  r.z_m = c.Finite("z");
  r.roll_rad = c.Finite("roll");
  r.pitch_rad = c.Finite("pitch");
  r.yaw_rad = c.Finite("yaw");
  c.ExpectEnd();
  r.line = line;
  return r;
}

void SortByTime(std::vector<io::StampedPose2>* poses) {
  std::stable_sort(
      poses->begin(), poses->end(),
      [](const io::StampedPose2& a, const io::StampedPose2& b) { return a.time_s < b.time_s; });
}

// The pose nearest in time to 't' in a time-sorted, non-empty vector. Of two
// equally near poses the earlier wins, and of poses with the same timestamp
// the first in file order: metricEvaluator scans the file in order and keeps
// a candidate only when it is strictly nearer, which is the same for logs in
// time order.
const io::StampedPose2& Nearest(const std::vector<io::StampedPose2>& poses, double t) {
  const auto before_time = [](const io::StampedPose2& p, double time) { return p.time_s < time; };
  auto it = std::lower_bound(poses.begin(), poses.end(), t, before_time);
  if (it == poses.end() || (it != poses.begin() && t - std::prev(it)->time_s <= it->time_s - t)) {
    --it;
    it = std::lower_bound(poses.begin(), poses.end(), it->time_s, before_time);
  }
  return *it;
}

bool InSpan(const std::vector<io::StampedPose2>& poses, double t, double tolerance_s) {
  return !poses.empty() && t >= poses.front().time_s - tolerance_s &&
         t <= poses.back().time_s + tolerance_s;
}

struct MatchedPose {
  RelationStatus status = RelationStatus::kUsed;
  Pose2 pose;
  bool corrected = false;
  bool beyond_tolerance = false;
};

// The estimated pose at time 't' (metricEvaluator's calcSlamRelationPoint).
MatchedPose PoseAt(double t, const std::vector<io::StampedPose2>& trajectory,
                   const std::vector<io::StampedPose2>& odometry, double tolerance_s) {
  MatchedPose m;
  // metricEvaluator never gives up on a time: beyond the ends of the
  // trajectory it extrapolates from the end pose with odometry, or uses the
  // end pose, and only warns. Such a relation compares the ground truth with
  // a motion the SLAM run never estimated, so it is skipped and counted here.
  if (!InSpan(trajectory, t, tolerance_s)) {
    m.status = RelationStatus::kOutsideTrajectory;
    return m;
  }
  const io::StampedPose2& nearest = Nearest(trajectory, t);
  m.pose = nearest.pose;
  if (std::abs(nearest.time_s - t) <= tolerance_s) return m;
  if (odometry.empty()) {
    m.beyond_tolerance = true;
    return m;
  }
  // Odometry carries the nearest pose to time t:
  //   pose(t) = slam(t_n) ∘ odo(t_n)⁻¹ ∘ odo(t),
  // each odometry pose being the reading nearest to that time, however far
  // (metricEvaluator does not interpolate either). When t or t_n lies outside
  // the odometry's time span the odometry lacks that time: metricEvaluator
  // would use the end reading anyway; here the relation is skipped.
  if (!InSpan(odometry, t, tolerance_s) || !InSpan(odometry, nearest.time_s, tolerance_s)) {
    m.status = RelationStatus::kOutsideOdometry;
    return m;
  }
  const Pose2& odo_at_nearest = Nearest(odometry, nearest.time_s).pose;
  const Pose2& odo_at_t = Nearest(odometry, t).pose;
  m.pose = nearest.pose * Between(odo_at_nearest, odo_at_t);
  m.corrected = true;
  return m;
}

std::vector<io::StampedPose2> ScanRobotPoses(const RunLog& log) {
  std::vector<io::StampedPose2> poses;
  poses.reserve(log.scans.size());
  for (const LaserScan& s : log.scans) poses.push_back({s.time_s, s.pose_odom_robot});
  return poses;
}

}  // namespace

std::vector<Relation> ReadRelations(const std::string& path) {
  io::LineReader reader(path);
  std::vector<Relation> relations;
  std::string line;
  while (reader.Next(&line)) {
    const std::string_view data = StripComment(line);
    if (io::IsBlankOrComment(data)) continue;
    try {
      relations.push_back(ParseRelation(io::SplitFields(data), path, reader.line_number()));
    } catch (const InputError& e) {
      throw reader.WithTruncationNote(e);
    }
  }
  if (relations.empty()) throw InputError(path, 0, "no relations (empty file or only comments)");
  return relations;
}

TrajectoryFormat DetectTrajectoryFormat(const std::string& path) {
  io::LineReader reader(path);
  std::string line;
  while (reader.Next(&line)) {
    if (io::IsBlankOrComment(line)) continue;
    const std::vector<std::string_view> fields = io::SplitFields(line);
    double unused = 0.0;
    return io::ParseDouble(fields.front(), &unused) ? TrajectoryFormat::kTum
                                                    : TrajectoryFormat::kCarmen;
  }
  throw InputError(path, 0, "no records (empty file or only comments): not a trajectory");
}

std::vector<io::StampedPose2> ReadTrajectory(const std::string& path, TrajectoryFormat format) {
  std::vector<io::StampedPose2> poses;
  if (format == TrajectoryFormat::kTum) {
    poses = io::ReadTumTrajectory2d(path);
  } else {
    poses = ScanRobotPoses(io::ReadCarmenLog(path));
    if (poses.empty()) {
      throw InputError(path, 0,
                       "no FLASER or ROBOTLASER1 messages, so no trajectory (their robot pose "
                       "is the estimate scored)");
    }
  }
  SortByTime(&poses);
  return poses;
}

std::vector<io::StampedPose2> ReadOdometry(const std::string& path) {
  const RunLog log = io::ReadCarmenLog(path);
  std::vector<io::StampedPose2> poses;
  if (!log.odometry.empty()) {
    poses.reserve(log.odometry.size());
    for (const OdometryReading& o : log.odometry) poses.push_back({o.time_s, o.pose_odom_robot});
  } else {
    poses = ScanRobotPoses(log);
  }
  if (poses.empty()) {
    throw InputError(path, 0, "no ODOM, FLASER or ROBOTLASER1 messages, so no odometry");
  }
  SortByTime(&poses);
  return poses;
}

bool RelationsOptions::IsValid(std::string* why) const {
  auto fail = [&](const std::string& s) {
    if (why != nullptr) *why = s;
    return false;
  };
  if (!(max_time_difference_s >= 0.0) || !std::isfinite(max_time_difference_s)) {
    return fail("max_time_difference_s must be >= 0 and finite");
  }
  if (!std::isfinite(trajectory_time_offset_s)) {
    return fail("trajectory_time_offset_s must be finite");
  }
  return true;
}

const char* RelationStatusName(RelationStatus status) {
  switch (status) {
    case RelationStatus::kUsed:
      return "used";
    case RelationStatus::kOutsideTrajectory:
      return "outside_trajectory";
    case RelationStatus::kOutsideOdometry:
      return "outside_odometry";
  }
  return "?";
}

ErrorStatistics ComputeStatistics(const std::vector<double>& values) {
  ErrorStatistics s;
  s.count = static_cast<int>(values.size());
  if (values.empty()) return s;
  double sum = 0.0;
  s.min = values.front();
  s.max = values.front();
  for (double v : values) {
    sum += v;
    s.min = std::min(s.min, v);
    s.max = std::max(s.max, v);
  }
  const double n = static_cast<double>(values.size());
  s.mean = sum / n;
  if (values.size() >= 2) {
    // Two passes: the same value as metricEvaluator's sum-of-squares formula,
    // without its cancellation when the spread is small against the mean.
    double squares = 0.0;
    for (double v : values) squares += (v - s.mean) * (v - s.mean);
    s.std = std::sqrt(squares / (n - 1.0));
  }
  return s;
}

RelationsSummary EvaluateRelations(const std::vector<Relation>& relations,
                                   const std::vector<io::StampedPose2>& trajectory,
                                   const std::vector<io::StampedPose2>& odometry,
                                   const RelationsOptions& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InputError("relations options: " + why);

  std::vector<io::StampedPose2> estimate = trajectory;
  for (io::StampedPose2& p : estimate) p.time_s += options.trajectory_time_offset_s;
  SortByTime(&estimate);
  std::vector<io::StampedPose2> odo = odometry;
  SortByTime(&odo);

  RelationsSummary summary;
  summary.relations = static_cast<int>(relations.size());
  if (!estimate.empty()) {
    summary.trajectory_begin_s = estimate.front().time_s;
    summary.trajectory_end_s = estimate.back().time_s;
  }
  std::vector<double> trans, trans_sq, rot, rot_sq;
  const double tol = options.max_time_difference_s;
  for (const Relation& r : relations) {
    RelationError out;
    out.line = r.line;
    out.t1_s = r.t1_s;
    out.t2_s = r.t2_s;
    const MatchedPose m1 = PoseAt(r.t1_s, estimate, odo, tol);
    const MatchedPose m2 = PoseAt(r.t2_s, estimate, odo, tol);
    out.status = m1.status != RelationStatus::kUsed ? m1.status : m2.status;
    if (out.status == RelationStatus::kOutsideTrajectory) {
      ++summary.skipped_outside_trajectory;
    } else if (out.status == RelationStatus::kOutsideOdometry) {
      ++summary.skipped_outside_odometry;
    } else {
      // metricEvaluator subtracts the two motions component-wise (x̂ − x*, ...).
      // The paper writes δ̂ ⊖ δ*, whose translation R*ᵀ(t̂ − t*) has the same
      // length; for planar relations the rotational errors agree as well.
      const Pose2 estimated = Between(m1.pose, m2.pose);
      out.error << estimated.x - r.x_m, estimated.y - r.y_m, -r.z_m, NormalizeAngle(-r.roll_rad),
          NormalizeAngle(-r.pitch_rad), NormalizeAngle(estimated.yaw - r.yaw_rad);
      out.trans_m = out.error.head<3>().norm();
      out.rot_rad = out.error.tail<3>().norm();
      out.corrected_by_odometry = m1.corrected || m2.corrected;
      out.beyond_tolerance_uncorrected = m1.beyond_tolerance || m2.beyond_tolerance;
      ++summary.used;
      if (out.corrected_by_odometry) ++summary.corrected_by_odometry;
      if (out.beyond_tolerance_uncorrected) ++summary.beyond_tolerance_uncorrected;
      const double rot_deg = out.rot_rad * kRadToDeg;
      trans.push_back(out.trans_m);
      trans_sq.push_back(out.trans_m * out.trans_m);
      rot.push_back(rot_deg);
      rot_sq.push_back(rot_deg * rot_deg);
    }
    summary.per_relation.push_back(out);
  }
  summary.skipped = summary.skipped_outside_trajectory + summary.skipped_outside_odometry;
  summary.trans_m = ComputeStatistics(trans);
  summary.trans_sq_m2 = ComputeStatistics(trans_sq);
  summary.rot_deg = ComputeStatistics(rot);
  summary.rot_sq_deg2 = ComputeStatistics(rot_sq);
  return summary;
}

}  // namespace sightline::eval
