// sightline report --suite strategies | stachniss2005 (issue #7 items 3, 4):
// the grid-world exploration strategies compared on seeded online runs, and
// Stachniss, Grisetti & Burgard 2005's Fig. 4, 5 and 7 for one infogain run
// ("Information Gain-based Exploration Using Rao-Blackwellized Particle
// Filters", RSS 2005). See cmd_report_explore.h for the outputs.
#include "tools/sightline/cmd_report_explore.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "estimation/geometry/parallel.h"
#include "estimation/geometry/statistics.h"
#include "exploration/explorer/exploration_loop.h"
#include "exploration/explorer/strategies.h"
#include "frontends/io/text_io.h"
#include "frontends/io/world_file.h"
#include "tools/sightline/backend.h"
#include "tools/sightline/command.h"
#include "tools/sightline/explore_setup.h"
#include "tools/sightline/report_common.h"

namespace sightline::cli {

namespace {

namespace fs = std::filesystem;
using report::Fmt;
using report::Table;
using report::UsageError;

constexpr const char* kStrategiesScript = "tools/report/plot_strategies.py";
constexpr const char* kStachnissScript = "tools/report/plot_stachniss2005.py";
constexpr const char* kLoopWorld = "worlds/loop/world.yaml";

// Defaults of the limits per suite (a strategies trial is a few minutes of
// one core at most; the stachniss2005 run one to three minutes).
// alpha: infogain's cost weight (nats per metre of cost) and astar's
// Meger alpha; negative: each strategy's own default, as `sightline explore`
// takes it (exploration::DefaultAlpha: infogain 0.25, astar 0.5).
// stachniss2005 runs infogain at 0.25, where the paper's scenarios choose as
// the paper does (tests/exploration/explorer/scenarios_test.cc).
struct Limits {
  double max_distance_m;
  int max_decisions;
  int particles;
  double alpha;
  // stachniss2005 only: the laser's range (0: the world's) and a factor on
  // the odometry noise of the robot and of the filters' motion models.
  double laser_range_m = 0.0;
  double odometry_noise_scale = 1.0;
};
constexpr Limits kStrategiesDefaults{120.0, 40, 20, -1.0};
// stachniss2005 in the paper's setting, where the robot gets lost enough
// for its trajectory entropy to climb and fall (the loop world's own 8 m
// laser and odometry keep it flat): a 4 m laser, 3x the odometry noise and
// 80 particles, with which the particles' spread comes within 1.6x of the
// true error (5.0x with 20; tools/bench/results/exploration.md, session 6).
constexpr Limits kStachnissDefaults{150.0, 30, 80, 0.25, 4.0, 3.0};

Limits LimitsOf(const ExploreSuiteArgs& a, const Limits& defaults) {
  Limits l = defaults;
  if (a.max_distance_m > 0.0) l.max_distance_m = a.max_distance_m;
  if (a.max_decisions > 0) l.max_decisions = a.max_decisions;
  if (a.particles > 0) l.particles = a.particles;
  if (a.alpha >= 0.0) l.alpha = a.alpha;
  return l;
}

double AlphaOf(const Limits& l, const std::string& strategy) {
  return l.alpha >= 0.0 ? l.alpha : exploration::DefaultAlpha(strategy);
}

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  for (std::string item; std::getline(ss, item, ',');) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// A world argument: a world.yaml path, or the name of a shipped world.
std::string FindWorld(const std::string& name_or_path) {
  if (fs::exists(name_or_path) && fs::is_regular_file(name_or_path)) return name_or_path;
  const std::string shipped = report::FindShipped("", "SIGHTLINE_DATA_DIR", "data",
                                                  "worlds/" + name_or_path + "/world.yaml");
  if (shipped.empty()) {
    throw UsageError("world '" + name_or_path +
                     "': neither a file nor a shipped world (data/worlds/NAME/world.yaml)");
  }
  return shipped;
}

std::string WorldLabel(const std::string& path) {
  const fs::path p(path);
  return p.filename() == "world.yaml" ? p.parent_path().filename().string() : p.stem().string();
}

// Cells never hold a comma (the report's CSVs are read back by splitting).
std::string Cell(std::string s) {
  std::replace(s.begin(), s.end(), ',', ';');
  std::replace(s.begin(), s.end(), '\n', ' ');
  return s;
}
std::string D(double v) { return io::FormatShort(v); }
std::string I(long long v) { return std::to_string(v); }

// ------------------------------------------------------------- one trial

struct TrialSpec {
  int world = 0;  // index into the suite's worlds
  std::string strategy;
  uint64_t seed = 1;
};

struct Trial {
  exploration::LoopResult result;
  int cameras_total = 0;
  double wall_s = 0.0;
};

// Exactly `sightline explore --world W --strategy S --alpha A --seed SEED
// --particles P --max-distance M --max-decisions K --threads 1` (with
// --laser-range and --odometry-noise-scale when the limits set them).
// With 'save_dir', also saves the run there for the back end
// (SaveRunForBackEnd, as `explore --save-log`), naming 'world_file'.
Trial RunTrial(const World& world_in, const std::string& strategy, uint64_t seed,
               const Limits& limits, const std::string& save_dir = "",
               const std::string& world_file = "") {
  const auto start = std::chrono::steady_clock::now();
  World world = world_in;
  exploration::ExplorerOptions o;
  ApplySensorOverrides(limits.laser_range_m, limits.odometry_noise_scale, &world, &o);
  o.strategy_name = strategy;
  o.rbpf.num_particles = limits.particles;
  o.rbpf.threads = 1;  // the suite parallelizes over trials
  o.strategy.threads = 1;
  o.strategy.alpha = AlphaOf(limits, strategy);
  ConfigureExplorerForWorld(world, &o);
  sim::Simulator simulator(world, sim::SimulatorOptions(), seed);
  exploration::Explorer explorer(o, world.target, NetworkCameras(world), world.start_pose_map_robot,
                                 seed);
  exploration::LoopOptions loop;
  loop.max_distance_m = limits.max_distance_m;
  loop.max_decisions = limits.max_decisions;
  Trial t;
  t.result = exploration::RunExploration(world, &simulator, &explorer, loop);
  t.cameras_total = static_cast<int>(world.cameras.size());
  if (!save_dir.empty()) {
    SaveRunForBackEnd(save_dir, world_file, world, limits.odometry_noise_scale, strategy, seed,
                      t.result.distance_m, simulator.log(), explorer);
  }
  t.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return t;
}

// ------------------------------------------------------------ strategies

const std::vector<std::string> kTrialHeader = {"world",
                                               "strategy",
                                               "seed",
                                               "finished",
                                               "stop_reason",
                                               "decisions",
                                               "distance_m",
                                               "time_s",
                                               "explored_fraction",
                                               "explored_area_m2",
                                               "map_error",
                                               "pose_error_m",
                                               "trajectory_error_m",
                                               "cameras_mapped",
                                               "cameras_total",
                                               "camera_median_error_m",
                                               "camera_median_error_deg",
                                               "mean_decision_s"};
const std::vector<std::string> kTimelineHeader = {"world",
                                                  "strategy",
                                                  "seed",
                                                  "decision",
                                                  "time_s",
                                                  "distance_m",
                                                  "explored_area_m2",
                                                  "explored_fraction",
                                                  "map_entropy",
                                                  "trajectory_entropy",
                                                  "camera_entropy",
                                                  "pose_error_m",
                                                  "chosen_kind",
                                                  "decision_s",
                                                  "map_error",
                                                  "cameras_mapped",
                                                  "camera_median_error_m"};
// The metrics of the summary and the figures: column, label for the report.
const std::vector<std::pair<std::string, std::string>> kMetrics = {
    {"explored_fraction", "explored fraction"},
    {"distance_m", "distance (m)"},
    {"map_error", "map error (fraction of known cells)"},
    {"trajectory_error_m", "trajectory error (m)"},
    {"camera_median_error_m", "camera position error, median (m)"},
    {"camera_median_error_deg", "camera orientation error, median (deg)"},
    {"mean_decision_s", "time per decision (s)"}};

std::vector<std::string> TrialCells(const std::string& world, const TrialSpec& spec,
                                    const Trial& t) {
  const exploration::LoopResult& r = t.result;
  const exploration::GroundTruthScore& s = r.final_score;
  // Trajectory error: the best particle's pose against the truth at every
  // decision, averaged over the run.
  double pose_sum = 0.0, decision_s = 0.0;
  for (const exploration::DecisionRecord& d : r.records) {
    pose_sum += (d.estimated_pose.translation() - d.true_pose.translation()).norm();
    decision_s += d.decision.seconds;
  }
  const double n = std::max<double>(1.0, static_cast<double>(r.records.size()));
  return {world,
          spec.strategy,
          I(static_cast<long long>(spec.seed)),
          I(r.finished ? 1 : 0),
          Cell(r.stop_reason),
          I(static_cast<long long>(r.records.size())),
          D(r.distance_m),
          D(r.time_s),
          D(s.explored_fraction),
          D(s.explored_area_m2),
          D(s.map_error),
          D(s.pose_error_m),
          D(pose_sum / n),
          I(s.cameras_mapped),
          I(t.cameras_total),
          D(s.camera_median_error_m),
          D(s.camera_median_error_rad * 180.0 / M_PI),
          D(decision_s / n)};
}

void AppendTimeline(const std::string& world, const TrialSpec& spec, const Trial& t,
                    Table* timeline) {
  for (const exploration::DecisionRecord& d : t.result.records) {
    const exploration::CandidateAction* c = d.decision.choice();
    timeline->rows.push_back(
        {world, spec.strategy, I(static_cast<long long>(spec.seed)), I(d.index), D(d.time_s),
         D(d.distance_m), D(d.truth.explored_area_m2), D(d.truth.explored_fraction),
         D(d.map_entropy), D(d.trajectory_entropy), D(d.camera_entropy), D(d.truth.pose_error_m),
         c ? exploration::ActionKindName(c->kind) : "done", D(d.decision.seconds),
         D(d.truth.map_error), I(d.truth.cameras_mapped), D(d.truth.camera_median_error_m)});
  }
}

std::vector<uint64_t> SeedList(const std::vector<uint64_t>& seeds) {
  if (seeds.empty()) return {1, 2, 3};
  if (seeds.size() > 1) return seeds;
  if (seeds[0] < 1) throw UsageError("--seeds: N must be at least 1");
  std::vector<uint64_t> out(seeds[0]);
  std::iota(out.begin(), out.end(), 1);
  return out;
}

// "alpha": the --alpha given for all strategies, else null; "alphas": the
// alpha each strategy ran with; "baseline": the strategy the others are
// paired against (PairedAtComparableDistance).
nlohmann::json StrategiesParameters(const std::vector<std::string>& worlds,
                                    const std::vector<std::string>& strategies,
                                    const std::vector<uint64_t>& seeds, const Limits& l,
                                    const std::string& baseline, bool laser_graph) {
  nlohmann::json alphas = nlohmann::json::object();
  for (const std::string& s : strategies) alphas[s] = AlphaOf(l, s);
  return {{"suite", "strategies"},
          {"worlds", worlds},
          {"strategies", strategies},
          {"seeds", seeds},
          {"max_distance_m", l.max_distance_m},
          {"max_decisions", l.max_decisions},
          {"particles", l.particles},
          {"alpha", l.alpha >= 0.0 ? nlohmann::json(l.alpha) : nlohmann::json()},
          {"alphas", alphas},
          {"baseline", baseline},
          {"laser_graph", laser_graph}};
}

// The alphas that matter (infogain's cost weight, astar's Meger alpha), as
// text: "infogain 0.25, astar 0.5"; "" when neither strategy ran.
std::string AlphaText(const nlohmann::json& p) {
  std::string text;
  for (const std::string& s : p["strategies"].get<std::vector<std::string>>()) {
    if (s != "infogain" && s != "astar") continue;
    text += (text.empty() ? "" : ", ") + s + " " + D(p["alphas"][s].get<double>());
  }
  return text;
}

// Rows in the suite's order: world, strategy (as listed), seed, decision.
void SortRows(const nlohmann::json& p, Table* t) {
  const std::vector<std::string> worlds = p["worlds"].get<std::vector<std::string>>();
  const std::vector<std::string> strategies = p["strategies"].get<std::vector<std::string>>();
  const bool has_decision =
      std::find(t->header.begin(), t->header.end(), "decision") != t->header.end();
  const auto index = [](const std::vector<std::string>& v, const std::string& s) {
    return static_cast<double>(std::find(v.begin(), v.end(), s) - v.begin());
  };
  std::vector<std::array<double, 4>> keys;
  for (size_t i = 0; i < t->rows.size(); ++i) {
    keys.push_back({index(worlds, t->Str(i, "world")), index(strategies, t->Str(i, "strategy")),
                    t->Num(i, "seed"), has_decision ? t->Num(i, "decision") : 0.0});
  }
  std::vector<size_t> order(t->rows.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return keys[a] < keys[b]; });
  std::vector<std::vector<std::string>> rows;
  for (size_t i : order) rows.push_back(std::move(t->rows[i]));
  t->rows = std::move(rows);
}

Table StrategiesSummary(const nlohmann::json& p, const Table& trials) {
  Table s;
  s.header = {"world", "strategy", "trials", "finished"};
  for (const auto& [m, label] : kMetrics) {
    s.header.push_back(m + "_mean");
    s.header.push_back(m + "_se");
  }
  for (const std::string& w : p["worlds"].get<std::vector<std::string>>()) {
    for (const std::string& st : p["strategies"].get<std::vector<std::string>>()) {
      std::vector<size_t> rows;
      for (size_t i = 0; i < trials.rows.size(); ++i) {
        if (trials.Str(i, "world") == w && trials.Str(i, "strategy") == st) rows.push_back(i);
      }
      if (rows.empty()) continue;
      int finished = 0;
      for (size_t i : rows) finished += trials.Str(i, "finished") == "1" ? 1 : 0;
      std::vector<std::string> row = {w, st, I(static_cast<long long>(rows.size())), I(finished)};
      for (const auto& [m, label] : kMetrics) {
        std::vector<double> v;
        for (size_t i : rows) {
          // Camera errors only where cameras were mapped.
          if (m.rfind("camera_", 0) == 0 && trials.Num(i, "cameras_mapped") < 1) continue;
          v.push_back(trials.Num(i, m));
        }
        const report::Stat st_ = report::Summarize(v);
        row.push_back(v.empty() ? "" : D(st_.mean));
        row.push_back(v.empty() ? "" : D(st_.se));
      }
      s.rows.push_back(row);
    }
  }
  return s;
}

std::string CanonicalStrategiesCommand(const ExploreSuiteArgs& a, const nlohmann::json& p) {
  std::string worlds, strategies, seeds;
  for (const std::string& w : p["worlds"].get<std::vector<std::string>>())
    worlds += (worlds.empty() ? "" : ",") + w;
  for (const std::string& s : p["strategies"].get<std::vector<std::string>>())
    strategies += (strategies.empty() ? "" : ",") + s;
  for (uint64_t s : p["seeds"].get<std::vector<uint64_t>>())
    seeds += " " + I(static_cast<long long>(s));
  std::string cmd = "sightline report --suite strategies --out " + a.out + " --worlds " + worlds +
                    " --strategies " + strategies + " --seeds" + seeds + " --max-distance " +
                    D(p["max_distance_m"].get<double>()) + " --max-decisions " +
                    I(p["max_decisions"].get<int>()) + " --particles " +
                    I(p["particles"].get<int>()) + " --baseline " +
                    p["baseline"].get<std::string>();
  if (!p["alpha"].is_null()) cmd += " --alpha " + D(p["alpha"].get<double>());
  if (!p.value("laser_graph", true)) cmd += " --no-laser-graph";
  if (a.shard != "1/1") cmd += " --shard " + a.shard;
  cmd += " --threads " + I(a.threads);
  return cmd;
}

// ------------------------------------------- paired at comparable distance

// One run's state when it had travelled d metres: its final state when it
// ended at or before d, else its last decision at or below d.
struct StateAt {
  double distance_m = 0.0;
  double explored_fraction = 0.0;
  double map_error = 0.0;
  bool has_cameras = false;
  double camera_median_error_m = 0.0;
};

// The state in one row of trials.csv or timeline.csv (the same column names).
StateAt StateInRow(const Table& t, size_t row) {
  StateAt s;
  s.distance_m = t.Num(row, "distance_m");
  s.explored_fraction = t.Num(row, "explored_fraction");
  s.map_error = t.Num(row, "map_error");
  s.has_cameras = t.Num(row, "cameras_mapped") > 0;
  s.camera_median_error_m = t.Num(row, "camera_median_error_m");
  return s;
}

StateAt StateAtDistance(const Table& trials, size_t trial, const Table& timeline,
                        const std::vector<size_t>& decisions, double d) {
  if (trials.Num(trial, "distance_m") <= d + 1e-6) return StateInRow(trials, trial);
  // Decision 0 is at 0 m, so some decision lies at or below d.
  size_t best = decisions.front();
  for (size_t i : decisions) {
    if (timeline.Num(i, "distance_m") <= d + 1e-6) best = i;
  }
  return StateInRow(timeline, best);
}

const std::vector<std::string> kPairedHeader = {"world",
                                                "strategy",
                                                "baseline",
                                                "seed",
                                                "compared_at_m",
                                                "baseline_distance_m",
                                                "distance_m",
                                                "baseline_explored_fraction",
                                                "explored_fraction",
                                                "baseline_map_error",
                                                "map_error",
                                                "baseline_camera_median_error_m",
                                                "camera_median_error_m",
                                                "baseline_backend_map_error",
                                                "backend_map_error",
                                                "baseline_backend_camera_median_error_m",
                                                "backend_camera_median_error_m"};

// Every strategy against the baseline on the same world and seed, at
// comparable travelled distance: at d = the shorter run's total distance,
// the shorter run's final state against the other's last decision at or
// below d. A strategy that drives farther is so neither charged with the
// error its extra metres add nor credited with the area they explore; what
// remains is the accuracy each strategy buys per metre. Camera errors are
// empty where either run had mapped no camera by then.
Table PairedAtComparableDistance(const nlohmann::json& p, const Table& trials,
                                 const Table& timeline) {
  Table out;
  out.header = kPairedHeader;
  const std::string baseline = p["baseline"].get<std::string>();
  const auto find_trial = [&](const std::string& w, const std::string& st,
                              const std::string& seed) {
    for (size_t i = 0; i < trials.rows.size(); ++i) {
      if (trials.Str(i, "world") == w && trials.Str(i, "strategy") == st &&
          trials.Str(i, "seed") == seed)
        return static_cast<long>(i);
    }
    return -1L;
  };
  std::map<std::string, std::vector<size_t>> decisions;  // world/strategy/seed -> rows
  for (size_t i = 0; i < timeline.rows.size(); ++i) {
    decisions[timeline.Str(i, "world") + "/" + timeline.Str(i, "strategy") + "/" +
              timeline.Str(i, "seed")]
        .push_back(i);
  }
  for (const std::string& w : p["worlds"].get<std::vector<std::string>>()) {
    for (const std::string& st : p["strategies"].get<std::vector<std::string>>()) {
      if (st == baseline) continue;
      for (uint64_t seed_value : p["seeds"].get<std::vector<uint64_t>>()) {
        const std::string seed = I(static_cast<long long>(seed_value));
        const long b = find_trial(w, baseline, seed), o = find_trial(w, st, seed);
        const auto& bd = decisions[w + "/" + baseline + "/" + seed];
        const auto& od = decisions[w + "/" + st + "/" + seed];
        if (b < 0 || o < 0 || bd.empty() || od.empty()) continue;
        const double d = std::min(trials.Num(static_cast<size_t>(b), "distance_m"),
                                  trials.Num(static_cast<size_t>(o), "distance_m"));
        const StateAt x = StateAtDistance(trials, static_cast<size_t>(b), timeline, bd, d);
        const StateAt y = StateAtDistance(trials, static_cast<size_t>(o), timeline, od, d);
        const bool cameras = x.has_cameras && y.has_cameras;
        out.rows.push_back({w, st, baseline, seed, D(d), D(x.distance_m), D(y.distance_m),
                            D(x.explored_fraction), D(y.explored_fraction), D(x.map_error),
                            D(y.map_error), cameras ? D(x.camera_median_error_m) : "",
                            cameras ? D(y.camera_median_error_m) : "", "", "", "", ""});
      }
    }
  }
  return out;
}

// A trial's saved run (SaveRunForBackEnd) under an output directory.
std::string RunDirName(const std::string& world, const std::string& strategy,
                       const std::string& seed) {
  return "runs/" + world + "_" + strategy + "_" + seed;
}

// The laser pose-graph back end on both runs of every pair, on the trials
// saved under runs/ (BackEndOfSavedRun, as `sightline backend` runs it): the
// shorter run on the whole of it, the other up to the distance the pair is
// compared at, so the comparison is the one above with the back end's map
// and cameras (what `explore` reports in summary.json laser_graph). Its files
// go into each run's directory with the suffix _smoothed_vs_<the other
// strategy>. 'roots' are the directories holding runs/ (the report's, or a
// merge's parts). A pair whose runs are missing or whose back end fails keeps
// empty cells and is listed in 'problems'.
void AddBackEndToPaired(const std::vector<std::string>& roots, const Table& trials, int threads,
                        Table* paired, std::vector<std::string>* problems) {
  const auto total_distance = [&](const std::string& w, const std::string& st,
                                  const std::string& seed) {
    for (size_t i = 0; i < trials.rows.size(); ++i) {
      if (trials.Str(i, "world") == w && trials.Str(i, "strategy") == st &&
          trials.Str(i, "seed") == seed)
        return trials.Num(i, "distance_m");
    }
    return std::numeric_limits<double>::quiet_NaN();
  };
  const auto find_run = [&](const std::string& name) -> std::string {
    for (const std::string& root : roots) {
      const fs::path dir = fs::path(root) / name;
      if (fs::exists(dir / "summary.json")) return dir.string();
    }
    return "";
  };
  const size_t n = paired->rows.size();
  std::vector<std::array<nlohmann::json, 2>> blocks(n);
  std::vector<std::string> errors(n);
  ParallelFor(static_cast<int>(2 * n), threads, [&](int job) {
    const size_t row = static_cast<size_t>(job / 2);
    const bool base = job % 2 == 0;
    const std::string w = paired->Str(row, "world"), seed = paired->Str(row, "seed");
    const std::string st = paired->Str(row, base ? "baseline" : "strategy");
    const std::string other = paired->Str(row, base ? "strategy" : "baseline");
    const std::string dir = find_run(RunDirName(w, st, seed));
    if (dir.empty()) {
      errors[row] = RunDirName(w, st, seed) + ": not saved";
      return;
    }
    const double d = paired->Num(row, "compared_at_m");
    const double total = total_distance(w, st, seed);
    // compared_at_m is the shorter run's distance as printed (6 digits).
    const bool shorter = !(total > d * (1.0 + 1e-5) + 1e-6);
    try {
      blocks[row][base ? 0 : 1] =
          BackEndOfSavedRun(dir, "", shorter ? std::numeric_limits<double>::infinity() : d,
                            laser_graph::LaserGraphOptions{}.max_visits_per_attempt, 1, dir,
                            "_smoothed_vs_" + other, true);
    } catch (const std::exception& e) {
      errors[row] = e.what();
    }
  });
  for (size_t row = 0; row < n; ++row) {
    if (!errors[row].empty()) {
      problems->push_back(errors[row]);
      continue;
    }
    const nlohmann::json& b = blocks[row][0];
    const nlohmann::json& o = blocks[row][1];
    std::vector<std::string>& r = paired->rows[row];
    const auto set = [&](const std::string& column, const std::string& value) {
      r[static_cast<size_t>(std::find(paired->header.begin(), paired->header.end(), column) -
                            paired->header.begin())] = value;
    };
    set("baseline_backend_map_error", D(b["map_error"].get<double>()));
    set("backend_map_error", D(o["map_error"].get<double>()));
    if (b["cameras_mapped"].get<int>() > 0 && o["cameras_mapped"].get<int>() > 0) {
      set("baseline_backend_camera_median_error_m", D(b["camera_median_error_m"].get<double>()));
      set("backend_camera_median_error_m", D(o["camera_median_error_m"].get<double>()));
    }
  }
}

// The paired rows summarized per world and strategy: both means, the mean
// difference ± its standard error, and on how many seeds the strategy is
// lower (for the explored fraction: higher).
using PairedMetric = std::tuple<std::string, std::string, double, const char*, bool>;
const std::vector<PairedMetric> kPairedFilterMetrics = {
    {"map_error", "map error (%)", 100.0, "%.2f", false},
    {"camera_median_error_m", "camera median (cm)", 100.0, "%.1f", false},
    {"explored_fraction", "explored (%)", 100.0, "%.1f", true}};
const std::vector<PairedMetric> kPairedBackEndMetrics = {
    {"backend_map_error", "map error (%)", 100.0, "%.2f", false},
    {"backend_camera_median_error_m", "camera median (cm)", 100.0, "%.1f", false}};

std::string PairedMarkdown(const Table& paired, const std::vector<PairedMetric>& metrics) {
  std::vector<std::vector<std::string>> rows;
  std::vector<std::pair<std::string, std::string>> groups;
  for (size_t i = 0; i < paired.rows.size(); ++i) {
    const std::pair<std::string, std::string> g = {paired.Str(i, "world"),
                                                   paired.Str(i, "strategy")};
    if (std::find(groups.begin(), groups.end(), g) == groups.end()) groups.push_back(g);
  }
  for (const auto& [w, st] : groups) {
    std::vector<std::string> r = {w, st};
    int seeds = 0;
    for (size_t metric = 0; metric < metrics.size(); ++metric) {
      const auto& [m, label, scale, format, higher_better] = metrics[metric];
      std::vector<double> base, other, diff;
      int better = 0;
      for (size_t i = 0; i < paired.rows.size(); ++i) {
        if (paired.Str(i, "world") != w || paired.Str(i, "strategy") != st) continue;
        if (paired.Str(i, m).empty()) continue;
        const double x = scale * paired.Num(i, "baseline_" + m), y = scale * paired.Num(i, m);
        base.push_back(x);
        other.push_back(y);
        diff.push_back(y - x);
        better += (higher_better ? y > x : y < x) ? 1 : 0;
      }
      if (metric == 0) seeds = static_cast<int>(diff.size());
      if (diff.empty()) {
        r.push_back("–");
        continue;
      }
      const int untied = static_cast<int>(
          std::count_if(diff.begin(), diff.end(), [](double v) { return v != 0.0; }));
      std::vector<double> loss = diff;  // negative where the strategy is better
      if (higher_better) {
        for (double& v : loss) v = -v;
      }
      r.push_back(Fmt(report::Summarize(base).mean, format) + " / " +
                  Fmt(report::Summarize(other).mean, format) + " (" +
                  report::PlusMinus(report::Summarize(diff), format) + "); " +
                  (higher_better ? "higher" : "lower") + " on " + I(better) + " of " +
                  I(static_cast<long long>(diff.size())) +
                  ", sign test p = " + Fmt(report::SignTestP(better, untied), "%.3f") +
                  ", Wilcoxon z = " + Fmt(report::WilcoxonZ(loss), "%.2f"));
    }
    r.insert(r.begin() + 2, I(seeds));
    rows.push_back(r);
  }
  std::vector<std::string> header = {"world", "strategy", "seeds"};
  for (const PairedMetric& m : metrics) header.push_back(std::get<1>(m));
  return report::MarkdownTable(header, rows);
}

void RenderStrategies(const nlohmann::json& p, const Table& trials, const Table& timeline,
                      const std::string& dir, const std::string& command,
                      const nlohmann::json& timing, const std::string& plot_script, bool no_figures,
                      const std::vector<std::string>& run_roots, int threads) {
  const fs::path out(dir);
  const Table summary = StrategiesSummary(p, trials);
  report::WriteCsv(summary, (out / "summary.csv").string());
  Table paired = PairedAtComparableDistance(p, trials, timeline);
  const bool laser_graph = p.value("laser_graph", false);
  std::vector<std::string> backend_problems;
  if (laser_graph && !paired.rows.empty()) {
    const auto start = std::chrono::steady_clock::now();
    AddBackEndToPaired(run_roots, trials, threads, &paired, &backend_problems);
    std::cerr
        << "sightline report: the back end on " << paired.rows.size() << " pair(s) "
        << Fmt(std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
               "%.1f")
        << " s\n";
    for (const std::string& e : backend_problems) {
      std::cerr << "sightline report: back end: " << e << "\n";
    }
  }
  report::WriteCsv(paired, (out / "paired.csv").string());
  const std::string figures = report::DrawFigures(
      report::FindShipped(plot_script, "SIGHTLINE_SOURCE_DIR", ".", kStrategiesScript),
      kStrategiesScript, dir, no_figures);
  if (!figures.empty()) std::cerr << "sightline report: figures " << figures << "\n";

  std::ostringstream md;
  md << "# Exploration strategies on grid worlds\n\n"
     << "Every strategy on every world and seed, each trial the online loop "
        "(`exploration/explorer`) exactly as `sightline explore --world W --strategy S --seed "
        "SEED --particles "
     << p["particles"].get<int>() << " --max-distance " << D(p["max_distance_m"].get<double>())
     << " --max-decisions " << p["max_decisions"].get<int>()
     << (p["alpha"].is_null() ? std::string() : " --alpha " + D(p["alpha"].get<double>()))
     << "` runs it (trial threads = 1, so results do not depend on the thread count or "
        "sharding; the decision times do)"
     << (AlphaText(p).empty() ? std::string()
                              : "; alpha: " + AlphaText(p) +
                                    (p["alpha"].is_null() ? " (each strategy's default)" : ""))
     << ".\n\n"
     << "- command: `" << command << "`\n"
     << "- version: " << SIGHTLINE_VERSION << "\n- seeds:";
  for (uint64_t s : p["seeds"].get<std::vector<uint64_t>>()) md << " " << s;
  md << "\n- worlds:";
  for (const std::string& w : p["worlds"].get<std::vector<std::string>>()) md << " " << w;
  md << "\n- " << trials.rows.size() << " trials; "
     << (timing.contains("wall_s") ? Fmt(timing["wall_s"].get<double>(), "%.0f") + " s wall"
                                   : std::string("merged"))
     << "\n\n## Results (mean ± standard error over seeds)\n\n"
     << "Trajectory error: the best particle's position against the truth at every "
        "decision, averaged over the run. Camera errors: median over the mapped cameras, "
        "averaged over the trials that mapped any.\n\n";
  std::vector<std::string> header = {"world", "strategy", "trials", "finished"};
  for (const auto& [m, label] : kMetrics) header.push_back(label);
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < summary.rows.size(); ++i) {
    std::vector<std::string> r = {summary.Str(i, "world"), summary.Str(i, "strategy"),
                                  summary.Str(i, "trials"), summary.Str(i, "finished")};
    for (const auto& [m, label] : kMetrics) {
      const std::string& mean = summary.Str(i, m + "_mean");
      r.push_back(mean.empty() ? "–" : mean + " ± " + summary.Str(i, m + "_se"));
    }
    rows.push_back(r);
  }
  md << report::MarkdownTable(header, rows) << "\n";
  if (!paired.rows.empty()) {
    md << "## Against " << p["baseline"].get<std::string>()
       << " at comparable distance (paired by seed)\n\n"
       << "Each strategy against " << p["baseline"].get<std::string>()
       << " on the same world and seed, at the distance the shorter of the two runs travelled "
          "in all: that run's final state against the other's last decision at or below that "
          "distance, so driving farther is neither charged nor credited. Each cell: the "
          "baseline's mean / the strategy's mean (the mean paired difference ± its standard "
          "error); on how many seeds the strategy is lower (explored: higher), with the one-sided "
          "sign test's p (the chance of that many or more better seeds among the untied ones "
          "if neither strategy were better) and the Wilcoxon signed-rank z (positive when the "
          "strategy is better; |z| > 1.64 is one-sided 5 %). Camera errors "
          "over the seeds where both runs had mapped a camera. Per seed: `paired.csv`.\n\n"
       << PairedMarkdown(paired, kPairedFilterMetrics) << "\n";
    if (laser_graph) {
      md << "### The same pairs with the laser pose-graph back end\n\n"
         << "The back end `explore` runs after its loop (`estimation/laser_graph`: loop "
            "closures the filter missed, the map re-rendered and the cameras re-run on the "
            "corrected trajectory), on each trial saved under `runs/`: the shorter run on the "
            "whole of it, the other up to the distance the pair is compared at (what `sightline "
            "backend --run runs/W_S_SEED --at D` gives). Cells as above; per seed: the `backend_` "
            "columns of `paired.csv`.\n\n"
         << PairedMarkdown(paired, kPairedBackEndMetrics) << "\n";
      if (!backend_problems.empty()) {
        md << "Pairs without the back end (" << backend_problems.size() << "):\n\n";
        for (const std::string& e : backend_problems) md << "- " << e << "\n";
        md << "\n";
      }
    }
  }
  md << "## Figures\n\n";
  if (figures.empty()) {
    md << "![explored area against distance](fig_explored_vs_distance.png)\n\n";
    for (const auto& [m, label] : kMetrics) md << "![" << label << "](fig_" << m << ".png)\n\n";
  } else {
    md << "Figures " << figures << ".\n\n";
  }
  md << "Files: `trials.csv` (one row per trial), `timeline.csv` (one row per decision: "
        "explored area, map and camera errors against distance), `summary.csv`, `paired.csv`, "
        "`suite.json`"
     << (laser_graph ? "; `runs/WORLD_STRATEGY_SEED/`: each trial saved for the back end "
                       "(`sightline backend`), with the back end's files of its pairs"
                     : "")
     << "; figures by `" << kStrategiesScript << "` (PNG + SVG).\n";
  io::TextWriter w((out / "report.md").string());
  w.Write(md.str());
  w.Commit();
}

int RunStrategies(const ExploreSuiteArgs& a) {
  if (a.laser_range_m >= 0.0 || a.odometry_noise_scale >= 0.0)
    throw UsageError("--laser-range and --odometry-noise-scale: stachniss2005 only");
  const Limits limits = LimitsOf(a, kStrategiesDefaults);
  const auto [shard, shards] = report::ParseShard(a.shard);
  std::vector<std::string> world_paths, world_names;
  for (const std::string& w : SplitList(a.worlds)) {
    world_paths.push_back(FindWorld(w));
    world_names.push_back(WorldLabel(world_paths.back()));
  }
  if (world_paths.empty()) throw UsageError("--worlds: no world given");
  std::vector<std::string> strategies =
      a.strategies.empty() ? exploration::StrategyNames() : SplitList(a.strategies);
  for (const std::string& s : strategies) {
    const auto valid = exploration::StrategyNames();
    if (std::find(valid.begin(), valid.end(), s) == valid.end()) {
      throw UsageError("--strategies: unknown strategy '" + s + "'");
    }
  }
  const std::vector<uint64_t> seeds = SeedList(a.seeds);
  std::string baseline = a.baseline;
  if (baseline.empty()) {
    baseline =
        std::find(strategies.begin(), strategies.end(), "nearest-frontier") != strategies.end()
            ? "nearest-frontier"
            : strategies.front();
  } else if (std::find(strategies.begin(), strategies.end(), baseline) == strategies.end()) {
    throw UsageError("--baseline: '" + baseline + "' is not one of the suite's strategies");
  }
  const nlohmann::json p =
      StrategiesParameters(world_names, strategies, seeds, limits, baseline, a.laser_graph);
  std::vector<World> worlds;
  for (const std::string& w : world_paths) worlds.push_back(io::ReadWorldFile(w));

  std::vector<TrialSpec> specs;
  int index = 0;
  for (size_t w = 0; w < worlds.size(); ++w) {
    for (const std::string& s : strategies) {
      for (uint64_t seed : seeds) {
        if (index++ % shards == shard - 1) specs.push_back({static_cast<int>(w), s, seed});
      }
    }
  }
  io::EnsureDirectory(a.out);
  const int threads = a.threads > 0
                          ? a.threads
                          : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  const auto start = std::chrono::steady_clock::now();
  std::vector<Trial> trials(specs.size());
  std::mutex mu;
  int done = 0;
  ParallelFor(static_cast<int>(specs.size()), threads, [&](int k) {
    const TrialSpec& s = specs[static_cast<size_t>(k)];
    const std::string& w = world_names[static_cast<size_t>(s.world)];
    trials[static_cast<size_t>(k)] = RunTrial(
        worlds[static_cast<size_t>(s.world)], s.strategy, s.seed, limits,
        a.laser_graph
            ? (fs::path(a.out) / RunDirName(w, s.strategy, I(static_cast<long long>(s.seed))))
                  .string()
            : "",
        fs::absolute(world_paths[static_cast<size_t>(s.world)]).string());
    std::lock_guard<std::mutex> lock(mu);
    std::cerr << "sightline report: trial " << ++done << "/" << specs.size() << " ("
              << world_names[static_cast<size_t>(s.world)] << ", " << s.strategy << ", seed "
              << s.seed << ") " << Fmt(trials[static_cast<size_t>(k)].wall_s, "%.1f") << " s\n";
  });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  Table rows, timeline;
  rows.header = kTrialHeader;
  timeline.header = kTimelineHeader;
  double trial_s = 0.0;
  for (size_t k = 0; k < specs.size(); ++k) {
    const std::string& w = world_names[static_cast<size_t>(specs[k].world)];
    rows.rows.push_back(TrialCells(w, specs[k], trials[k]));
    AppendTimeline(w, specs[k], trials[k], &timeline);
    trial_s += trials[k].wall_s;
  }
  const fs::path out(a.out);
  report::WriteCsv(rows, (out / "trials.csv").string());
  report::WriteCsv(timeline, (out / "timeline.csv").string());
  const std::string command = CanonicalStrategiesCommand(a, p);
  const nlohmann::json timing = {
      {"wall_s", wall_s}, {"threads", threads}, {"trials", specs.size()}, {"trial_s_sum", trial_s}};
  report::WriteJson({{"version", SIGHTLINE_VERSION},
                     {"command", command},
                     {"shard", a.shard},
                     {"timing", timing},
                     {"parameters", p}},
                    (out / "suite.json").string());
  nlohmann::json summary = {
      {"suite", "strategies"}, {"out", a.out}, {"shard", a.shard}, {"trials", specs.size()}};
  if (shards == 1) {
    RenderStrategies(p, rows, timeline, a.out, command, timing, a.plot_script, a.no_figures,
                     {a.out}, threads);
    summary["report"] = (out / "report.md").string();
  } else {
    summary["merge"] = "sightline report merge --out DIR PARTS... (all " + I(shards) + " shards)";
  }
  std::cout << summary.dump(2) << std::endl;
  return kExitOk;
}

// ---------------------------------------------------------- stachniss2005

const std::vector<std::string> kKinds = {"exploration", "place_revisit", "loop_closing",
                                         "camera_revisit", "origin"};

// Three decisions for Fig. 4: the first that chose a loop closing or place
// re-visit (the paper's interesting case), then evenly spread ones, all with
// evaluated candidates.
std::vector<int> PickDecisions(const exploration::LoopResult& r) {
  std::vector<int> evaluated;
  for (const exploration::DecisionRecord& d : r.records) {
    bool any = false;
    for (const exploration::CandidateAction& c : d.decision.candidates) any = any || c.gain;
    if (any && d.decision.choice() != nullptr) evaluated.push_back(d.index);
  }
  std::vector<int> picked;
  for (const exploration::DecisionRecord& d : r.records) {
    const exploration::CandidateAction* c = d.decision.choice();
    if (c &&
        (c->kind == exploration::ActionKind::kLoopClosing ||
         c->kind == exploration::ActionKind::kPlaceRevisit) &&
        std::find(evaluated.begin(), evaluated.end(), d.index) != evaluated.end()) {
      picked.push_back(d.index);
      break;
    }
  }
  for (int q = 0; q < 4 && picked.size() < 3 && !evaluated.empty(); ++q) {
    const int i = evaluated[static_cast<size_t>(q * (evaluated.size() - 1) / 3)];
    if (std::find(picked.begin(), picked.end(), i) == picked.end()) picked.push_back(i);
  }
  for (size_t k = 0; k < evaluated.size() && picked.size() < 3; ++k) {
    if (std::find(picked.begin(), picked.end(), evaluated[k]) == picked.end())
      picked.push_back(evaluated[k]);
  }
  std::sort(picked.begin(), picked.end());
  return picked;
}

int RunStachniss2005(const ExploreSuiteArgs& a) {
  if (!a.baseline.empty()) throw UsageError("--baseline: strategies only");
  Limits limits = LimitsOf(a, kStachnissDefaults);
  if (!std::isfinite(a.laser_range_m))
    throw UsageError("--laser-range: must be a number of metres (0: the world's)");
  if (!std::isfinite(a.odometry_noise_scale) || a.odometry_noise_scale == 0.0)
    throw UsageError("--odometry-noise-scale: must be a positive factor");
  if (a.laser_range_m >= 0.0) limits.laser_range_m = a.laser_range_m;
  if (a.odometry_noise_scale > 0.0) limits.odometry_noise_scale = a.odometry_noise_scale;
  const std::string world_path = a.world.empty() ? FindWorld("loop") : FindWorld(a.world);
  const World world = io::ReadWorldFile(world_path);
  io::EnsureDirectory(a.out);
  const fs::path out(a.out);
  const std::vector<std::string> strategies = {"infogain", "nearest-frontier"};
  std::vector<Trial> trials(strategies.size());
  const auto start = std::chrono::steady_clock::now();
  ParallelFor(static_cast<int>(strategies.size()), a.threads, [&](int k) {
    trials[static_cast<size_t>(k)] =
        RunTrial(world, strategies[static_cast<size_t>(k)], a.seed, limits);
  });
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const exploration::LoopResult& info = trials[0].result;

  // Fig. 5: entropies against time (Stachniss 2005 Eq. 11: the joint
  // entropy is the trajectory's plus the particles' weighted map entropy).
  Table entropy;
  entropy.header = {"decision",           "time_s",        "distance_m", "map_entropy",
                    "trajectory_entropy", "total_entropy", "chosen_kind"};
  for (const exploration::DecisionRecord& d : info.records) {
    const exploration::CandidateAction* c = d.decision.choice();
    entropy.rows.push_back({I(d.index), D(d.time_s), D(d.distance_m), D(d.map_entropy),
                            D(d.trajectory_entropy), D(d.map_entropy + d.trajectory_entropy),
                            c ? exploration::ActionKindName(c->kind) : "done"});
  }
  report::WriteCsv(entropy, (out / "entropy.csv").string());

  // Fig. 4: E[U] = E[I] - alpha * cost of every candidate at three decisions.
  Table utilities;
  utilities.header = {"decision",  "time_s", "index",   "kind",  "label",
                      "gain_nats", "cost",   "utility", "chosen"};
  const std::vector<int> picked = PickDecisions(info);
  for (int i : picked) {
    const exploration::DecisionRecord& d = info.records[static_cast<size_t>(i)];
    for (size_t k = 0; k < d.decision.candidates.size(); ++k) {
      const exploration::CandidateAction& c = d.decision.candidates[k];
      if (!c.gain) continue;
      utilities.rows.push_back({I(d.index), D(d.time_s), I(static_cast<long long>(k)),
                                exploration::ActionKindName(c.kind), Cell(c.label),
                                D(c.gain->total_nats), D(c.cost), D(c.utility),
                                I(static_cast<int>(k) == d.decision.chosen ? 1 : 0)});
    }
  }
  report::WriteCsv(utilities, (out / "utilities.csv").string());

  // Fig. 7: which kinds of action each strategy chose.
  Table actions;
  actions.header = {"strategy"};
  for (const std::string& k : kKinds) actions.header.push_back(k);
  for (const char* c : {"decisions", "distance_m", "explored_fraction", "final_total_entropy"})
    actions.header.push_back(c);
  for (size_t s = 0; s < strategies.size(); ++s) {
    const exploration::LoopResult& r = trials[s].result;
    std::map<std::string, int> counts;
    for (const exploration::DecisionRecord& d : r.records) {
      if (const exploration::CandidateAction* c = d.decision.choice())
        ++counts[exploration::ActionKindName(c->kind)];
    }
    std::vector<std::string> row = {strategies[s]};
    for (const std::string& k : kKinds) row.push_back(I(counts[k]));
    const double h = r.records.empty()
                         ? 0.0
                         : r.records.back().map_entropy + r.records.back().trajectory_entropy;
    row.push_back(I(static_cast<long long>(r.records.size())));
    row.push_back(D(r.distance_m));
    row.push_back(D(r.final_score.explored_fraction));
    row.push_back(D(h));
    actions.rows.push_back(row);
  }
  report::WriteCsv(actions, (out / "actions.csv").string());

  std::string command = "sightline report --suite stachniss2005 --out " + a.out + " --world " +
                        WorldLabel(world_path) + " --seed " + I(static_cast<long long>(a.seed)) +
                        " --max-distance " + D(limits.max_distance_m) + " --max-decisions " +
                        I(limits.max_decisions) + " --particles " + I(limits.particles) +
                        " --alpha " + D(limits.alpha);
  command += " --laser-range " + D(limits.laser_range_m) + " --odometry-noise-scale " +
             D(limits.odometry_noise_scale);
  report::WriteJson({{"version", SIGHTLINE_VERSION},
                     {"command", command},
                     {"timing", {{"wall_s", wall_s}}},
                     {"parameters",
                      {{"suite", "stachniss2005"},
                       {"world", world_path},
                       {"seed", a.seed},
                       {"max_distance_m", limits.max_distance_m},
                       {"max_decisions", limits.max_decisions},
                       {"particles", limits.particles},
                       {"alpha", limits.alpha},
                       {"laser_range_m", limits.laser_range_m > 0.0 ? limits.laser_range_m
                                                                    : world.laser.max_range_m},
                       {"odometry_noise_scale", limits.odometry_noise_scale}}}},
                    (out / "suite.json").string());
  const std::string figures = report::DrawFigures(
      report::FindShipped(a.plot_script, "SIGHTLINE_SOURCE_DIR", ".", kStachnissScript),
      kStachnissScript, a.out, a.no_figures);
  if (!figures.empty()) std::cerr << "sightline report: figures " << figures << "\n";

  std::ostringstream md;
  md << "# Stachniss, Grisetti & Burgard 2005 on the " << world.name << " world\n\n"
     << "- command: `" << command << "`\n- version: " << SIGHTLINE_VERSION << "\n- seed: " << a.seed
     << " (simulator and filters; both strategies)\n- " << Fmt(wall_s, "%.0f") << " s wall\n\n"
     << "## Entropy against time (Fig. 5)\n\n"
     << "infogain: " << info.records.size() << " decisions, " << Fmt(info.distance_m, "%.1f")
     << " m, stop: " << info.stop_reason << ". ";
  if (!info.records.empty()) {
    const auto& f = info.records.front();
    const auto& l = info.records.back();
    md << "Total entropy " << Fmt(f.map_entropy + f.trajectory_entropy, "%.1f") << " -> "
       << Fmt(l.map_entropy + l.trajectory_entropy, "%.1f") << " nats (map "
       << Fmt(f.map_entropy, "%.1f") << " -> " << Fmt(l.map_entropy, "%.1f") << ", trajectory "
       << Fmt(f.trajectory_entropy, "%.1f") << " -> " << Fmt(l.trajectory_entropy, "%.1f") << "). ";
    int closings = 0;
    for (const auto& r : entropy.rows) closings += r.back() == "loop_closing" ? 1 : 0;
    if (closings == 0) {
      md << "No loop-closing action was chosen in this run.";
    } else {
      md << closings << " loop-closing action(s) chosen (marked in the figure).";
    }
    // What each closing did: trajectory entropy and the best particle's
    // position error at its decision and at the next one (after driving it).
    double largest_drop = 0.0;
    bool any_after = false;
    for (size_t i = 0; i < info.records.size(); ++i) {
      const exploration::CandidateAction* c = info.records[i].decision.choice();
      if (c == nullptr || c->kind != exploration::ActionKind::kLoopClosing) continue;
      const auto& b = info.records[i];
      md << "\n\n- Loop closing at decision " << b.index << " (" << Fmt(b.time_s, "%.0f") << " s, "
         << Fmt(b.distance_m, "%.0f") << " m): ";
      if (i + 1 == info.records.size()) {
        md << "the run ended with it.";
        continue;
      }
      const auto& n = info.records[i + 1];
      any_after = true;
      largest_drop = std::max(largest_drop, std::abs(b.trajectory_entropy - n.trajectory_entropy));
      md << "trajectory entropy " << Fmt(b.trajectory_entropy, "%.2f") << " -> "
         << Fmt(n.trajectory_entropy, "%.2f") << " nats, position error "
         << Fmt(b.truth.pose_error_m, "%.2f") << " -> " << Fmt(n.truth.pose_error_m, "%.2f")
         << " m.";
    }
    double h_min = f.trajectory_entropy, h_max = f.trajectory_entropy;
    for (const auto& r : info.records) {
      h_min = std::min(h_min, r.trajectory_entropy);
      h_max = std::max(h_max, r.trajectory_entropy);
    }
    // Against the paper: their trajectory entropy climbs while the robot
    // explores and falls sharply when the loop is closed.
    md << "\n\nCompared with the paper (Fig. 5: the trajectory entropy climbs while the robot "
          "explores and falls when it closes the loop): here the trajectory entropy stays within "
       << Fmt(h_min, "%.2f") << " .. " << Fmt(h_max, "%.2f") << " nats";
    if (any_after)
      md << " and a closing changes it by at most " << Fmt(largest_drop, "%.2f") << " nats";
    md << ", while the map entropy falls by " << Fmt(f.map_entropy - l.map_entropy, "%.1f")
       << " nats.";
    // The trajectory entropy is the particles' spread: held against the
    // true error, it says whether the filter knows how lost it is.
    size_t worst = 0;
    std::vector<double> ratios;
    for (size_t i = 0; i < info.records.size(); ++i) {
      const auto& r = info.records[i];
      if (r.truth.pose_error_m > info.records[worst].truth.pose_error_m) worst = i;
      if (r.pose_stddev_m > 0.0) ratios.push_back(r.truth.pose_error_m / r.pose_stddev_m);
    }
    // The largest fall of the trajectory entropy between two decisions: a
    // loop closed whatever the action was called (an exploration path can
    // come back onto mapped ground).
    size_t fall = 0;
    for (size_t i = 1; i < info.records.size(); ++i) {
      const double d = info.records[i - 1].trajectory_entropy - info.records[i].trajectory_entropy;
      const double best = fall == 0 ? 0.0
                                    : info.records[fall - 1].trajectory_entropy -
                                          info.records[fall].trajectory_entropy;
      if (d > best) fall = i;
    }
    // Falls below 0.01 nats are rounding, not a loop closed.
    if (fall > 0 &&
        info.records[fall - 1].trajectory_entropy - info.records[fall].trajectory_entropy >= 0.01) {
      const auto& b = info.records[fall - 1];
      const auto& n = info.records[fall];
      const exploration::CandidateAction* c = b.decision.choice();
      md << " Its largest fall, " << Fmt(b.trajectory_entropy, "%.2f") << " -> "
         << Fmt(n.trajectory_entropy, "%.2f") << " nats, came with decision " << b.index << " ("
         << (c ? std::string(exploration::ActionKindName(c->kind)) + " '" + c->label + "', " +
                     Fmt(c->length_m, "%.0f") + " m"
               : std::string("no action"))
         << "): position error " << Fmt(b.truth.pose_error_m, "%.2f") << " -> "
         << Fmt(n.truth.pose_error_m, "%.2f") << " m, particle spread "
         << Fmt(b.pose_stddev_m, "%.2f") << " -> " << Fmt(n.pose_stddev_m, "%.2f") << " m.";
    }
    const auto& w = info.records[worst];
    md << " The best particle's position error peaked at " << Fmt(w.truth.pose_error_m, "%.2f")
       << " m (decision " << w.index << ") where the particles' own position spread was "
       << Fmt(w.pose_stddev_m, "%.2f") << " m";
    if (!ratios.empty())
      md << "; over the run the error was a median " << Fmt(Median(ratios), "%.1f")
         << " times the spread";
    md << ".";
    if (h_max - h_min < 1.0) {
      md << " A flat trajectory term is what exploration's RBPF gives: its Laplace proposal (a "
            "Gaussian at each particle's scan-matched pose, with the odometry prior) keeps the "
            "particles close together, closer than the error they share (when the error is "
            "several times the spread, the filter is overconfident), so the pose posterior does "
            "not spread as the paper's did, and the map term carries the choice of actions.";
    }
  }
  md << "\n\n"
     << (figures.empty() ? "![entropy](fig5_entropy.png)\n\n" : "")
     << "## Expected utilities at three decisions (Fig. 4)\n\nDecisions";
  for (int i : picked) md << " " << i;
  md << "; E[U] = E[I] - alpha * cost per candidate, the chosen one marked.\n\n"
     << (figures.empty() ? "![utilities](fig4_utilities.png)\n\n" : "")
     << "## Actions chosen by strategy (Fig. 7)\n\n";
  std::vector<std::vector<std::string>> rows;
  for (const auto& r : actions.rows) rows.push_back(r);
  md << report::MarkdownTable(actions.header, rows) << "\n"
     << (figures.empty() ? "![actions](fig7_actions.png)\n\n" : "Figures " + figures + ".\n\n")
     << "Files: `entropy.csv`, `utilities.csv`, `actions.csv`, `suite.json`; figures by `"
     << kStachnissScript << "` (PNG + SVG).\n";
  io::TextWriter w((out / "report.md").string());
  w.Write(md.str());
  w.Commit();
  std::cout << nlohmann::json({{"suite", "stachniss2005"},
                               {"out", a.out},
                               {"decisions", info.records.size()},
                               {"report", (out / "report.md").string()}})
                   .dump(2)
            << std::endl;
  return kExitOk;
}

}  // namespace

void AddExploreSuiteOptions(CLI::App* report, ExploreSuiteArgs* args) {
  report
      ->add_option("--worlds", args->worlds,
                   "strategies: comma list of shipped world names or world.yaml paths")
      ->capture_default_str();
  report->add_option("--strategies", args->strategies, "strategies: comma list (default: all)");
  report->add_option("--baseline", args->baseline,
                     "strategies: the strategy the others are paired against at comparable "
                     "distance (default: nearest-frontier if run, else the first)");
  report->add_option("--max-distance", args->max_distance_m,
                     "strategies, stachniss2005: metres per trial (default " +
                         D(kStrategiesDefaults.max_distance_m) + ", " +
                         D(kStachnissDefaults.max_distance_m) + ")");
  report->add_option("--max-decisions", args->max_decisions,
                     "strategies, stachniss2005: decisions per trial (default " +
                         I(kStrategiesDefaults.max_decisions) + ", " +
                         I(kStachnissDefaults.max_decisions) + ")");
  report->add_option("--particles", args->particles,
                     "strategies, stachniss2005: RBPF particles (default " +
                         I(kStrategiesDefaults.particles) + ", " + I(kStachnissDefaults.particles) +
                         ")");
  report
      ->add_option("--alpha", args->alpha,
                   "strategies, stachniss2005: infogain's cost weight and astar's alpha "
                   "(default: each strategy's own, infogain " +
                       D(exploration::DefaultAlpha("infogain")) + ", astar " +
                       D(exploration::DefaultAlpha("astar")) + "; stachniss2005 " +
                       D(kStachnissDefaults.alpha) + ")")
      ->check(FiniteNumber(0.0, false));
  report->add_flag("--laser-graph,!--no-laser-graph", args->laser_graph,
                   "strategies: also compare every pair with the laser pose-graph back end "
                   "(on by default; each trial is saved under runs/ for it)");
  report->add_option("--world", args->world, "stachniss2005: world (default: loop)");
  report->add_option("--seed", args->seed, "stachniss2005: seed")->capture_default_str();
  report
      ->add_option("--laser-range", args->laser_range_m,
                   "stachniss2005: the laser's range, m (default 4, the paper's short "
                   "laser; 0: the world's)")
      ->check(FiniteNumber(0.0, false));
  report
      ->add_option("--odometry-noise-scale", args->odometry_noise_scale,
                   "stachniss2005: multiply the robot's odometry noise and the filters' motion "
                   "models by this (default 3)")
      ->check(FiniteNumber(0.0, true));
}

bool IsExploreSuite(const std::string& suite) {
  return suite == "strategies" || suite == "stachniss2005";
}

int RunExploreSuite(const ExploreSuiteArgs& args) {
  return args.suite == "strategies" ? RunStrategies(args) : RunStachniss2005(args);
}

bool MergeExploreSuite(const std::vector<std::string>& parts, const std::string& out,
                       const std::string& plot_script, bool no_figures, int* exit_code) {
  const auto manifest = [](const std::string& part) {
    const std::string path = (fs::path(part) / "suite.json").string();
    std::ifstream in(path);
    if (!in) throw InputError(path, 0, "cannot read the shard's suite.json");
    try {
      return std::make_pair(path, nlohmann::json::parse(in));
    } catch (const std::exception& e) {
      throw InputError(path, 0, std::string("not JSON: ") + e.what());
    }
  };
  const auto first = manifest(parts.front());
  if (!first.second.contains("parameters") ||
      first.second["parameters"].value("suite", "") != "strategies") {
    return false;
  }
  const nlohmann::json p = first.second["parameters"];
  Table trials, timeline;
  trials.header = kTrialHeader;
  timeline.header = kTimelineHeader;
  std::set<int> seen;
  int shards = 0;
  for (const std::string& part : parts) {
    const auto [path, j] = manifest(part);
    if (!j.contains("parameters") || j["parameters"] != p) {
      throw InputError(path, 0,
                       "the suite's parameters differ from those of " + parts.front() +
                           " (a part of another suite)");
    }
    const auto [k, n] = report::ParseShard(j.value("shard", "1/1"));
    if (shards != 0 && n != shards) throw InputError(path, 0, "shards of different splits");
    shards = n;
    if (!seen.insert(k).second) throw InputError(path, 0, "shard " + I(k) + " is given twice");
    for (auto [name, table] :
         {std::make_pair("trials.csv", &trials), std::make_pair("timeline.csv", &timeline)}) {
      const Table t = report::ReadCsv((fs::path(part) / name).string());
      if (t.header != table->header) throw InputError(t.path, 1, "unexpected columns");
      table->rows.insert(table->rows.end(), t.rows.begin(), t.rows.end());
    }
  }
  if (static_cast<int>(seen.size()) != shards)
    throw InputError("report merge: " + I(shards - static_cast<int>(seen.size())) +
                     " shard(s) missing");
  SortRows(p, &trials);
  SortRows(p, &timeline);
  io::EnsureDirectory(out);
  report::WriteCsv(trials, (fs::path(out) / "trials.csv").string());
  report::WriteCsv(timeline, (fs::path(out) / "timeline.csv").string());
  std::string command = "sightline report merge --out " + out;
  for (const std::string& part : parts) command += " " + part;
  report::WriteJson({{"version", SIGHTLINE_VERSION},
                     {"command", command},
                     {"shard", "1/1"},
                     {"timing", {{"parts", parts.size()}}},
                     {"parameters", p}},
                    (fs::path(out) / "suite.json").string());
  RenderStrategies(p, trials, timeline, out, command, {{"parts", parts.size()}}, plot_script,
                   no_figures, parts,
                   static_cast<int>(std::max(1u, std::thread::hardware_concurrency())));
  std::cout << nlohmann::json({{"suite", "strategies"},
                               {"out", out},
                               {"parts", parts.size()},
                               {"report", (fs::path(out) / "report.md").string()}})
                   .dump(2)
            << std::endl;
  *exit_code = kExitOk;
  return true;
}

}  // namespace sightline::cli
