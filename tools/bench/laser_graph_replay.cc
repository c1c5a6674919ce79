// Offline evaluation of the laser pose-graph back end (estimation/laser_graph)
// on finished `sightline explore` runs, without running them again.
//
//   laser_graph_replay --world W [--up-to-m D] [--closures] [--visits K] RUN_DIR...
//
// (--closures also prints each accepted novel closure: where its ends lie
// along the true path, their errors before and after, and how far its
// measurement is off the truth. --visits K: earlier visits searched per
// attempt, default LaserGraphOptions' (3), as explore's --laser-graph-visits.
// Variant flags for experiments:
// --keep-agreed, --min-support N, --uniform, --sequential-from-matcher,
// --sequential-scale S, --info-scale S, --loop-sigma-m M, --loop-sigma-rad R,
// --novel-chi2 C.)
//
// A run directory holds trajectory_true.tum (the truth at every control
// step) and trajectory_estimated.tum (the best particle's trajectory at its
// filter updates), but not the scans. They are simulated again at the true
// pose of each filter update with the world's laser (a fresh noise stream
// seeded by the run's seed, so the scans are not the run's own but have the
// same geometry; the 'before' figures are computed from these scans too, so
// before and after compare like with like, and the run's own map error from
// summary.json is printed next to them). With --up-to-m, only the part of the
// run up to that true distance is used (the final best particle's ancestry
// there, which is a little better than what the filter believed at the time).
// Prints one JSON object per run. It runs the graph without its camera stage
// (laser_graph::CameraSource); `sightline backend` runs explore's whole back
// end on runs saved with `explore --save-log`, with the run's own scans.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "estimation/geometry/error.h"
#include "estimation/geometry/random.h"
#include "estimation/geometry/statistics.h"
#include "estimation/laser_graph/laser_graph.h"
#include "estimation/rbpf/rbpf.h"
#include "exploration/explorer/exploration_loop.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "frontends/sim/simulator.h"
#include "tools/sightline/explore_setup.h"

namespace sl = sightline;

namespace {

// RMS position error after the best rigid alignment (2D Kabsch).
double AlignedRms(const std::vector<sl::Pose2>& a, const std::vector<sl::Pose2>& truth) {
  if (a.empty()) return 0.0;
  Eigen::Vector2d ma = Eigen::Vector2d::Zero(), mt = Eigen::Vector2d::Zero();
  for (size_t k = 0; k < a.size(); ++k) {
    ma += a[k].translation();
    mt += truth[k].translation();
  }
  ma /= a.size();
  mt /= a.size();
  Eigen::Matrix2d h = Eigen::Matrix2d::Zero();
  for (size_t k = 0; k < a.size(); ++k)
    h += (a[k].translation() - ma) * (truth[k].translation() - mt).transpose();
  const double th = std::atan2(h(0, 1) - h(1, 0), h(0, 0) + h(1, 1));
  const Eigen::Matrix2d r = Eigen::Rotation2Dd(th).toRotationMatrix();
  double sum = 0.0;
  for (size_t k = 0; k < a.size(); ++k)
    sum += (r * (a[k].translation() - ma) + mt - truth[k].translation()).squaredNorm();
  return std::sqrt(sum / a.size());
}

double Rms(const std::vector<sl::Pose2>& a, const std::vector<sl::Pose2>& truth) {
  double sum = 0.0;
  for (size_t k = 0; k < a.size(); ++k)
    sum += (a[k].translation() - truth[k].translation()).squaredNorm();
  return a.empty() ? 0.0 : std::sqrt(sum / a.size());
}

double MaxError(const std::vector<sl::Pose2>& a, const std::vector<sl::Pose2>& truth) {
  double m = 0.0;
  for (size_t k = 0; k < a.size(); ++k)
    m = std::max(m, (a[k].translation() - truth[k].translation()).norm());
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  std::string world_file;
  double up_to_m = std::numeric_limits<double>::infinity();
  double sequential_scale = 1.0;  // multiplies the sequential edges' sigmas
  bool from_matcher = false, uniform = false, print_closures = false, keep_agreed = false;
  int min_support = -1;  // -1: default
  int visits = sl::laser_graph::LaserGraphOptions{}.max_visits_per_attempt;
  double info_scale = 0.0, loop_sigma_rad = 0.0, loop_sigma_m = 0.0,
         novel_chi2 = 0.0;  // 0: default
  std::vector<std::string> runs;
  const char* usage =
      "usage: laser_graph_replay --world W [--up-to-m D] [--closures] [--visits K] RUN_DIR...\n";
  // A flag's value, or a usage error naming the flag.
  int arg = 1;
  const auto value = [&](const std::string& flag) -> double {
    double v = std::numeric_limits<double>::quiet_NaN();
    size_t used = 0;
    try {
      if (arg + 1 < argc) v = std::stod(argv[arg + 1], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (arg + 1 >= argc || used == 0 || argv[arg + 1][used] != '\0' || !std::isfinite(v)) {
      throw std::invalid_argument(
          flag + " needs a finite number" +
          (arg + 1 < argc ? std::string(", not '") + argv[arg + 1] + "'" : ""));
    }
    ++arg;
    return v;
  };
  // A flag's whole-number value of at least 'min', or a usage error.
  const auto integer = [&](const std::string& flag, int min) {
    const double v = value(flag);
    if (v < min || v != std::floor(v)) {
      throw std::invalid_argument(flag + " needs an integer >= " + std::to_string(min));
    }
    return static_cast<int>(v);
  };
  try {
    for (; arg < argc; ++arg) {
      const std::string a = argv[arg];
      if (a == "--world") {
        if (arg + 1 >= argc) throw std::invalid_argument("--world needs a world file");
        world_file = argv[++arg];
      } else if (a == "--sequential-scale") {
        sequential_scale = value(a);
      } else if (a == "--info-scale") {
        info_scale = value(a);
      } else if (a == "--loop-sigma-m") {
        loop_sigma_m = value(a);
      } else if (a == "--visits") {
        visits = integer(a, 1);
      } else if (a == "--min-support") {
        min_support = integer(a, 0);
      } else if (a == "--keep-agreed") {
        keep_agreed = true;
      } else if (a == "--closures") {
        print_closures = true;
      } else if (a == "--uniform") {
        uniform = true;
      } else if (a == "--sequential-from-matcher") {
        from_matcher = true;
      } else if (a == "--novel-chi2") {
        novel_chi2 = value(a);
      } else if (a == "--loop-sigma-rad") {
        loop_sigma_rad = value(a);
      } else if (a == "--up-to-m") {
        up_to_m = value(a);
      } else if (a.rfind("--", 0) == 0) {
        throw std::invalid_argument("unknown option " + a);
      } else {
        runs.push_back(a);
      }
    }
  } catch (const std::invalid_argument& e) {
    std::cerr << "laser_graph_replay: " << e.what() << "\n" << usage;
    return 2;
  }
  if (world_file.empty() || runs.empty()) {
    std::cerr << usage;
    return 2;
  }
  try {
    const sl::World world = sl::io::ReadWorldFile(world_file);
    const sl::exploration::TruthScorer scorer(world);
    const sl::rbpf::RbpfOptions rbpf;  // the grid and matcher explore uses
    for (const std::string& dir : runs) {
      std::ifstream sin(dir + "/summary.json");
      if (!sin) {
        std::cerr << "laser_graph_replay: " << dir
                  << ": no summary.json (an unfinished run?), skipped\n";
        continue;
      }
      const nlohmann::json summary = nlohmann::json::parse(sin);
      const std::vector<sl::io::StampedPose2> truth =
          sl::io::ReadTumTrajectory2d(dir + "/trajectory_true.tum");
      const std::vector<sl::io::StampedPose2> est =
          sl::io::ReadTumTrajectory2d(dir + "/trajectory_estimated.tum");
      // Truth by time (control steps), and the true distance at each.
      std::map<double, std::pair<sl::Pose2, double>> by_time;
      double along = 0.0;
      for (size_t i = 0; i < truth.size(); ++i) {
        if (i > 0) along += (truth[i].pose.translation() - truth[i - 1].pose.translation()).norm();
        by_time[truth[i].time_s] = {truth[i].pose, along};
      }
      sl::Rng rng(1000003u * summary["seed"].get<uint64_t>() + 17u);
      std::vector<sl::LaserScan> scans;
      std::vector<sl::Pose2> poses, true_poses;
      std::vector<double> times, alongs;
      for (const sl::io::StampedPose2& p : est) {
        auto it = by_time.lower_bound(p.time_s - 1e-6);
        if (it == by_time.end() || std::abs(it->first - p.time_s) > 1e-6) continue;
        if (it->second.second > up_to_m) break;
        scans.push_back(
            sl::sim::SimulateScanAt(world, it->second.first, it->second.first, p.time_s, &rng));
        poses.push_back(p.pose);
        true_poses.push_back(it->second.first);
        times.push_back(p.time_s);
        alongs.push_back(it->second.second);
      }
      std::vector<sl::laser_graph::Keyframe> kf;
      for (size_t k = 0; k < scans.size(); ++k) kf.push_back({times[k], poses[k], &scans[k]});
      sl::laser_graph::LaserGraphOptions lg;
      // The scans simulated here carry the true pose as their odometry: the
      // slip test would compare the filter with the truth, so it is off.
      lg.slip_gate_chi2 = 0.0;
      lg.matcher = rbpf.matcher;
      lg.threads = 1;
      if (info_scale > 0) lg.sequential_information_scale = info_scale;
      if (loop_sigma_rad > 0) lg.loop_sigma_rad = loop_sigma_rad;
      if (loop_sigma_m > 0) lg.loop_sigma_m = loop_sigma_m;
      if (novel_chi2 > 0) lg.min_novel_chi2 = novel_chi2;
      lg.sequential_from_matcher = from_matcher;
      lg.reconsider_agreed = !keep_agreed;
      if (min_support >= 0) lg.min_novel_support = min_support;
      lg.max_visits_per_attempt = visits;
      if (uniform) lg.sequential = sl::laser_graph::LaserGraphOptions::Sequential::kUniform;
      lg.sequential_sigma_m *= sequential_scale;
      lg.sequential_sigma_per_m *= sequential_scale;
      lg.sequential_sigma_rad *= sequential_scale;
      lg.sequential_sigma_rad_per_m *= sequential_scale;
      lg.sequential_sigma_rad_per_rad *= sequential_scale;
      const sl::laser_graph::LaserGraphResult g =
          sl::laser_graph::SmoothLaserGraph(kf, rbpf.grid, lg);
      // Accepted novel closures that are wrong by the truth (more than 10 cm or
      // 0.02 rad off the true relative pose).
      int wrong = 0;
      double worst = 0.0;
      std::vector<double> errs, yaws;
      for (const sl::laser_graph::LoopClosure& c : g.closures) {
        if (!c.accepted || !c.novel) continue;
        const sl::Pose2 t = sl::Between(true_poses[c.from], true_poses[c.to]);
        const sl::Pose2 d = sl::Between(t, c.measurement);
        worst = std::max(worst, d.translation().norm());
        errs.push_back(d.translation().norm());
        yaws.push_back(std::abs(d.yaw));
        wrong += d.translation().norm() > 0.1 || std::abs(d.yaw) > 0.02 ? 1 : 0;
        if (print_closures) {
          std::cout
              << nlohmann::
                     json{{"from_m", alongs[c.from]},
                          {"to_m", alongs[c.to]},
                          {"from_error_m",
                           (poses[c.from].translation() - true_poses[c.from].translation()).norm()},
                          {"to_error_m",
                           (poses[c.to].translation() - true_poses[c.to].translation()).norm()},
                          {"from_error_after_m",
                           (g.poses[c.from].translation() - true_poses[c.from].translation())
                               .norm()},
                          {"to_error_after_m",
                           (g.poses[c.to].translation() - true_poses[c.to].translation()).norm()},
                          {"measurement_error_m", d.translation().norm()},
                          {"measurement_error_rad", d.yaw},
                          {"correction_m", c.correction_m},
                          {"initial_chi2", c.initial_chi2},
                          {"chi2", c.chi2}}
                         .dump()
              << "\n";
        }
      }
      sl::exploration::GroundTruthScore before, after;
      scorer.ScoreMap(sl::laser_graph::RenderMap(kf, poses, rbpf.grid), &before);
      scorer.ScoreMap(sl::laser_graph::RenderMap(kf, g.poses, rbpf.grid), &after);
      nlohmann::json out{
          {"run", dir},
          {"strategy", summary["strategy"]},
          {"seed", summary["seed"]},
          {"distance_m", summary["distance_m"]},
          {"up_to_m", std::isfinite(up_to_m) ? nlohmann::json(up_to_m) : nlohmann::json(nullptr)},
          {"keyframes", kf.size()},
          {"run_map_error", summary["map_error"]},
          {"map_error_before", before.map_error},
          {"map_error_after", after.map_error},
          {"explored_before", before.explored_fraction},
          {"explored_after", after.explored_fraction},
          {"max_pose_error_before_m", MaxError(poses, true_poses)},
          {"max_pose_error_after_m", MaxError(g.poses, true_poses)},
          {"rms_before_m", Rms(poses, true_poses)},
          {"rms_after_m", Rms(g.poses, true_poses)},
          {"aligned_rms_before_m", AlignedRms(poses, true_poses)},
          {"aligned_rms_after_m", AlignedRms(g.poses, true_poses)},
          {"visits_per_attempt", lg.max_visits_per_attempt},
          {"wrong_accepted", wrong},
          {"median_accepted_error_m", sl::Median(errs)},
          {"median_accepted_error_rad", sl::Median(yaws)},
          {"worst_accepted_error_m", worst},
          {"seconds", g.seconds},
          {"solve",
           {{"termination", g.solve.termination},
            {"iterations", g.solve.iterations},
            {"initial_cost", g.solve.initial_cost},
            {"final_cost", g.solve.final_cost}}}};
      out.update(sl::cli::LaserGraphCounts(g));
      std::cout << out.dump() << std::endl;
    }
  } catch (const std::exception& e) {
    std::cerr << "laser_graph_replay: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
