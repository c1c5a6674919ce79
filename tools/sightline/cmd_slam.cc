// sightline slam: RBPF occupancy-grid SLAM on a CARMEN log or run log.
#include <sys/resource.h>

#include <chrono>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "estimation/rbpf/rbpf.h"
#include "frontends/io/carmen.h"
#include "frontends/io/map_server.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "tools/sightline/command.h"
#include "tools/sightline/progress.h"

namespace sightline::cli {

namespace {

struct SlamArgs {
  std::string log;
  std::string out;
  uint64_t seed = 1;
  std::string proposal = "sampled";
  rbpf::RbpfOptions options;
};

double PeakMemoryMiB() {
  struct rusage usage {};
  getrusage(RUSAGE_SELF, &usage);
  return static_cast<double>(usage.ru_maxrss) / 1024.0;  // ru_maxrss is KiB on Linux
}

// A corrected pose for every scan of the log: the processed ones from the
// best particle's trajectory, the others by the odometry since the last
// processed scan (what Kümmerle et al.'s metricEvaluator does for poses
// that fall between processed scans).
std::vector<Pose2> CorrectedPoses(const RunLog& log, const std::vector<int>& processed_scan,
                                  const std::vector<rbpf::TrajectoryNode>& trajectory) {
  std::vector<Pose2> out(log.scans.size());
  size_t node = 0;
  Pose2 anchor_map, anchor_odom;
  bool have_anchor = false;
  for (size_t i = 0; i < log.scans.size(); ++i) {
    const Pose2& odom = log.scans[i].pose_odom_robot;
    if (node < trajectory.size() && processed_scan[node] == static_cast<int>(i)) {
      anchor_map = trajectory[node].pose;
      anchor_odom = odom;
      have_anchor = true;
      ++node;
    }
    out[i] = have_anchor ? anchor_map * Between(anchor_odom, odom) : odom;
  }
  return out;
}

int RunSlam(SlamArgs args) {
  const auto wall_start = std::chrono::steady_clock::now();
  args.options.proposal = args.proposal == "sampled" ? rbpf::RbpfOptions::Proposal::kSampled
                                                     : rbpf::RbpfOptions::Proposal::kLaplace;
  io::CarmenReadReport read_report;
  const RunLog log = io::ReadCarmenLog(args.log, {}, &read_report);
  if (log.scans.empty()) throw InputError(args.log, 0, "no laser scans (FLASER/ROBOTLASER1)");
  io::EnsureDirectory(args.out);
  const std::filesystem::path out(args.out);

  rbpf::RbpfMapper mapper(args.options, args.seed);
  std::vector<int> processed_scan;  // log scan index of each trajectory node
  io::TextWriter entropy_csv((out / "entropy.csv").string());
  entropy_csv.WriteLine(
      "time_s,scan,update,neff,resampled,map_entropy,trajectory_entropy,joint_entropy");
  ProgressBar progress("slam", static_cast<double>(log.scans.size()));
  const auto filter_start = std::chrono::steady_clock::now();
  for (size_t i = 0; i < log.scans.size(); ++i) {
    rbpf::UpdateReport r;
    try {
      r = mapper.AddScan(log.scans[i]);
    } catch (const InputError& e) {
      throw InputError(args.log, 0, "laser scan " + std::to_string(i + 1) + ": " + e.problem());
    }
    if (r.updated) {
      processed_scan.push_back(static_cast<int>(i));
      const double hm = mapper.MapEntropy(), ht = mapper.TrajectoryEntropy();
      entropy_csv.WriteLine(io::FormatDouble(log.scans[i].time_s) + "," + std::to_string(i) + "," +
                            std::to_string(mapper.num_updates()) + "," +
                            io::FormatFixed(r.neff, 3) + "," + (r.resampled ? "1" : "0") + "," +
                            io::FormatFixed(hm, 4) + "," + io::FormatFixed(ht, 4) + "," +
                            io::FormatFixed(hm + ht, 4));
    }
    progress.Update(static_cast<double>(i + 1), std::to_string(mapper.num_updates()) +
                                                    " updates, Neff " +
                                                    io::FormatFixed(mapper.Neff(), 1));
  }
  progress.Finish();
  const double filter_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - filter_start).count();
  entropy_csv.Commit();

  // Outputs of the best particle.
  const int best = mapper.BestParticleIndex();
  const std::vector<rbpf::TrajectoryNode> trajectory = mapper.Trajectory(best);
  const std::vector<Pose2> corrected = CorrectedPoses(log, processed_scan, trajectory);
  io::WriteMapServer(mapper.particles()[best].map.ToOccupancyMap(), (out / "map.yaml").string());
  std::vector<io::StampedPose2> tum;
  for (size_t i = 0; i < log.scans.size(); ++i) tum.push_back({log.scans[i].time_s, corrected[i]});
  io::WriteTumTrajectory2d(tum, (out / "trajectory.tum").string());
  std::vector<io::StampedPose2> processed_tum;
  for (const rbpf::TrajectoryNode& n : trajectory) processed_tum.push_back({n.time_s, n.pose});
  io::WriteTumTrajectory2d(processed_tum, (out / "trajectory_processed.tum").string());

  RunLog corrected_log;
  corrected_log.params = log.params;
  for (size_t i = 0; i < log.scans.size(); ++i) {
    LaserScan s = log.scans[i];
    const Pose2 robot_laser = s.pose_robot_laser();
    s.pose_odom_robot = corrected[i];
    s.pose_odom_laser = corrected[i] * robot_laser;
    // The corrected log is for relation-based evaluation: FLASER cannot
    // carry accuracy or remissions, and the evaluation does not need them.
    s.accuracy_m = 0.0;
    s.remissions.clear();
    corrected_log.Add(s);
  }
  // FLASER lines, as Kümmerle et al.'s metricEvaluator reads them; a log whose
  // scans FLASER cannot describe (non-default FOV without the PARAM, or
  // remissions) is written as ROBOTLASER1 instead.
  io::CarmenWriteOptions write_options;
  write_options.laser_format = io::CarmenWriteOptions::LaserFormat::kFlaser;
  std::string corrected_format = "FLASER", corrected_note;
  try {
    io::WriteCarmenLog(corrected_log, (out / "corrected.clf").string(), write_options);
  } catch (const InputError& e) {
    write_options.laser_format = io::CarmenWriteOptions::LaserFormat::kRobotLaser1;
    corrected_format = "ROBOTLASER1";
    corrected_note = std::string("not FLASER: ") + e.what();
    io::WriteCarmenLog(corrected_log, (out / "corrected.clf").string(), write_options);
  }

  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall_start).count();
  nlohmann::json summary{{"log", args.log},
                         {"scans", log.scans.size()},
                         {"processed_scans", processed_scan.size()},
                         {"particles", args.options.num_particles},
                         {"seed", args.seed},
                         {"threads", args.options.threads},
                         {"resamplings", mapper.num_resamplings()},
                         {"filter_time_s", filter_s},
                         {"wall_time_s", wall_s},
                         {"scans_per_second", static_cast<double>(log.scans.size()) / filter_s},
                         {"peak_memory_mib", PeakMemoryMiB()},
                         {"best_particle", best},
                         {"corrected_log_format", corrected_format},
                         {"corrected_log_note", corrected_note},
                         {"final_neff", mapper.Neff()},
                         {"map_entropy", mapper.MapEntropy()},
                         {"trajectory_entropy", mapper.TrajectoryEntropy()},
                         {"files",
                          {{"map", (out / "map.yaml").string()},
                           {"trajectory", (out / "trajectory.tum").string()},
                           {"corrected_log", (out / "corrected.clf").string()},
                           {"entropy", (out / "entropy.csv").string()}}}};
  io::TextWriter json((out / "summary.json").string());
  json.Write(summary.dump(2) + "\n");
  json.Commit();
  std::cout << summary.dump(2) << std::endl;
  return kExitOk;
}

}  // namespace

void AddSlamCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<SlamArgs>();
  CLI::App* sub = AddCommand(app, "slam",
                             "RBPF occupancy-grid SLAM (improved proposal, selective resampling) "
                             "on a CARMEN log or run log",
                             selected, [args]() { return RunSlam(*args); });
  rbpf::RbpfOptions& o = args->options;
  sub->add_option("--log", args->log, "CARMEN log or run log (.gz ok)")
      ->required()
      ->check(CLI::ExistingFile);
  sub->add_option("--out", args->out, "output directory")->required();
  sub->add_option("--particles", o.num_particles, "number of particles")->capture_default_str();
  sub->add_option("--seed", args->seed, "random seed")->capture_default_str();
  sub->add_option("--threads", o.threads,
                  "worker threads, 0 = all cores (results do not depend on it)")
      ->capture_default_str();
  sub->add_option("--resolution", o.grid.resolution_m, "grid cell size, m")->capture_default_str();
  sub->add_option("--linear-update", o.linear_update_m, "update after this much travel, m")
      ->capture_default_str();
  sub->add_option("--angular-update", o.angular_update_rad, "or this much rotation, rad")
      ->capture_default_str();
  sub->add_option("--resample-threshold", o.resample_threshold,
                  "resample when Neff < this fraction of the particles")
      ->capture_default_str();
  sub->add_option("--proposal", args->proposal,
                  "laplace (Gaussian at the MAP pose with the odometry prior) or sampled "
                  "(Grisetti 2007's K poses around the match)")
      ->check(CLI::IsMember({"laplace", "sampled"}))
      ->capture_default_str();
  sub->add_option("--proposal-information-scale", o.proposal_information_scale,
                  "laplace proposal: scan information per beam, x 1/likelihood-sigma^2")
      ->capture_default_str();
  sub->add_option("--motion-alphas", o.motion_alphas,
                  "odometry noise alpha1..alpha4 (Probabilistic Robotics Table 5.6)")
      ->capture_default_str();
  sub->add_option("--wide-search", o.matcher.wide_search_m,
                  "re-localization search radius when a match fails, m (0 disables)")
      ->capture_default_str();
  sub->add_option("--proposal-range", o.proposal_linear_range_m,
                  "improved proposal: +- range of the sampled poses around the match, m")
      ->capture_default_str();
  sub->add_option("--proposal-angular-range", o.proposal_angular_range_rad,
                  "improved proposal: +- heading range, rad")
      ->capture_default_str();
  sub->add_option("--observation-gain", o.observation_gain,
                  "weights use log-likelihood / (gain * particles) (GMapping's ogain)")
      ->capture_default_str();
  sub->add_option("--score-sigma", o.matcher.score_sigma_m, "scan-match score sigma, m")
      ->capture_default_str();
  sub->add_option("--likelihood-sigma", o.matcher.likelihood_sigma_m, "scan likelihood sigma, m")
      ->capture_default_str();
  sub->add_option("--max-range", o.grid.max_integration_range_m,
                  "integrate beams up to this range, m")
      ->capture_default_str();
}

}  // namespace sightline::cli
