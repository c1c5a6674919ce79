// sightline eval relations: scores an estimated trajectory with the relation
// metric of Kümmerle et al. 2009 (tools/eval/relations.h). Prints a JSON
// object on stdout and a one-line summary on stderr.
#include <cmath>
#include <cstdio>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "frontends/io/text_io.h"
#include "tools/eval/relations.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

struct EvalRelationsArgs {
  std::string trajectory;
  std::string trajectory_format = "auto";
  std::string relations;
  std::string odometry;
  double time_offset_s = 0.0;
  std::string per_relation_csv;
};

nlohmann::json StatisticsJson(const eval::ErrorStatistics& s) {
  if (s.count == 0) {
    return {{"mean", nullptr}, {"std", nullptr}, {"min", nullptr}, {"max", nullptr}, {"count", 0}};
  }
  return {{"mean", s.mean}, {"std", s.std}, {"min", s.min}, {"max", s.max}, {"count", s.count}};
}

std::string Fixed(double v, int decimals) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.*f", decimals, v);
  return buf;
}

void WritePerRelationCsv(const eval::RelationsSummary& summary, const std::string& path) {
  io::TextWriter out(path);
  out.WriteLine("line,t1_s,t2_s,status,trans_m,rot_deg,corrected_by_odometry");
  for (const eval::RelationError& r : summary.per_relation) {
    std::string row = std::to_string(r.line) + "," + io::FormatDouble(r.t1_s) + "," +
                      io::FormatDouble(r.t2_s) + "," + eval::RelationStatusName(r.status);
    if (r.status == eval::RelationStatus::kUsed) {
      row += "," + io::FormatDouble(r.trans_m) + "," + io::FormatDouble(r.rot_rad * 180.0 / M_PI) +
             "," + (r.corrected_by_odometry ? "1" : "0");
    } else {
      row += ",,,";
    }
    out.WriteLine(row);
  }
  out.Commit();
}

int RunEvalRelations(const EvalRelationsArgs& args) {
  eval::TrajectoryFormat format = eval::TrajectoryFormat::kTum;
  if (args.trajectory_format == "auto") {
    format = eval::DetectTrajectoryFormat(args.trajectory);
  } else if (args.trajectory_format == "carmen") {
    format = eval::TrajectoryFormat::kCarmen;
  }
  const std::vector<io::StampedPose2> trajectory = eval::ReadTrajectory(args.trajectory, format);
  const std::vector<eval::Relation> relations = eval::ReadRelations(args.relations);
  std::vector<io::StampedPose2> odometry;
  if (!args.odometry.empty()) odometry = eval::ReadOdometry(args.odometry);

  eval::RelationsOptions options;
  options.trajectory_time_offset_s = args.time_offset_s;
  const eval::RelationsSummary s =
      eval::EvaluateRelations(relations, trajectory, odometry, options);
  if (s.used == 0) {
    throw InputError(args.relations, 0,
                     "none of the " + std::to_string(s.relations) +
                         " relations could be matched: the trajectory spans [" +
                         io::FormatDouble(s.trajectory_begin_s) + ", " +
                         io::FormatDouble(s.trajectory_end_s) + "] s after --time-offset " +
                         io::FormatDouble(args.time_offset_s) + " (" +
                         std::to_string(s.skipped_outside_trajectory) + " outside it, " +
                         std::to_string(s.skipped_outside_odometry) +
                         " outside the odometry); wrong time base?");
  }
  if (!args.per_relation_csv.empty()) WritePerRelationCsv(s, args.per_relation_csv);

  const nlohmann::json j{
      {"trajectory", args.trajectory},
      {"relations_file", args.relations},
      {"relations", s.relations},
      {"used", s.used},
      {"skipped", s.skipped},
      {"skipped_outside_trajectory", s.skipped_outside_trajectory},
      {"skipped_outside_odometry", s.skipped_outside_odometry},
      {"corrected_by_odometry", s.corrected_by_odometry},
      {"beyond_tolerance_uncorrected", s.beyond_tolerance_uncorrected},
      {"trajectory_span_s", {s.trajectory_begin_s, s.trajectory_end_s}},
      {"trans_m", StatisticsJson(s.trans_m)},
      {"trans_sq_m2", StatisticsJson(s.trans_sq_m2)},
      {"rot_deg", StatisticsJson(s.rot_deg)},
      {"rot_sq_deg2", StatisticsJson(s.rot_sq_deg2)},
  };
  std::cout << j.dump(2) << "\n";

  std::cerr << "translational " << Fixed(s.trans_m.mean, 3) << " ± " << Fixed(s.trans_m.std, 3)
            << " m (max " << Fixed(s.trans_m.max, 3) << "), rotational " << Fixed(s.rot_deg.mean, 2)
            << " ± " << Fixed(s.rot_deg.std, 2) << " deg (max " << Fixed(s.rot_deg.max, 2)
            << ") over " << s.used << "/" << s.relations << " relations; " << s.skipped
            << " skipped, " << s.corrected_by_odometry << " corrected by odometry\n";
  if (s.skipped > 0) {
    std::cerr << "sightline eval relations: warning: " << s.skipped_outside_trajectory
              << " relations lie outside the trajectory's time span and "
              << s.skipped_outside_odometry
              << " need odometry at times the odometry log does not cover; they are skipped\n";
  }
  if (s.beyond_tolerance_uncorrected > 0) {
    std::cerr << "sightline eval relations: warning: " << s.beyond_tolerance_uncorrected
              << " relations use a pose more than "
              << io::FormatDouble(options.max_time_difference_s)
              << " s from the relation time as it is; give --odometry to correct them\n";
  }
  return kExitOk;
}

}  // namespace

void AddEvalCommand(CLI::App* app, CommandRunner* selected) {
  CLI::App* eval = app->add_subcommand("eval", "accuracy metrics");
  eval->require_subcommand(1);

  auto args = std::make_shared<EvalRelationsArgs>();
  CLI::App* rel = AddCommand(eval, "relations",
                             "Kümmerle et al. 2009 relation metric, as metricEvaluator computes it",
                             selected, [args]() { return RunEvalRelations(*args); });
  rel->add_option("--trajectory", args->trajectory,
                  "estimated trajectory: TUM file, or CARMEN log whose FLASER/ROBOTLASER1 "
                  "robot poses are the estimate (.gz ok)")
      ->required();
  rel->add_option("--trajectory-format", args->trajectory_format,
                  "auto (from the first record), tum or carmen")
      ->check(CLI::IsMember({"auto", "tum", "carmen"}));
  rel->add_option("--relations", args->relations, "relations file (t1 t2 x y z roll pitch yaw)")
      ->required();
  rel->add_option("--odometry", args->odometry,
                  "raw CARMEN log: ODOM lines, or the laser messages' odometry fields; moves "
                  "poses more than 0.1 s from a relation time to that time");
  rel->add_option("--time-offset", args->time_offset_s,
                  "seconds added to the trajectory's timestamps (not the odometry's)");
  rel->add_option("--per-relation", args->per_relation_csv,
                  "CSV with one row per relation (line, times, status, errors)");
}

}  // namespace sightline::cli
