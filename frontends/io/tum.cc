// TUM RGB-D trajectories (Sturm et al., "A Benchmark for the Evaluation of
// RGB-D SLAM Systems", IROS 2012; file format page of the TUM RGB-D benchmark):
// "timestamp tx ty tz qx qy qz qw" per line, the translation and the unit
// quaternion of the sensor pose in the world frame, '#' comments. evo reads
// the same layout (evo_traj tum).
#include "frontends/io/tum.h"

#include <cmath>
#include <string_view>

#include "frontends/io/text_io.h"

namespace sightline::io {

namespace {

constexpr size_t kFieldsPerPose = 8;
// Quaternions in text files are rounded; anything further from unit norm
// than this is a wrong value (or a wxyz / xyzw mix-up), not rounding.
constexpr double kQuaternionNormTolerance = 1e-3;

StampedPose ParsePose(const std::vector<std::string_view>& fields, const std::string& path,
                      int line) {
  FieldCursor c(fields, path, line, "TUM pose", 0);
  if (fields.size() != kFieldsPerPose) {
    c.Fail("expected 8 fields (timestamp x y z qx qy qz qw), found " +
           std::to_string(fields.size()) +
           (fields.size() < kFieldsPerPose ? " (truncated line?)" : ""));
  }
  StampedPose p;
  p.time_s = c.Finite("timestamp");
  const TranslationQuaternion tq = ReadTranslationQuaternion(c, kQuaternionNormTolerance);
  c.ExpectEnd();
  p.pose = MakePose3(tq.translation, tq.rotation);
  return p;
}

}  // namespace

std::vector<StampedPose> ReadTumTrajectory(const std::string& path) {
  LineReader reader(path);
  std::vector<StampedPose> poses;
  int previous_line = 0;
  std::string line;
  while (reader.Next(&line)) {
    if (IsBlankOrComment(line)) continue;
    StampedPose p;
    try {
      p = ParsePose(SplitFields(line), path, reader.line_number());
    } catch (const InputError& e) {
      throw reader.WithTruncationNote(e);
    }
    if (!poses.empty() && p.time_s < poses.back().time_s) {
      reader.Fail("TUM pose: timestamp " + FormatDouble(p.time_s) + " is before " +
                  FormatDouble(poses.back().time_s) + " on line " + std::to_string(previous_line) +
                  " (timestamps must not decrease)");
    }
    previous_line = reader.line_number();
    poses.push_back(p);
  }
  if (poses.empty()) throw InputError(path, 0, "no poses (empty file or only comments)");
  return poses;
}

void WriteTumTrajectory(const std::vector<StampedPose>& poses, const std::string& path) {
  const auto fail = [&](size_t i, const std::string& problem) {
    throw InputError(path, 0, "cannot write pose " + std::to_string(i) + ": " + problem);
  };
  if (poses.empty())
    throw InputError(path, 0, "cannot write: no poses (the file would not read back)");
  TextWriter out(path);
  out.WriteLine("# timestamp x y z qx qy qz qw");
  std::string line;
  for (size_t i = 0; i < poses.size(); ++i) {
    const StampedPose& p = poses[i];
    if (!std::isfinite(p.time_s) || !IsFinite(p.pose)) fail(i, "not finite");
    if (i > 0 && p.time_s < poses[i - 1].time_s) fail(i, "timestamp goes backwards");
    const Eigen::Matrix3d r = p.pose.linear();
    if (!(r.transpose() * r - Eigen::Matrix3d::Identity()).isZero(1e-6)) {
      fail(i, "rotation is not orthonormal");
    }
    line = FormatDouble(p.time_s);
    for (double v : TranslationQuaternionFields(p.pose)) {
      line += ' ';
      line += FormatDouble(v);
    }
    out.WriteLine(line);
  }
  out.Commit();
}

void WriteTumTrajectory2d(const std::vector<StampedPose2>& poses, const std::string& path) {
  std::vector<StampedPose> lifted;
  lifted.reserve(poses.size());
  for (const StampedPose2& p : poses) lifted.push_back({p.time_s, Pose3FromPose2(p.pose)});
  WriteTumTrajectory(lifted, path);
}

// Projects each pose onto the plane (Pose2FromPose3): z, roll and pitch are
// dropped, as evo does for its 2D plots.
std::vector<StampedPose2> ReadTumTrajectory2d(const std::string& path) {
  const std::vector<StampedPose> poses = ReadTumTrajectory(path);
  std::vector<StampedPose2> out;
  out.reserve(poses.size());
  for (const StampedPose& p : poses) out.push_back({p.time_s, Pose2FromPose3(p.pose)});
  return out;
}

}  // namespace sightline::io
