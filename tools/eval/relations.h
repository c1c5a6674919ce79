// The relation-based SLAM accuracy metric of Kümmerle, Steder, Dornhege,
// Ruhnke, Grisetti, Stachniss and Kleiner, "On measuring the accuracy of SLAM
// algorithms", Autonomous Robots 27(4):387-407, 2009.
//
// A relation (t1, t2, δ*) is a ground-truth motion of the robot from its pose
// at t1 to its pose at t2, in the frame of the t1 pose. The estimated motion is
// δ̂ = T(t1)⁻¹ T(t2), the error vector
//   e = (x̂ − x*, ŷ − y*, ẑ − z*, Δroll, Δpitch, Δyaw), angles normalised,
// the translational error |(e_x, e_y, e_z)| and the rotational error
// |(Δroll, Δpitch, Δyaw)|, which is |Δyaw| for planar relations. The score is
// relative (RPE-like): it needs no global alignment of the trajectory.
//
// The choices the paper leaves open follow the authors' metricEvaluator tool
// (AIRLab-POLIMI/predictivebenchmarking, metricEvaluator/metricEvaluator.cpp,
// statistics.h, logutil.cpp; read, not copied: CC BY-NC-SA 3.0). Where this
// code differs, the comment at the definition says so.
#ifndef SIGHTLINE_TOOLS_EVAL_RELATIONS_H_
#define SIGHTLINE_TOOLS_EVAL_RELATIONS_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "frontends/io/tum.h"

namespace sightline::eval {

// One line "t1 t2 x y z roll pitch yaw" of a relations file (metres, radians).
struct Relation {
  double t1_s = 0.0;
  double t2_s = 0.0;
  double x_m = 0.0;
  double y_m = 0.0;
  double z_m = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
  double yaw_rad = 0.0;
  int line = 0;  // 1-based line in the file, 0 for relations built in code
};

// '#' starts a comment (anywhere on a line); blank lines are skipped. Throws
// InputError naming file:line for a line without exactly 8 fields or with a
// field that is not a finite number, and for a file without relations.
std::vector<Relation> ReadRelations(const std::string& path);

enum class TrajectoryFormat { kTum, kCarmen };

// From the content: a first record that starts with a number is TUM, one that
// starts with a word (FLASER, PARAM, ...) is CARMEN. Throws InputError for a
// file without records.
TrajectoryFormat DetectTrajectoryFormat(const std::string& path);

// The estimated trajectory, in time order (ties keep file order).
//  - TUM: every pose, projected onto the plane (io::ReadTumTrajectory2d).
//  - CARMEN: the robot pose of every FLASER / ROBOTLASER1 message (in FLASER
//    the second pose triple, "odom_x odom_y odom_theta"), which is what SLAM
//    output logs correct and what metricEvaluator reads. For ROBOTLASER1 the
//    laser pose would be off by the laser's mounting, so it is not used. ODOM
//    and TRUEPOS lines are ignored (TRUEPOS is ground truth, not an estimate).
// Throws InputError when the file holds no poses.
std::vector<io::StampedPose2> ReadTrajectory(const std::string& path, TrajectoryFormat format);

// Raw odometry from a CARMEN log, in time order: the ODOM lines when there is
// at least one, otherwise the odometry fields of the laser messages (as
// metricEvaluator does for logs like mit-csail.clf, which have no ODOM lines).
// Throws InputError when the log holds neither.
std::vector<io::StampedPose2> ReadOdometry(const std::string& path);

struct RelationsOptions {
  // A relation time is matched to the estimated pose nearest in time; if that
  // pose is farther than this, it is moved to the relation time with odometry.
  // metricEvaluator's g_MaxTimeRelationToSlam (0.1 s, accepted when <=).
  double max_time_difference_s = 0.1;
  // Added to every trajectory timestamp before matching (for trajectories
  // written in log-relative time). The odometry must already be in the
  // relations' time base: raw logs are.
  double trajectory_time_offset_s = 0.0;

  bool IsValid(std::string* why) const;
};

enum class RelationStatus {
  kUsed,
  // t1 or t2 lies outside the trajectory's time span widened by
  // max_time_difference_s on both ends.
  kOutsideTrajectory,
  // A time needed odometry correction, but it or the time of its nearest pose
  // lies outside the odometry's time span (widened the same way).
  kOutsideOdometry,
};
// "used", "outside_trajectory", "outside_odometry".
const char* RelationStatusName(RelationStatus status);

struct RelationError {
  int line = 0;
  double t1_s = 0.0;
  double t2_s = 0.0;
  RelationStatus status = RelationStatus::kUsed;
  // The rest is set only for used relations.
  Eigen::Matrix<double, 6, 1> error = Eigen::Matrix<double, 6, 1>::Zero();  // e, see top
  double trans_m = 0.0;
  double rot_rad = 0.0;
  bool corrected_by_odometry = false;  // at least one end was moved with odometry
  // At least one end is more than max_time_difference_s from its nearest
  // pose, and no odometry was given to correct it: the nearest pose is used
  // as it is (as metricEvaluator does, with a warning).
  bool beyond_tolerance_uncorrected = false;
};

struct ErrorStatistics {
  // Sample standard deviation (divides by n − 1, as metricEvaluator's
  // Statistics<T>::getStandardDeviation does); 0 when count < 2. All fields
  // are 0 when count == 0.
  double mean = 0.0;
  double std = 0.0;
  double min = 0.0;
  double max = 0.0;
  int count = 0;
};
ErrorStatistics ComputeStatistics(const std::vector<double>& values);

struct RelationsSummary {
  // Over the used relations. Rotations in degrees, as papers quote them.
  ErrorStatistics trans_m;
  ErrorStatistics trans_sq_m2;  // metricEvaluator -q: eᵀWe without the root
  ErrorStatistics rot_deg;
  ErrorStatistics rot_sq_deg2;

  int relations = 0;
  int used = 0;
  int skipped = 0;  // = skipped_outside_trajectory + skipped_outside_odometry
  int skipped_outside_trajectory = 0;
  int skipped_outside_odometry = 0;
  int corrected_by_odometry = 0;         // used relations, see RelationError
  int beyond_tolerance_uncorrected = 0;  // used relations, see RelationError

  // The trajectory's time span after the offset (0, 0 for an empty one).
  double trajectory_begin_s = 0.0;
  double trajectory_end_s = 0.0;

  std::vector<RelationError> per_relation;  // in the order of the relations
};

// Scores 'trajectory' against 'relations'. 'odometry' may be empty (no
// correction). Throws InputError when 'options' is invalid.
RelationsSummary EvaluateRelations(const std::vector<Relation>& relations,
                                   const std::vector<io::StampedPose2>& trajectory,
                                   const std::vector<io::StampedPose2>& odometry,
                                   const RelationsOptions& options = {});

}  // namespace sightline::eval

#endif  // SIGHTLINE_TOOLS_EVAL_RELATIONS_H_
