// sightline explore: the online exploration loop in simulation (issue #6):
// simulator -> RBPF + camera EKF -> strategy -> path -> simulator, through the
// same Explorer API a robot driver uses (exploration/explorer/explorer.h).
#include <algorithm>
#include <cmath>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>

#include "estimation/laser_graph/laser_graph.h"
#include "exploration/explorer/exploration_loop.h"
#include "frontends/io/carmen.h"
#include "frontends/io/map_server.h"
#include "frontends/io/text_io.h"
#include "frontends/io/tum.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/backend.h"
#include "tools/sightline/command.h"
#include "tools/sightline/explore_setup.h"
#include "tools/sightline/progress.h"

namespace sightline::cli {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void OnSigint(int) { g_stop.store(true); }

struct ExploreArgs {
  std::string world;
  std::string out;
  uint64_t seed = 1;
  double laser_range_m = 0.0;  // 0: the world's
  double odometry_noise_scale = 1.0;
  double alpha = std::numeric_limits<double>::quiet_NaN();  // NaN: the strategy's default
  std::string proposal = "laplace";
  std::string ekf_motion = "fix";
  std::string camera_fixes = "off";
  bool laser_graph = true;
  double laser_graph_at_m = 0.0;  // > 0: also the back end on the run up to this distance
  int laser_graph_visits = laser_graph::LaserGraphOptions{}.max_visits_per_attempt;
  bool save_log = false;
  bool laser_graph_cameras = true;
  exploration::ExplorerOptions options;
  exploration::LoopOptions loop;
};

std::string Csv(const std::string& s) {
  if (s.find_first_of(",\"") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

int RunExplore(ExploreArgs args) {
  World world = io::ReadWorldFile(args.world);
  ApplySensorOverrides(args.laser_range_m, args.odometry_noise_scale, &world, &args.options);
  io::EnsureDirectory(args.out);
  const std::filesystem::path out(args.out);

  // Filters configured from the world's sensor models.
  exploration::ExplorerOptions& o = args.options;
  ConfigureExplorerForWorld(world, &o);
  o.strategy.alpha =
      std::isnan(args.alpha) ? exploration::DefaultAlpha(o.strategy_name) : args.alpha;
  o.rbpf.proposal = args.proposal == "sampled" ? rbpf::RbpfOptions::Proposal::kSampled
                                               : rbpf::RbpfOptions::Proposal::kLaplace;
  o.ekf_motion =
      args.ekf_motion == "corrected"  ? exploration::ExplorerOptions::EkfMotion::kRbpfCorrected
      : args.ekf_motion == "odometry" ? exploration::ExplorerOptions::EkfMotion::kOdometry
                                      : exploration::ExplorerOptions::EkfMotion::kRbpfFix;
  o.camera_fixes_rbpf = args.camera_fixes == "on";
  const std::vector<camnet::NetworkCamera> cameras = NetworkCameras(world);
  sim::SimulatorOptions sim_options;
  sim::Simulator simulator(world, sim_options, args.seed);
  exploration::Explorer explorer(o, world.target, cameras, world.start_pose_map_robot, args.seed);

  std::ofstream decisions((out / "decisions.csv").string());
  std::ofstream candidates((out / "candidates.csv").string());
  if (!decisions || !candidates) throw InputError(args.out, 0, "cannot write into the directory");
  decisions << "decision,time_s,distance_m,map_entropy,trajectory_entropy,joint_entropy,"
               "camera_trace,camera_entropy,cameras_mapped,explored_fraction,explored_area_m2,"
               "map_error,pose_error_m,pose_stddev_m,camera_median_error_m,camera_median_error_deg,"
               "candidates,chosen_kind,chosen_label,chosen_gain_nats,chosen_cost,"
               "chosen_utility,decision_seconds,done,reason,driven_m,execution_error\n";
  candidates << "decision,index,kind,label,goal_x,goal_y,length_m,cost,gain_nats,gain_rbpf,"
                "gain_ekf,utility,chosen\n";
  ProgressBar progress("explore", args.loop.max_distance_m);
  args.loop.stop = &g_stop;
  args.loop.on_decision = [&](const exploration::DecisionRecord& r) {
    const exploration::Decision& d = r.decision;
    const exploration::CandidateAction* c = d.choice();
    decisions << r.index << "," << io::FormatFixed(r.time_s, 2) << ","
              << io::FormatFixed(r.distance_m, 3) << "," << io::FormatFixed(r.map_entropy, 4) << ","
              << io::FormatFixed(r.trajectory_entropy, 4) << ","
              << io::FormatFixed(r.map_entropy + r.trajectory_entropy, 4) << ","
              << io::FormatDouble(r.camera_trace) << "," << io::FormatFixed(r.camera_entropy, 4)
              << "," << r.truth.cameras_mapped << ","
              << io::FormatFixed(r.truth.explored_fraction, 4) << ","
              << io::FormatFixed(r.truth.explored_area_m2, 2) << ","
              << io::FormatFixed(r.truth.map_error, 5) << ","
              << io::FormatFixed(r.truth.pose_error_m, 4) << ","
              << io::FormatFixed(r.pose_stddev_m, 4) << ","
              << io::FormatFixed(r.truth.camera_median_error_m, 4) << ","
              << io::FormatFixed(r.truth.camera_median_error_rad * 180.0 / M_PI, 3) << ","
              << d.candidates.size() << "," << (c ? exploration::ActionKindName(c->kind) : "")
              << "," << Csv(c ? c->label : "") << ","
              << (c && c->gain ? io::FormatFixed(c->gain->total_nats, 4) : "") << ","
              << (c ? io::FormatFixed(c->cost, 3) : "") << ","
              << (c && c->gain ? io::FormatFixed(c->utility, 4) : "") << ","
              << io::FormatFixed(d.seconds, 4) << "," << (d.done ? 1 : 0) << "," << Csv(d.reason)
              << "," << io::FormatFixed(r.driven_m, 3) << "," << Csv(r.execution_error) << "\n";
    decisions.flush();
    for (size_t i = 0; i < d.candidates.size(); ++i) {
      const exploration::CandidateAction& a = d.candidates[i];
      std::string g_rbpf, g_ekf;
      if (a.gain) {
        for (const exploration::BeliefGain& g : a.gain->per_belief) {
          (g.belief == "rbpf" ? g_rbpf : g_ekf) = io::FormatFixed(g.gain_nats, 4);
        }
      }
      candidates << r.index << "," << i << "," << exploration::ActionKindName(a.kind) << ","
                 << Csv(a.label) << "," << io::FormatFixed(a.goal.x(), 3) << ","
                 << io::FormatFixed(a.goal.y(), 3) << "," << io::FormatFixed(a.length_m, 3) << ","
                 << io::FormatFixed(a.cost, 3) << ","
                 << (a.gain ? io::FormatFixed(a.gain->total_nats, 4) : "") << "," << g_rbpf << ","
                 << g_ekf << "," << (a.gain ? io::FormatFixed(a.utility, 4) : "") << ","
                 << (static_cast<int>(i) == d.chosen ? 1 : 0) << "\n";
    }
    candidates.flush();
    progress.Update(std::min(r.distance_m, args.loop.max_distance_m),
                    std::to_string(r.index + 1) + " decisions, " +
                        io::FormatFixed(100.0 * r.truth.explored_fraction, 1) + "% explored");
  };

  g_stop.store(false);
  auto previous = std::signal(SIGINT, OnSigint);
  exploration::LoopResult result;
  std::string error;
  try {
    result = exploration::RunExploration(world, &simulator, &explorer, args.loop);
  } catch (const std::exception& e) {
    error = e.what();  // write what was computed, then report
    result.stop_reason = std::string("error: ") + e.what();
  }
  std::signal(SIGINT, previous);
  progress.Finish();

  // Everything computed so far, whatever stopped the loop.
  const RunLog& log = simulator.log();
  std::vector<io::StampedPose2> truth;
  for (const TruePose& p : log.true_poses) truth.push_back({p.time_s, p.pose_map_robot});
  io::WriteTumTrajectory2d(truth, (out / "trajectory_true.tum").string());
  std::vector<io::StampedPose2> estimated;  // the best particle's trajectory at its updates
  if (explorer.rbpf().initialized()) {
    for (const rbpf::TrajectoryNode& n :
         explorer.rbpf().Trajectory(explorer.rbpf().BestParticleIndex())) {
      estimated.push_back({n.time_s, n.pose});
    }
    io::WriteTumTrajectory2d(estimated, (out / "trajectory_estimated.tum").string());
    io::WriteMapServer(explorer.BestMap().ToOccupancyMap(), (out / "map.yaml").string());
  }
  WriteCameras(world, explorer.ekf(), (out / "cameras.yaml").string());
  // What `sightline backend` needs to run the back end again offline: the
  // whole run log and the camera EKF's pose fixes (with the estimated
  // trajectory above).
  nlohmann::json saved_log = nullptr;
  if (args.save_log) {
    try {
      const std::string log_file = (out / "run.log.gz").string();
      const std::string fixes_file = (out / "ekf_pose_fixes.txt").string();
      io::WriteCarmenLog(log, log_file);
      WriteEkfPoseFixes(explorer.ekf_pose_fixes(), fixes_file);
      saved_log = {{"log", log_file}, {"ekf_pose_fixes", fixes_file}};
    } catch (const std::exception& e) {
      saved_log = {{"error", e.what()}};
      if (error.empty()) error = std::string("saving the run log: ") + e.what();
    }
  }

  // The laser pose-graph back end (RunBackEnd, backend.h), at the end and, if
  // asked, on the run up to a given distance.
  nlohmann::json laser_graph_json = nullptr, laser_graph_at_json = nullptr;
  // Not after Ctrl-C: the user asked to stop, and the back end takes tens of
  // seconds on a building.
  const bool interrupted = g_stop.load();
  if (args.laser_graph && interrupted) {
    std::cerr << "explore: interrupted, the laser graph back end is skipped (summary.json "
                 "laser_graph is null)\n";
  }
  if (args.laser_graph && !interrupted && explorer.rbpf().initialized()) {
    try {
      const std::vector<exploration::EkfPoseFix>& fixes = explorer.ekf_pose_fixes();
      laser_graph_json =
          RunBackEnd(world, o, log, estimated, fixes, out, "_smoothed",
                     std::numeric_limits<double>::infinity(), args.laser_graph_visits,
                     o.rbpf.threads, args.laser_graph_cameras);
      if (args.laser_graph_at_m > 0.0) {
        laser_graph_at_json =
            RunBackEnd(world, o, log, estimated, fixes, out, "_smoothed_at", args.laser_graph_at_m,
                       args.laser_graph_visits, o.rbpf.threads, args.laser_graph_cameras);
      }
    } catch (const std::exception& e) {
      // The run's own results stay; the back end's failure is reported.
      laser_graph_json = {{"error", e.what()}};
      if (error.empty()) error = std::string("laser graph: ") + e.what();
    }
  }

  const exploration::GroundTruthScore& s = result.final_score;
  double decision_s = 0.0;
  // The RBPF's honesty about its own error: at each decision the best
  // particle's true position error against the particles' spread about it
  // (E|e|^2 = trace of the position covariance when the spread is honest),
  // pooled over the run: sqrt(sum |e|^2 / sum spread^2), 1 when consistent.
  double error_sq = 0.0, spread_sq = 0.0;
  for (const auto& r : result.records) {
    decision_s += r.decision.seconds;
    error_sq += r.truth.pose_error_m * r.truth.pose_error_m;
    spread_sq += r.pose_stddev_m * r.pose_stddev_m;
  }
  nlohmann::json summary{
      {"world", args.world},
      {"strategy", o.strategy_name},
      {"alpha", o.strategy.alpha},
      {"seed", args.seed},
      {"replan_after_m", args.loop.max_execution_m >= 1e9
                             ? nlohmann::json(nullptr)
                             : nlohmann::json(args.loop.max_execution_m)},
      {"particles", o.rbpf.num_particles},
      {"rbpf_motion_alphas", o.rbpf.motion_alphas},
      {"resample_threshold", o.rbpf.resample_threshold},
      {"observation_gain", o.rbpf.observation_gain},
      {"proposal", args.proposal},
      {"proposal_information_scale", o.rbpf.proposal_information_scale},
      {"laser_range_m", world.laser.max_range_m},
      {"odometry_noise_scale", args.odometry_noise_scale},
      {"ekf_motion", args.ekf_motion},
      {"rbpf_fix_floor_m", o.rbpf_fix_floor_m},
      {"camera_fixes_rbpf", o.camera_fixes_rbpf},
      {"camera_fix_inflation", o.camera_fix_inflation},
      {"camera_fixes", explorer.camera_fixes().size()},
      {"finished", result.finished},
      {"stop_reason", result.stop_reason},
      {"decisions", result.records.size()},
      {"distance_m", result.distance_m},
      {"time_s", result.time_s},
      {"mean_decision_seconds",
       result.records.empty() ? 0.0 : decision_s / static_cast<double>(result.records.size())},
      {"explored_fraction", s.explored_fraction},
      {"observed_fraction", s.observed_fraction},
      {"explored_area_m2", s.explored_area_m2},
      {"reachable_area_m2", s.reachable_area_m2},
      {"map_error", s.map_error},
      {"pose_error_m", s.pose_error_m},
      {"cameras_mapped", s.cameras_mapped},
      {"cameras_total", world.cameras.size()},
      {"camera_median_error_m", s.camera_median_error_m},
      {"camera_median_error_deg", s.camera_median_error_rad * 180.0 / M_PI},
      {"camera_nees_per_dof", s.camera_nees_per_dof},
      {"cameras_inside_95", s.cameras_inside_95},
      {"rbpf_error_to_spread",
       spread_sq > 0.0 ? nlohmann::json(std::sqrt(error_sq / spread_sq)) : nlohmann::json(nullptr)},
      {"rbpf_updates", explorer.rbpf().num_updates()},
      {"rbpf_resamplings", explorer.rbpf().num_resamplings()},
      {"rbpf_unmatched_updates", explorer.rbpf().num_unmatched_updates()},
      {"map_entropy", explorer.rbpf().MapEntropy()},
      {"trajectory_entropy", explorer.rbpf().TrajectoryEntropy()},
      {"unknown_information_nats_per_m2", explorer.rbpf().LearnedInformationPerArea()},
      {"unknown_free_path_m", explorer.rbpf().UnknownFreePathM()},
      {"camera_entropy", explorer.ekf().CameraMapUncertainty().entropy_nats},
      {"detection_updates", explorer.detection_outcomes()},
      {"laser_graph", laser_graph_json},
      {"laser_graph_at", laser_graph_at_json},
      {"saved_log", saved_log},
      {"files",
       {{"map", (out / "map.yaml").string()},
        {"decisions", (out / "decisions.csv").string()},
        {"candidates", (out / "candidates.csv").string()},
        {"trajectory_true", (out / "trajectory_true.tum").string()},
        {"trajectory_estimated", (out / "trajectory_estimated.tum").string()},
        {"cameras", (out / "cameras.yaml").string()}}}};
  io::TextWriter json((out / "summary.json").string());
  json.Write(summary.dump(2) + "\n");
  json.Commit();
  std::cout << summary.dump(2) << std::endl;
  if (!error.empty()) throw InputError(args.world, 0, "exploration stopped: " + error);
  return kExitOk;
}

}  // namespace

void AddExploreCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<ExploreArgs>();
  CLI::App* ex = AddCommand(app, "explore",
                            "the online exploration loop: simulated robot, RBPF + camera EKF, "
                            "a strategy choosing where to drive",
                            selected, [args]() { return RunExplore(*args); });
  exploration::ExplorerOptions& o = args->options;
  ex->add_option("--world", args->world, "world file (data/worlds/*/world.yaml)")
      ->required()
      ->check(CLI::ExistingFile);
  std::string names;
  for (const std::string& n : exploration::StrategyNames()) names += (names.empty() ? "" : "|") + n;
  ex->add_option("--strategy", o.strategy_name, names)
      ->check(CLI::IsMember(exploration::StrategyNames()))
      ->capture_default_str();
  ex->add_option("--alpha", args->alpha,
                 "infogain: nats per unit of path cost (default 0.25); astar: Meger's alpha in "
                 "[0, 1] (default 0.5)")
      ->check(FiniteNumber(0.0, false));
  ex->add_option("--seed", args->seed, "random seed (simulator and filters)")
      ->capture_default_str();
  ex->add_option("--max-distance", args->loop.max_distance_m, "stop after this many metres")
      ->capture_default_str();
  ex->add_option("--max-decisions", args->loop.max_decisions, "stop after this many decisions")
      ->capture_default_str();
  ex->add_option("--replan-after", args->loop.max_execution_m,
                 "decide again after driving this much of a plan, m (default: the whole plan)")
      ->check(CLI::PositiveNumber);
  ex->add_option("--particles", o.rbpf.num_particles, "RBPF particles")->capture_default_str();
  ex->add_option("--resample-threshold", o.rbpf.resample_threshold,
                 "RBPF: resample when the effective sample size falls below this fraction of "
                 "the particles (Grisetti 2007's selective resampling), in [0, 1]")
      ->check(FiniteNumber(0.0, false))
      ->capture_default_str();
  ex->add_option("--observation-gain", o.rbpf.observation_gain,
                 "RBPF: the particles' log-weights are divided by this times the number of "
                 "particles before normalizing (GMapping's ogain; larger keeps worse matches "
                 "alive longer)")
      ->check(FiniteNumber(0.0, true))
      ->capture_default_str();
  ex->add_option("--proposal", args->proposal,
                 "RBPF proposal: laplace (Gaussian at the MAP pose with the odometry prior) or "
                 "sampled (Grisetti 2007's K poses around the match)")
      ->check(CLI::IsMember({"laplace", "sampled"}))
      ->capture_default_str();
  ex->add_option("--proposal-information-scale", o.rbpf.proposal_information_scale,
                 "laplace proposal: the scan's information per beam as a fraction of "
                 "1/likelihood_sigma^2 (neighbouring beams are not independent)")
      ->check(FiniteNumber(0.0, true))
      ->capture_default_str();
  ex->add_option("--gain-samples", o.strategy.gain_samples,
                 "particles drawn per action for E[I] (Stachniss Eq. 20 uses 1)")
      ->capture_default_str();
  ex->add_option("--threads", o.strategy.threads, "worker threads, 0 = all cores")
      ->capture_default_str();
  ex->add_option("--laser-range", args->laser_range_m,
                 "override the world's laser range, m (Stachniss Sec. VI-D uses a short one; "
                 "0: the world's)")
      ->check(FiniteNumber(0.0, false));
  ex->add_option("--odometry-noise-scale", args->odometry_noise_scale,
                 "multiply the world's odometry noise (the simulated robot and the EKF's "
                 "wheel odometry) and the RBPF's motion model by this (not "
                 "--ekf-motion-alphas)")
      ->check(FiniteNumber(0.0, true))
      ->capture_default_str();
  ex->add_option("--ekf-motion", args->ekf_motion,
                 "the camera EKF's robot motion: fix (wheel odometry plus the RBPF's pose and "
                 "particle spread after every RBPF update), corrected (the RBPF-corrected pose "
                 "as the motion input, noise --ekf-motion-alphas) or odometry")
      ->check(CLI::IsMember({"fix", "corrected", "odometry"}))
      ->capture_default_str();
  ex->add_option("--rbpf-fix-floor", o.rbpf_fix_floor_m,
                 "--ekf-motion fix: metres added in quadrature to the particles' spread in "
                 "the RBPF's pose fixes of the camera EKF (the fixes' errors are correlated "
                 "in time; the EKF takes them as independent)")
      ->check(FiniteNumber(0.0, true))
      ->capture_default_str();
  ex->add_flag("--laser-graph,!--no-laser-graph", args->laser_graph,
               "after the run (on by default; not after Ctrl-C), re-estimate the best "
               "particle's trajectory with the laser pose-graph back end (loop closures the "
               "filter missed) and the cameras from it, and write map_smoothed.yaml, "
               "trajectory_smoothed.tum and cameras_smoothed.yaml; summary.json laser_graph");
  ex->add_option("--laser-graph-at", args->laser_graph_at_m,
                 "also run the back end on the run up to this distance "
                 "(m; for comparisons at equal distance): *_smoothed_at files, summary.json "
                 "laser_graph_at")
      ->check(FiniteNumber(0.0, true));
  ex->add_option("--laser-graph-visits", args->laser_graph_visits,
                 "earlier visits of a place the back end matches each loop-closure attempt "
                 "against (the nearest keyframe of each, at least 10 m apart along the "
                 "trajectory); 1 searches only the nearest keyframe")
      ->check(CLI::Range(1, 10))
      ->capture_default_str();
  ex->add_flag("--laser-graph-cameras,!--no-laser-graph-cameras", args->laser_graph_cameras,
               "where the back end closes a loop the filter missed, the camera detections join "
               "its graph (cameras seen before and after tell which side of the loop drifted; "
               "on by default)");
  ex->add_flag("--save-log", args->save_log,
               "also write run.log.gz (the whole simulated run: odometry, scans, detections, "
               "truth; a CARMEN run log that slam, calibrate and crosscheck read) and "
               "ekf_pose_fixes.txt, from which `sightline backend` runs the back end again "
               "offline; summary.json saved_log");
  ex->add_option("--camera-fixes", args->camera_fixes,
                 "on: detections of mapped cameras fix the RBPF's pose (the robot pose each "
                 "detection implies, from the camera EKF); off: the laser alone localizes")
      ->check(CLI::IsMember({"on", "off"}))
      ->capture_default_str();
  ex->add_option("--camera-fix-inflation", o.camera_fix_inflation,
                 "--camera-fixes on: factor on the covariance of the camera fixes")
      ->check(FiniteNumber(0.0, true))
      ->capture_default_str();
  ex->add_option("--rbpf-motion-alphas", o.rbpf.motion_alphas,
                 "the RBPF's motion model: the 4 alphas of the odometry model (Probabilistic "
                 "Robotics Table 5.6) applied to the whole increment between two filter updates")
      ->check(NonNegativeValues(4))
      ->capture_default_str();
  ex->add_option("--ekf-motion-alphas", o.corrected_motion_alphas,
                 "noise of the camera EKF's motion input, the RBPF-corrected pose: the 4 alphas "
                 "of the odometry model (Probabilistic Robotics Table 5.6) per increment")
      ->check(NonNegativeValues(4))
      ->capture_default_str();
  ex->add_option("--out", args->out, "output directory")->required();
}

}  // namespace sightline::cli
