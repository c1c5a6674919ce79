// sightline report: strategy comparison reports (issue #7).
//
//   sightline report --suite meger2008 --out DIR [--sizes 5:35:5] [--instances 20]
//                    [--seeds S...] [--shard K/N] [--threads T] [--quick] ...
//   sightline report merge --out DIR PARTS...
//
// meger2008 reproduces the experiments of Meger, Rekleitis & Dudek 2008
// (Sec. V-C, V-D; exploration/graph/meger2008_suite.h) on seeded graph
// worlds: for every size and instance one single-path task (Fig. 6) and one
// task per exploration strategy (Fig. 7), run in parallel, each deterministic
// by its seed whatever the thread count. DIR receives the raw results
// (single_path.csv, exploration.csv, steps.csv: one row per trial, per step
// for instance 0), their means and standard errors (summary_*.csv), the
// suite's parameters and timings (suite.json), the figures (PNG + SVG, by
// tools/report/plot_meger2008.py when python3 with matplotlib is there) and
// report.md, which states the paper's findings against the numbers.
//
// --shard K/N runs every N-th world (K-th of N slices) and writes the raw
// files and suite.json only; `report merge` checks that the parts are the
// slices of one suite, each once, and writes what the unsharded run writes
// (the raw CSVs byte for byte).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>
#include <sstream>
#include <thread>
#include <tuple>

#include "estimation/geometry/parallel.h"
#include "exploration/graph/meger2008_suite.h"
#include "frontends/io/map_server.h"
#include "frontends/io/text_io.h"
#include "tools/sightline/cmd_report_explore.h"
#include "tools/sightline/command.h"
#include "tools/sightline/progress.h"
#include "tools/sightline/report_common.h"

namespace sightline::cli {

namespace {

namespace fs = std::filesystem;
using exploration::ExplorationRow;
using exploration::Meger2008Experiment;
using exploration::Meger2008Options;
using exploration::Meger2008Task;
using exploration::SinglePathRow;
using report::DrawFigures;
using report::FindShipped;
using report::Fmt;
using report::MarkdownTable;
using report::ParseShard;
using report::PlusMinus;
using report::ReadCsv;
using report::Stat;
using report::Summarize;
using report::Table;
using report::UsageError;
using report::WriteCsv;
using report::WriteJson;

constexpr const char* kSuiteName = "meger2008";
constexpr const char* kHospitalMap = "maps/hospital/hospital_trinary.yaml";
constexpr const char* kPlotScript = "tools/report/plot_meger2008.py";

struct ReportArgs {
  std::string suite;
  std::string out;
  std::string sizes = "5:35:5";
  int instances = 20;
  std::vector<uint64_t> seeds;
  std::string shard = "1/1";
  int threads = 0;
  bool quick = false;
  double exploration_alpha = Meger2008Options().exploration_alpha;
  int max_traversals = Meger2008Options::DefaultSearch().max_traversals;
  std::string hospital_map;
  std::string plot_script;
  bool no_figures = false;
  ExploreSuiteArgs explore;  // --suite strategies | stachniss2005 (cmd_report_explore.h)
};

struct MergeArgs {
  std::string out;
  std::vector<std::string> parts;
  std::string plot_script;
  bool no_figures = false;
};

// ------------------------------------------------------------- raw tables

const std::vector<std::string> kSinglePathHeader = {"size",
                                                    "instance",
                                                    "instance_seed",
                                                    "world_seed",
                                                    "graph",
                                                    "alpha",
                                                    "start",
                                                    "goal",
                                                    "known_nodes",
                                                    "route_hops",
                                                    "route",
                                                    "distance_m",
                                                    "shortest_distance_m",
                                                    "planned_final_trace",
                                                    "final_robot_trace",
                                                    "final_map_sqrt_trace",
                                                    "expansions",
                                                    "traversals",
                                                    "termination"};
const std::vector<std::string> kExplorationHeader = {"size",
                                                     "instance",
                                                     "instance_seed",
                                                     "world_seed",
                                                     "graph",
                                                     "strategy",
                                                     "distance_m",
                                                     "final_robot_trace",
                                                     "final_map_sqrt_trace",
                                                     "nodes",
                                                     "nodes_visited",
                                                     "cameras_mapped",
                                                     "camera_position_error_mean_m",
                                                     "camera_position_error_max_m",
                                                     "camera_rotation_error_mean_deg",
                                                     "edges_driven",
                                                     "ekf_updates",
                                                     "ekf_gated",
                                                     "planner_calls",
                                                     "planner_expansions",
                                                     "planner_traversals",
                                                     "planner_budget_exhausted"};
const std::vector<std::string> kStepsHeader = {
    "size",     "instance",   "strategy",    "step",           "node",
    "new_node", "distance_m", "robot_trace", "map_sqrt_trace", "cameras_mapped"};

// Measurements to 6 significant digits (the summaries are computed from the
// CSV text, so a merged run and an unsharded one agree to the last digit).
std::string D(double v) { return io::FormatShort(v); }
std::string I(long long v) { return std::to_string(v); }

std::vector<std::string> SinglePathCells(const SinglePathRow& r, uint64_t instance_seed) {
  std::string route;
  for (size_t i = 0; i < r.route.size(); ++i) route += (i > 0 ? "-" : "") + I(r.route[i]);
  return {I(r.size),
          I(r.instance),
          std::to_string(instance_seed),
          std::to_string(r.world_seed),
          exploration::GraphKindName(r.kind),
          D(r.alpha),
          I(r.start),
          I(r.goal),
          I(r.known_nodes),
          I(static_cast<long long>(r.route.size()) - 1),
          route,
          D(r.distance_m),
          D(r.shortest_distance_m),
          D(r.planned_final_trace),
          D(r.final_robot_trace),
          D(r.final_map_sqrt_trace),
          I(r.expansions),
          I(r.traversals),
          exploration::TerminationName(r.termination)};
}

std::vector<std::string> ExplorationCells(const ExplorationRow& r, uint64_t instance_seed) {
  const exploration::TrialResult& t = r.result;
  return {I(r.size),
          I(r.instance),
          std::to_string(instance_seed),
          std::to_string(r.world_seed),
          exploration::GraphKindName(r.kind),
          r.strategy,
          D(t.distance_m),
          D(t.final_robot_trace),
          D(t.final_map_sqrt_trace),
          I(t.nodes),
          I(t.nodes_visited),
          I(t.cameras_mapped),
          D(t.camera_position_error_mean_m),
          D(t.camera_position_error_max_m),
          D(t.camera_rotation_error_mean_deg),
          I(t.edges_driven),
          I(t.ekf_updates),
          I(t.ekf_gated),
          I(r.stats.planner_calls),
          I(r.stats.expansions),
          I(r.stats.traversals),
          I(r.stats.budget_exhausted)};
}

// The canonical row order: size, instance, then alpha / strategy / step in
// the suite's order.
struct SuiteOrder {
  std::vector<double> alphas;
  std::vector<std::string> strategies;

  std::array<double, 4> Key(const Table& t, size_t row) const {
    const auto has = [&](const char* c) {
      return std::find(t.header.begin(), t.header.end(), c) != t.header.end();
    };
    double third = 0.0, fourth = 0.0;
    if (has("strategy")) {
      const std::string& s = t.Str(row, "strategy");
      third = static_cast<double>(std::find(strategies.begin(), strategies.end(), s) -
                                  strategies.begin());
      if (has("step")) fourth = t.Num(row, "step");
    } else {
      const double a = t.Num(row, "alpha");
      third = static_cast<double>(std::find(alphas.begin(), alphas.end(), a) - alphas.begin());
    }
    return {t.Num(row, "size"), t.Num(row, "instance"), third, fourth};
  }
  void Sort(Table* t) const {
    std::vector<size_t> order(t->rows.size());
    std::iota(order.begin(), order.end(), 0);
    std::vector<std::array<double, 4>> keys;
    for (size_t i = 0; i < t->rows.size(); ++i) keys.push_back(Key(*t, i));
    std::stable_sort(order.begin(), order.end(),
                     [&](size_t a, size_t b) { return keys[a] < keys[b]; });
    std::vector<std::vector<std::string>> rows;
    for (size_t i : order) rows.push_back(std::move(t->rows[i]));
    t->rows = std::move(rows);
  }
};

std::vector<std::string> StrategyNames() {
  std::vector<std::string> names;
  for (Meger2008Experiment e : exploration::ExplorationExperiments()) {
    names.push_back(exploration::ExperimentName(e));
  }
  return names;
}

// ------------------------------------------------------------ statistics

// Values of 'column' of the rows that match every (column, value) filter.
std::vector<double> Select(const Table& t, const std::string& column,
                           const std::vector<std::pair<std::string, std::string>>& filters) {
  std::vector<double> out;
  for (size_t i = 0; i < t.rows.size(); ++i) {
    bool match = true;
    for (const auto& [c, v] : filters) match = match && t.Str(i, c) == v;
    if (match) out.push_back(t.Num(i, column));
  }
  return out;
}

// The results of a complete suite, ready to summarize and render.
struct SuiteResults {
  nlohmann::json parameters;
  std::vector<int> sizes;
  std::vector<std::string> alpha_texts;  // as written in the CSV
  std::vector<std::string> strategies;
  Table single_path, exploration, steps;
};

Table SummarySinglePath(const SuiteResults& s) {
  Table t;
  t.header = {"size",
              "alpha",
              "n",
              "distance_mean_m",
              "distance_se_m",
              "final_robot_trace_mean",
              "final_robot_trace_se",
              "planned_final_trace_mean",
              "shortest_distance_mean_m",
              "routes_not_shortest"};
  for (int size : s.sizes) {
    for (const std::string& a : s.alpha_texts) {
      const std::vector<std::pair<std::string, std::string>> f = {{"size", I(size)}, {"alpha", a}};
      const Stat d = Summarize(Select(s.single_path, "distance_m", f));
      const Stat tr = Summarize(Select(s.single_path, "final_robot_trace", f));
      const Stat pl = Summarize(Select(s.single_path, "planned_final_trace", f));
      const Stat sp = Summarize(Select(s.single_path, "shortest_distance_m", f));
      const std::vector<double> dist = Select(s.single_path, "distance_m", f);
      const std::vector<double> shortest = Select(s.single_path, "shortest_distance_m", f);
      int longer = 0;
      for (size_t i = 0; i < dist.size(); ++i) longer += dist[i] > shortest[i] + 1e-9;
      t.rows.push_back({I(size), a, I(d.n), D(d.mean), D(d.se), D(tr.mean), D(tr.se), D(pl.mean),
                        D(sp.mean), I(longer)});
    }
  }
  return t;
}

Table SummaryExploration(const SuiteResults& s, bool by_graph) {
  Table t;
  t.header = {"size",
              "strategy",
              "n",
              "distance_mean_m",
              "distance_se_m",
              "map_sqrt_trace_mean",
              "map_sqrt_trace_se",
              "robot_trace_mean",
              "robot_trace_se",
              "camera_position_error_mean_m",
              "camera_rotation_error_mean_deg"};
  if (by_graph) t.header.insert(t.header.begin() + 1, "graph");
  const std::vector<std::string> graphs =
      by_graph ? std::vector<std::string>{"complete", "delaunay", "hospital"}
               : std::vector<std::string>{""};
  for (int size : s.sizes) {
    for (const std::string& g : graphs) {
      for (const std::string& name : s.strategies) {
        std::vector<std::pair<std::string, std::string>> f = {{"size", I(size)},
                                                              {"strategy", name}};
        if (by_graph) f.push_back({"graph", g});
        const Stat d = Summarize(Select(s.exploration, "distance_m", f));
        if (d.n == 0) continue;
        const Stat m = Summarize(Select(s.exploration, "final_map_sqrt_trace", f));
        const Stat r = Summarize(Select(s.exploration, "final_robot_trace", f));
        const Stat p = Summarize(Select(s.exploration, "camera_position_error_mean_m", f));
        const Stat q = Summarize(Select(s.exploration, "camera_rotation_error_mean_deg", f));
        std::vector<std::string> row = {I(size), name,      I(d.n),  D(d.mean), D(d.se),  D(m.mean),
                                        D(m.se), D(r.mean), D(r.se), D(p.mean), D(q.mean)};
        if (by_graph) row.insert(row.begin() + 1, g);
        t.rows.push_back(row);
      }
    }
  }
  return t;
}

// --------------------------------------------------------------- findings

struct Finding {
  std::string claim;  // the paper's
  bool holds = false;
  std::string numbers;
  std::string why;  // when it does not hold, or what to keep in mind
};

std::vector<Finding> CheckFindings(const SuiteResults& s) {
  std::vector<Finding> out;
  // Pooled over every size and instance.
  std::map<std::string, Stat> dist, trace;
  for (const std::string& a : s.alpha_texts) {
    dist[a] = Summarize(Select(s.single_path, "distance_m", {{"alpha", a}}));
    trace[a] = Summarize(Select(s.single_path, "final_robot_trace", {{"alpha", a}}));
  }
  const auto has = [&](const std::string& a) { return dist.count(a) > 0 && dist[a].n > 0; };
  const std::string lo = s.alpha_texts.front(), hi = s.alpha_texts.back();
  {
    Finding f;
    f.claim = "Distance grows gracefully as alpha falls (no catastrophic degradation)";
    bool monotone = true;
    std::string list;
    for (size_t k = 0; k < s.alpha_texts.size(); ++k) {
      const std::string& a = s.alpha_texts[k];
      list += (k > 0 ? ", " : "") + std::string("alpha ") + a + ": " + PlusMinus(dist[a], "%.2f") +
              " m";
      if (k > 0) monotone = monotone && dist[s.alpha_texts[k - 1]].mean >= dist[a].mean - 1e-9;
    }
    const double ratio = dist[lo].mean / std::max(1e-12, dist[hi].mean);
    f.holds = monotone && ratio <= 1.5;
    f.numbers = "mean route length over all sizes " + list + "; alpha " + lo + " drives " +
                Fmt(100.0 * (ratio - 1.0), "%.1f") + " % farther than alpha " + hi;
    if (!monotone) f.why = "the mean length is not monotone in alpha";
    if (ratio > 1.5) f.why = "the detours of low alpha more than half again the shortest distance";
    out.push_back(f);
  }
  if (has("1") && has("0.9") && has(lo)) {
    const double t1 = trace["1"].mean, t09 = trace["0.9"].mean, tlo = trace[lo].mean;
    Finding f;
    f.claim = "alpha < 1 reduces the final robot uncertainty sharply compared with alpha = 1";
    const double cut = 1.0 - tlo / std::max(1e-300, t1);
    f.holds = cut >= 0.2;
    f.numbers = "mean trace on arrival: alpha 1: " + PlusMinus(trace["1"], "%.4f") +
                ", 0.9: " + PlusMinus(trace["0.9"], "%.4f") + ", " + lo + ": " +
                PlusMinus(trace[lo], "%.4f") + " (alpha " + lo + " " + Fmt(100.0 * cut, "%.0f") +
                " % below alpha 1)";
    if (!f.holds) {
      f.why =
          "in these worlds every node is a camera, so even the shortest route relocalizes at "
          "each known node it passes; a detour can only pick better-mapped cameras or a "
          "shorter last edge into the new node";
    }
    out.push_back(f);
    Finding g;
    g.claim = "most of that reduction comes between alpha = 1.0 and alpha = 0.9";
    const double share = (t1 - t09) / std::max(1e-300, t1 - tlo);
    g.holds = t1 > tlo && share > 0.5;
    g.numbers = "alpha 1 -> 0.9 gives " + Fmt(100.0 * share, "%.0f") +
                " % of the reduction from alpha 1 to alpha " + lo;
    if (!g.holds) {
      g.why =
          "the weight of the uncertainty term depends on the normalizers of Eq. 2, which the "
          "paper leaves as \"a rough estimate of its maximum possible value\". Ours (maxdist: "
          "the longest shortest route of the known graph; maxuncert: the robot's trace plus what "
          "odometry adds over maxdist) make alpha = 0.9 accept a detour only if it cuts the "
          "trace by nine times the detour's share of maxdist, in units of maxuncert; few "
          "detours do, so alpha = 0.9 mostly keeps the shortest route and the gain comes at "
          "lower alpha";
    }
    out.push_back(g);
  }
  // Global exploration.
  const auto stat = [&](const std::string& name, const std::string& column, int size) {
    std::vector<std::pair<std::string, std::string>> f = {{"strategy", name}};
    if (size > 0) f.push_back({"size", I(size)});
    return Summarize(Select(s.exploration, column, f));
  };
  const auto extreme_at_every_size = [&](const std::string& name, const std::string& column,
                                         bool least, std::string* failed) {
    bool all = true;
    for (int size : s.sizes) {
      const double v = stat(name, column, size).mean;
      for (const std::string& other : s.strategies) {
        if (other == name) continue;
        const double w = stat(other, column, size).mean;
        if (least ? w < v : w > v) {
          all = false;
          *failed +=
              (failed->empty() ? "" : ", ") + std::string("size ") + I(size) + " (" + other + ")";
        }
      }
    }
    return all;
  };
  const auto pooled = [&](const std::string& column, const char* format) {
    std::string list;
    for (const std::string& name : s.strategies) {
      list += (list.empty() ? "" : ", ") + name + ": " + PlusMinus(stat(name, column, 0), format);
    }
    return list;
  };
  {
    Finding f;
    f.claim = "depth-first travels least";
    std::string failed;
    f.holds = extreme_at_every_size("dfs", "distance_m", true, &failed);
    f.numbers = "mean total distance over all sizes, m: " + pooled("distance_m", "%.0f");
    if (!f.holds) f.why = "not the least at " + failed;
    out.push_back(f);
  }
  {
    Finding f;
    f.claim = "... but ends most uncertain";
    std::string failed;
    f.holds = extreme_at_every_size("dfs", "final_map_sqrt_trace", false, &failed);
    f.numbers = "mean final sqrt(trace) of the map covariance over all sizes: " +
                pooled("final_map_sqrt_trace", "%.3f");
    if (!f.holds) f.why = "not the most uncertain at " + failed;
    out.push_back(f);
  }
  {
    Finding f;
    f.claim = "return-to-origin travels most";
    std::string failed;
    f.holds = extreme_at_every_size("return-to-origin", "distance_m", false, &failed);
    f.numbers = "see the distances above";
    if (!f.holds) f.why = "not the most at " + failed;
    out.push_back(f);
  }
  // Where A*'s mean lies between two other strategies' (0: at 'from').
  const auto between = [&](const std::string& column, const std::string& from,
                           const std::string& to) {
    const double a = stat("astar", column, 0).mean, f = stat(from, column, 0).mean;
    return (a - f) / std::max(1e-300, stat(to, column, 0).mean - f);
  };
  {
    const double u = between("final_map_sqrt_trace", "return-to-origin", "dfs");
    Finding f;
    f.claim = "A* reaches an uncertainty close to return-to-origin's";
    f.holds = u <= 1.0 / 3.0;
    f.numbers = "A*'s map uncertainty lies " + Fmt(100.0 * u, "%.0f") +
                " % of the way from return-to-origin's to depth-first's";
    const Stat n = stat("return-to-nearest", "final_map_sqrt_trace", 0);
    if (!f.holds) {
      f.why = "A* plans each approach to a new node (alpha = " +
              Fmt(s.parameters.value("exploration_alpha", 0.5), "%.2g") +
              "; the paper does not give its value) but never goes back for the cameras it "
              "leaves behind, while return-to-origin re-observes the best-mapped camera after "
              "every new one and so ties each new camera to it (return-to-nearest: " +
              Fmt(n.mean, "%.3f") + ")";
    }
    out.push_back(f);
    const double v = between("distance_m", "dfs", "return-to-origin");
    Finding g;
    g.claim = "... with a distance close to depth-first's";
    g.holds = v <= 1.0 / 3.0;
    g.numbers = "A*'s distance lies " + Fmt(100.0 * v, "%.0f") +
                " % of the way from depth-first's to return-to-origin's";
    if (!g.holds) {
      g.why =
          "A* goes to the targets in breadth-first order, which jumps across the network "
          "far more than depth-first's walk to the nearest unvisited neighbour";
    }
    out.push_back(g);
  }
  return out;
}

// ----------------------------------------------------------------- report

struct RenderInputs {
  std::string command;
  std::string version = SIGHTLINE_VERSION;
  nlohmann::json timing;
  std::string figures_status;  // empty: figures written
};

std::string RenderReport(const SuiteResults& s, const Table& single, const Table& explore,
                         const Table& by_graph, const RenderInputs& in) {
  const nlohmann::json& p = s.parameters;
  std::ostringstream md;
  md << "# Meger et al. 2008, reproduced: heuristic search planning on camera graphs\n\n"
     << "Meger, Rekleitis & Dudek, *Heuristic Search Planning to Reduce Exploration "
        "Uncertainty* (IROS 2008), Sec. V-C (Fig. 6) and V-D (Fig. 7), on seeded graph worlds "
        "with the project's simulator and camera-network EKF (`exploration/graph/`).\n\n"
     << "- command: `" << in.command << "`\n"
     << "- version: sightline " << in.version << "\n"
     << "- sizes (landmarks = camera nodes): ";
  for (size_t i = 0; i < s.sizes.size(); ++i) md << (i > 0 ? ", " : "") << s.sizes[i];
  md << "; instances per size: " << p["instance_seeds"].size() << "\n- instance seeds: ";
  for (size_t i = 0; i < p["instance_seeds"].size(); ++i) {
    md << (i > 0 ? ", " : "") << p["instance_seeds"][i].get<uint64_t>();
  }
  md << " (instance i is a complete, Delaunay or hospital graph for i mod 3 = 0, 1, 2; the "
        "world seed of each (size, instance) is in the CSVs)\n\n";

  md << "## Setup\n\n"
     << "- Worlds (Sec. V-B): " << p["world"]["area_per_node_m2"].get<double>()
     << " m² of floor per camera node (seven cameras along a hallway some 50 m across), nodes "
        "at least "
     << p["world"]["min_separation_m"].get<double>()
     << " m apart; complete graphs and Delaunay triangulations (Bowyer-Watson) on open floor; "
        "hospital graphs on the AWS hospital floor plan (`data/maps/hospital`), visible "
        "triangulation edges with room for the robot. Each node hosts a 640x480, 70° camera "
     << p["world"]["camera_height_m"].get<double>() << " m up, "
     << p["world"]["camera_offset_m"].get<double>()
     << " m from its node, looking at it; the robot carries "
     << p["world"]["target_faces"].get<int>() << " tags of "
     << p["world"]["tag_size_m"].get<double>() << " m around a mast.\n"
     << "- Sensing: the simulator (`frontends/sim`) reads odometry every "
     << p["world"]["odometry_step_m"].get<double>()
     << " m of a straight drive and once per turn (Table 5.6 alphas "
     << p["world"]["odometry_alphas"].dump() << "), cameras take one frame per odometry step ("
     << p["world"]["pixel_noise_px"].get<double>()
     << " px corner noise): the graph abstraction's reduced rates. The same EKF as "
        "`sightline calibrate` (`estimation/camnet`) estimates robot and cameras; the paper's "
        "noise levels are not given in its text, so the noise is the project's.\n"
     << "- Single path (Fig. 6): return-to-nearest explores "
     << Fmt(100.0 * p["init_fraction"].get<double>(), "%.0f")
     << " % of the nodes (breadth-first order), then Meger's A* plans, for each alpha, from the "
        "robot's node to the unexplored node farthest from it through the known graph, and the "
        "route is driven; reported: its length and the robot's covariance trace on arrival "
        "(x, y, yaw block, m² + rad²). Normalizers: maxdist = the longest shortest route of the "
        "known graph, maxuncert = the robot's trace plus what odometry adds over maxdist.\n"
     << "- Exploration (Fig. 7): depth-first, return-to-origin, return-to-nearest (breadth-first "
        "order) and A* (breadth-first order, each approach planned by A* with alpha = "
     << p["exploration_alpha"].get<double>()
     << ") until the last camera is reached; reported: total distance and the final sqrt of the "
        "trace of the camera-map covariance (each camera's position and rotation, m² + rad²).\n"
     << "- A* search: simple routes, at most " << p["search"]["max_routes_per_node"].get<int>()
     << " non-dominated partial routes per node, at most "
     << p["search"]["max_traversals"].get<int>()
     << " uncertainty propagations per search (then the best route found).\n\n";

  md << "## Findings of the paper, checked\n\n";
  for (const Finding& f : CheckFindings(s)) {
    md << "- **" << (f.holds ? "Holds" : "Does not hold") << "**: " << f.claim << ". " << f.numbers
       << ".";
    if (!f.why.empty()) md << " " << (f.holds ? "Note: " : "Why: ") << f.why << ".";
    md << "\n";
  }

  md << "\n## Single path (Fig. 6)\n\n";
  if (in.figures_status.empty()) {
    md << "![route length](fig6_distance.png) ![final robot uncertainty](fig6_uncertainty.png)\n\n";
  }
  {
    std::vector<std::string> header = {"landmarks"};
    for (const std::string& a : s.alpha_texts) header.push_back("distance α=" + a + " (m)");
    for (const std::string& a : s.alpha_texts) header.push_back("trace α=" + a);
    std::vector<std::vector<std::string>> rows;
    for (int size : s.sizes) {
      std::vector<std::string> r = {I(size)};
      std::vector<std::string> traces;
      for (size_t i = 0; i < single.rows.size(); ++i) {
        if (single.Str(i, "size") != I(size)) continue;
        r.push_back(Fmt(single.Num(i, "distance_mean_m"), "%.2f") + " ± " +
                    Fmt(single.Num(i, "distance_se_m"), "%.2f"));
        traces.push_back(Fmt(single.Num(i, "final_robot_trace_mean"), "%.4f") + " ± " +
                         Fmt(single.Num(i, "final_robot_trace_se"), "%.4f"));
      }
      r.insert(r.end(), traces.begin(), traces.end());
      rows.push_back(r);
    }
    md << "Means ± standard errors over the instances of each size.\n\n"
       << MarkdownTable(header, rows) << "\n";
  }

  md << "## Global exploration (Fig. 7)\n\n";
  if (in.figures_status.empty()) {
    md << "![total distance](fig7_distance.png) ![final map uncertainty](fig7_uncertainty.png)\n\n";
  }
  {
    std::vector<std::string> header = {"landmarks"};
    for (const std::string& n : s.strategies) header.push_back(n + " distance (m)");
    for (const std::string& n : s.strategies) header.push_back(n + " map sqrt(trace)");
    std::vector<std::vector<std::string>> rows;
    for (int size : s.sizes) {
      std::vector<std::string> r = {I(size)}, u;
      for (size_t i = 0; i < explore.rows.size(); ++i) {
        if (explore.Str(i, "size") != I(size)) continue;
        r.push_back(Fmt(explore.Num(i, "distance_mean_m"), "%.0f") + " ± " +
                    Fmt(explore.Num(i, "distance_se_m"), "%.0f"));
        u.push_back(Fmt(explore.Num(i, "map_sqrt_trace_mean"), "%.3f") + " ± " +
                    Fmt(explore.Num(i, "map_sqrt_trace_se"), "%.3f"));
      }
      r.insert(r.end(), u.begin(), u.end());
      rows.push_back(r);
    }
    md << MarkdownTable(header, rows) << "\n";
  }
  {
    const int largest = s.sizes.back();
    std::vector<std::vector<std::string>> rows;
    for (size_t i = 0; i < by_graph.rows.size(); ++i) {
      if (by_graph.Str(i, "size") != I(largest)) continue;
      rows.push_back({by_graph.Str(i, "graph"), by_graph.Str(i, "strategy"), by_graph.Str(i, "n"),
                      Fmt(by_graph.Num(i, "distance_mean_m"), "%.0f") + " ± " +
                          Fmt(by_graph.Num(i, "distance_se_m"), "%.0f"),
                      Fmt(by_graph.Num(i, "map_sqrt_trace_mean"), "%.3f") + " ± " +
                          Fmt(by_graph.Num(i, "map_sqrt_trace_se"), "%.3f"),
                      Fmt(by_graph.Num(i, "camera_position_error_mean_m"), "%.3f")});
    }
    md << "By graph type at " << largest << " landmarks:\n\n"
       << MarkdownTable({"graph", "strategy", "n", "distance (m)", "map sqrt(trace)",
                         "camera position error (m)"},
                        rows)
       << "\n";
  }
  if (!in.figures_status.empty()) md << "Figures: " << in.figures_status << "\n\n";
  md << "## Files and timing\n\n"
     << "Raw results: `single_path.csv`, `exploration.csv` (one row per trial), `steps.csv` "
        "(per-step log of instance 0); means and standard errors: `summary_single_path.csv`, "
        "`summary_exploration.csv`, `summary_exploration_by_graph.csv`; parameters and timing: "
        "`suite.json`; figures: `fig6_*.png|svg`, `fig7_*.png|svg` "
        "(`tools/report/plot_meger2008.py DIR` redraws them).\n\n";
  if (!in.timing.is_null()) {
    const nlohmann::json& t = in.timing;
    md << "Timing: ";
    if (t.contains("wall_s")) {
      md << Fmt(t["wall_s"].get<double>(), "%.0f") << " s wall on " << t["threads"].get<int>()
         << " threads for " << t["tasks"].get<int>() << " tasks; ";
    } else {
      md << "merged from " << t["parts"].get<int>() << " parts; ";
    }
    md << "task time " << Fmt(t["task_s_sum"].get<double>(), "%.0f") << " s";
    if (t.contains("task_s_by_experiment")) {
      md << " (";
      bool first = true;
      for (const auto& [name, sec] : t["task_s_by_experiment"].items()) {
        md << (first ? "" : ", ") << name << " " << Fmt(sec.get<double>(), "%.0f") << " s";
        first = false;
      }
      md << ")";
    }
    md << ". Results do not depend on the thread count or the sharding (each task is seeded by "
          "its size and instance).\n";
  }
  return md.str();
}

// Writes summaries, figures and report.md for a complete suite.
void Render(const SuiteResults& s, const std::string& dir, const std::string& plot_script,
            bool no_figures, RenderInputs in) {
  const fs::path out(dir);
  const Table single = SummarySinglePath(s);
  const Table explore = SummaryExploration(s, false);
  const Table by_graph = SummaryExploration(s, true);
  WriteCsv(single, (out / "summary_single_path.csv").string());
  WriteCsv(explore, (out / "summary_exploration.csv").string());
  WriteCsv(by_graph, (out / "summary_exploration_by_graph.csv").string());
  in.figures_status = DrawFigures(plot_script, kPlotScript, dir, no_figures);
  if (!in.figures_status.empty())
    std::cerr << "sightline report: figures " << in.figures_status << "\n";
  io::TextWriter w((out / "report.md").string());
  w.Write(RenderReport(s, single, explore, by_graph, in));
  w.Commit();
}

// -------------------------------------------------------------- the suite

std::vector<int> ParseSizes(const std::string& text) {
  std::vector<int> sizes;
  const auto number = [&](const std::string& t) {
    long long v = 0;
    if (!io::ParseInt(t, &v) || v < 3 || v > 200) {
      throw UsageError("--sizes: '" + t + "' is not a graph size in [3, 200]");
    }
    return static_cast<int>(v);
  };
  if (text.find(':') != std::string::npos) {
    std::vector<std::string> f;
    std::stringstream ss(text);
    for (std::string t; std::getline(ss, t, ':');) f.push_back(t);
    if (f.size() != 3) throw UsageError("--sizes: expected FIRST:LAST:STEP, got '" + text + "'");
    const int first = number(f[0]), last = number(f[1]);
    long long step = 0;
    if (!io::ParseInt(f[2], &step) || step < 1)
      throw UsageError("--sizes: bad step '" + f[2] + "'");
    for (int s = first; s <= last; s += static_cast<int>(step)) sizes.push_back(s);
  } else {
    std::stringstream ss(text);
    for (std::string t; std::getline(ss, t, ',');) sizes.push_back(number(t));
  }
  if (sizes.empty()) throw UsageError("--sizes: no sizes in '" + text + "'");
  std::sort(sizes.begin(), sizes.end());
  sizes.erase(std::unique(sizes.begin(), sizes.end()), sizes.end());
  return sizes;
}

nlohmann::json Parameters(const Meger2008Options& o) {
  const exploration::GraphWorldOptions& w = o.world;
  return {{"suite", kSuiteName},
          {"sizes", o.sizes},
          {"instance_seeds", o.instance_seeds},
          {"alphas", o.alphas},
          {"exploration_alpha", o.exploration_alpha},
          {"init_fraction", o.init_fraction},
          {"search",
           {{"max_routes_per_node", o.search.max_routes_per_node},
            {"max_traversals", o.search.max_traversals}}},
          {"world",
           {{"area_per_node_m2", w.area_per_node_m2},
            {"min_separation_m", w.min_separation_m},
            {"camera_height_m", w.camera_height_m},
            {"camera_offset_m", w.camera_offset_m},
            {"camera_range_m", w.camera_range_m},
            {"target_faces", w.target_faces},
            {"tag_size_m", w.tag_size_m},
            {"odometry_step_m", w.odometry_step_m},
            {"odometry_alphas", w.odometry_noise.alphas},
            {"pixel_noise_px", w.pixel_noise_stddev_px}}}};
}

SuiteResults ResultsFromTables(const nlohmann::json& parameters, Table single, Table explore,
                               Table steps) {
  SuiteResults s;
  s.parameters = parameters;
  s.sizes = parameters["sizes"].get<std::vector<int>>();
  for (double a : parameters["alphas"].get<std::vector<double>>()) s.alpha_texts.push_back(D(a));
  s.strategies = StrategyNames();
  const SuiteOrder order{parameters["alphas"].get<std::vector<double>>(), s.strategies};
  order.Sort(&single);
  order.Sort(&explore);
  order.Sort(&steps);
  s.single_path = std::move(single);
  s.exploration = std::move(explore);
  s.steps = std::move(steps);
  return s;
}

void WriteRaw(const SuiteResults& s, const std::string& dir) {
  const fs::path out(dir);
  WriteCsv(s.single_path, (out / "single_path.csv").string());
  WriteCsv(s.exploration, (out / "exploration.csv").string());
  WriteCsv(s.steps, (out / "steps.csv").string());
}

std::string CanonicalCommand(const ReportArgs& a, const Meger2008Options& o) {
  std::string sizes;
  for (size_t i = 0; i < o.sizes.size(); ++i) sizes += (i > 0 ? "," : "") + I(o.sizes[i]);
  std::string cmd = "sightline report --suite meger2008 --out " + a.out + " --sizes " + sizes;
  bool default_seeds = o.instance_seeds == Meger2008Options::DefaultInstanceSeeds(
                                               static_cast<int>(o.instance_seeds.size()));
  if (default_seeds) {
    cmd += " --instances " + I(static_cast<long long>(o.instance_seeds.size()));
  } else {
    cmd += " --seeds";
    for (uint64_t s : o.instance_seeds) cmd += " " + std::to_string(s);
  }
  if (a.shard != "1/1") cmd += " --shard " + a.shard;
  cmd += " --threads " + I(a.threads);
  if (o.exploration_alpha != Meger2008Options().exploration_alpha) {
    cmd += " --exploration-alpha " + D(o.exploration_alpha);
  }
  if (o.search.max_traversals != Meger2008Options::DefaultSearch().max_traversals) {
    cmd += " --max-traversals " + I(o.search.max_traversals);
  }
  if (a.no_figures) cmd += " --no-figures";
  return cmd;
}

int RunMeger2008(ReportArgs a) {
  if (a.quick) {
    a.sizes = "5:15:5";
    a.instances = 3;
  }
  Meger2008Options o;
  o.sizes = ParseSizes(a.sizes);
  if (!a.seeds.empty()) {
    o.instance_seeds = a.seeds;
  } else {
    if (a.instances < 1) throw UsageError("--instances must be >= 1");
    o.instance_seeds = Meger2008Options::DefaultInstanceSeeds(a.instances);
  }
  o.exploration_alpha = a.exploration_alpha;
  o.search.max_traversals = a.max_traversals;
  std::string why;
  if (!o.IsValid(&why)) throw UsageError(why);
  const auto [shard, shards] = ParseShard(a.shard);
  if (a.threads <= 0)
    a.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

  const std::string map_path =
      FindShipped(a.hospital_map, "SIGHTLINE_DATA_DIR", "data", kHospitalMap);
  if (map_path.empty()) {
    throw InputError(std::string("data/") + kHospitalMap, 0,
                     "the hospital map was not found (give it with --hospital-map, or set "
                     "SIGHTLINE_DATA_DIR)");
  }
  const io::LoadedMap loaded = io::ReadMapServer(map_path);
  const exploration::HospitalMap hospital = exploration::PrepareHospitalMap(
      loaded.map, o.world.robot_radius_m + 0.1, std::string("data/") + kHospitalMap);

  // This shard's tasks: the worlds (size, instance) with index = K - 1 mod N.
  std::vector<Meger2008Task> tasks;
  {
    const std::vector<Meger2008Task> all = exploration::Meger2008Tasks(o);
    for (const Meger2008Task& t : all) {
      const size_t size_index =
          static_cast<size_t>(std::find(o.sizes.begin(), o.sizes.end(), t.size) - o.sizes.begin());
      const size_t world = size_index * o.instance_seeds.size() + static_cast<size_t>(t.instance);
      if (static_cast<int>(world % static_cast<size_t>(shards)) == shard - 1) tasks.push_back(t);
    }
  }
  // Largest worlds first, so the threads finish together.
  std::vector<size_t> order(tasks.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t x, size_t y) { return tasks[x].size > tasks[y].size; });

  io::EnsureDirectory(a.out);
  std::vector<exploration::Meger2008TaskResult> results(tasks.size());
  std::vector<double> seconds(tasks.size(), 0.0);
  ProgressBar progress("meger2008", static_cast<double>(tasks.size()));
  std::mutex progress_mutex;
  int done = 0;
  const auto start = std::chrono::steady_clock::now();
  ParallelFor(static_cast<int>(tasks.size()), a.threads, [&](int k) {
    const size_t i = order[static_cast<size_t>(k)];
    const auto t0 = std::chrono::steady_clock::now();
    results[i] = exploration::RunMeger2008Task(o, tasks[i], &hospital);
    seconds[i] = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    const std::lock_guard<std::mutex> lock(progress_mutex);
    ++done;
    progress.Update(done, std::string(exploration::ExperimentName(tasks[i].experiment)) + " size " +
                              I(tasks[i].size));
  });
  progress.Finish();
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();

  Table single, explore, steps;
  single.header = kSinglePathHeader;
  explore.header = kExplorationHeader;
  steps.header = kStepsHeader;
  for (size_t i = 0; i < tasks.size(); ++i) {
    const uint64_t seed = o.instance_seeds[static_cast<size_t>(tasks[i].instance)];
    for (const SinglePathRow& r : results[i].single_path)
      single.rows.push_back(SinglePathCells(r, seed));
    for (const ExplorationRow& r : results[i].exploration) {
      explore.rows.push_back(ExplorationCells(r, seed));
      if (r.instance != 0) continue;
      for (const exploration::TrialStep& st : r.result.steps) {
        steps.rows.push_back({I(r.size), I(r.instance), r.strategy, I(st.step), I(st.node),
                              I(st.new_node), D(st.distance_m), D(st.robot_trace),
                              D(st.map_sqrt_trace), I(st.cameras_mapped)});
      }
    }
  }
  const nlohmann::json parameters = Parameters(o);
  const SuiteResults s =
      ResultsFromTables(parameters, std::move(single), std::move(explore), std::move(steps));
  WriteRaw(s, a.out);

  std::map<std::string, double> by_experiment;
  for (size_t i = 0; i < tasks.size(); ++i) {
    by_experiment[exploration::ExperimentName(tasks[i].experiment)] += seconds[i];
  }
  nlohmann::json timing = {
      {"wall_s", wall},
      {"threads", a.threads},
      {"tasks", tasks.size()},
      {"task_s_sum", std::accumulate(seconds.begin(), seconds.end(), 0.0)},
      {"task_s_max", seconds.empty() ? 0.0 : *std::max_element(seconds.begin(), seconds.end())},
      {"task_s_by_experiment", by_experiment}};
  const std::string command = CanonicalCommand(a, o);
  WriteJson({{"version", SIGHTLINE_VERSION},
             {"command", command},
             {"shard", a.shard},
             {"hospital_map", map_path},
             {"timing", timing},
             {"parameters", parameters}},
            (fs::path(a.out) / "suite.json").string());
  nlohmann::json summary = {{"suite", kSuiteName},
                            {"out", a.out},
                            {"shard", a.shard},
                            {"tasks", tasks.size()},
                            {"wall_s", wall}};
  if (shards == 1) {
    RenderInputs in;
    in.command = command;
    in.timing = timing;
    Render(s, a.out, FindShipped(a.plot_script, "SIGHTLINE_SOURCE_DIR", ".", kPlotScript),
           a.no_figures, in);
    summary["report"] = (fs::path(a.out) / "report.md").string();
  } else {
    summary["merge"] = "sightline report merge --out DIR PARTS... (all " + I(shards) + " shards)";
  }
  std::cout << summary.dump(2) << std::endl;
  return kExitOk;
}

int RunMerge(const MergeArgs& a) {
  if (a.parts.empty()) throw UsageError("report merge: no PARTS given");
  if (int code = kExitOk; MergeExploreSuite(a.parts, a.out, a.plot_script, a.no_figures, &code))
    return code;
  nlohmann::json parameters;
  std::set<int> shards_seen;
  int shards = 0;
  Table single, explore, steps;
  std::vector<std::string> part_commands;
  double task_seconds = 0.0;
  for (const std::string& part : a.parts) {
    const std::string manifest = (fs::path(part) / "suite.json").string();
    std::ifstream in(manifest);
    if (!in) throw InputError(manifest, 0, "cannot read the shard's suite.json");
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(in);
    } catch (const nlohmann::json::exception& e) {
      throw InputError(manifest, 0, std::string("not JSON: ") + e.what());
    }
    if (!j.contains("parameters") || !j.contains("shard")) {
      throw InputError(manifest, 0, "no 'parameters' or 'shard' (not a report suite.json)");
    }
    if (parameters.is_null()) {
      parameters = j["parameters"];
    } else if (j["parameters"] != parameters) {
      throw InputError(manifest, 0,
                       "the suite's parameters differ from those of " + a.parts.front() +
                           " (a part of another suite)");
    }
    const auto [k, n] = ParseShard(j["shard"].get<std::string>());
    if (shards != 0 && n != shards) {
      throw InputError(manifest, 0,
                       "shard " + j["shard"].get<std::string>() + " of " + I(n) +
                           ", the other parts are of " + I(shards));
    }
    shards = n;
    if (!shards_seen.insert(k).second) {
      throw InputError(manifest, 0, "shard " + I(k) + "/" + I(n) + " is given twice");
    }
    part_commands.push_back(j.value("command", std::string("?")));
    if (j.contains("timing")) task_seconds += j["timing"].value("task_s_sum", 0.0);
    for (auto [name, table, header] :
         {std::tuple<const char*, Table*, const std::vector<std::string>*>{
              "single_path.csv", &single, &kSinglePathHeader},
          {"exploration.csv", &explore, &kExplorationHeader},
          {"steps.csv", &steps, &kStepsHeader}}) {
      const Table t = ReadCsv((fs::path(part) / name).string());
      if (t.header != *header) throw InputError(t.path, 1, "unexpected columns");
      table->header = t.header;
      table->rows.insert(table->rows.end(), t.rows.begin(), t.rows.end());
    }
  }
  if (static_cast<int>(shards_seen.size()) != shards) {
    std::string missing;
    for (int k = 1; k <= shards; ++k) {
      if (!shards_seen.count(k)) missing += (missing.empty() ? "" : ", ") + I(k) + "/" + I(shards);
    }
    throw InputError("report merge: shards missing: " + missing);
  }
  // Every trial exactly once.
  const std::vector<int> sizes = parameters["sizes"].get<std::vector<int>>();
  const size_t instances = parameters["instance_seeds"].size();
  const size_t alphas = parameters["alphas"].size();
  std::map<std::pair<int, int>, int> single_count, explore_count;
  for (size_t i = 0; i < single.rows.size(); ++i) {
    ++single_count[{static_cast<int>(single.Num(i, "size")),
                    static_cast<int>(single.Num(i, "instance"))}];
  }
  for (size_t i = 0; i < explore.rows.size(); ++i) {
    ++explore_count[{static_cast<int>(explore.Num(i, "size")),
                     static_cast<int>(explore.Num(i, "instance"))}];
  }
  for (int size : sizes) {
    for (size_t inst = 0; inst < instances; ++inst) {
      const std::pair<int, int> key{size, static_cast<int>(inst)};
      if (single_count[key] != static_cast<int>(alphas) ||
          explore_count[key] != static_cast<int>(StrategyNames().size())) {
        throw InputError("report merge: size " + I(size) + " instance " +
                         I(static_cast<long long>(inst)) + " has " + I(single_count[key]) +
                         " single-path and " + I(explore_count[key]) +
                         " exploration rows, expected " + I(static_cast<long long>(alphas)) +
                         " and " + I(static_cast<long long>(StrategyNames().size())));
      }
    }
  }
  io::EnsureDirectory(a.out);
  const SuiteResults s =
      ResultsFromTables(parameters, std::move(single), std::move(explore), std::move(steps));
  WriteRaw(s, a.out);
  std::string command = "sightline report merge --out " + a.out;
  for (const std::string& p : a.parts) command += " " + p;
  nlohmann::json timing = {{"parts", a.parts.size()}, {"task_s_sum", task_seconds}};
  WriteJson({{"version", SIGHTLINE_VERSION},
             {"command", command},
             {"parts", part_commands},
             {"shard", "1/1"},
             {"timing", timing},
             {"parameters", parameters}},
            (fs::path(a.out) / "suite.json").string());
  RenderInputs in;
  in.command = command;
  in.timing = timing;
  Render(s, a.out, FindShipped(a.plot_script, "SIGHTLINE_SOURCE_DIR", ".", kPlotScript),
         a.no_figures, in);
  std::cout << nlohmann::json({{"suite", kSuiteName},
                               {"out", a.out},
                               {"parts", a.parts.size()},
                               {"report", (fs::path(a.out) / "report.md").string()}})
                   .dump(2)
            << std::endl;
  return kExitOk;
}

int RunReport(const ReportArgs& a) {
  try {
    if (a.suite.empty() || a.out.empty()) {
      throw UsageError(
          "--suite and --out are required (or: sightline report merge --out DIR PARTS...)");
    }
    if (IsExploreSuite(a.suite)) {
      ExploreSuiteArgs e = a.explore;
      e.suite = a.suite;
      e.out = a.out;
      e.seeds = a.seeds;
      e.shard = a.shard;
      e.threads = a.threads;
      e.plot_script = a.plot_script;
      e.no_figures = a.no_figures;
      return RunExploreSuite(e);
    }
    if (a.suite != kSuiteName) {
      throw UsageError("--suite: unknown suite '" + a.suite +
                       "' (meger2008|stachniss2005|strategies)");
    }
    return RunMeger2008(a);
  } catch (const UsageError& e) {
    std::cerr << "sightline report: " << e.what() << "\n";
    return kExitUsage;
  }
}

}  // namespace

void AddReportCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<ReportArgs>();
  auto merge_args = std::make_shared<MergeArgs>();
  CLI::App* rep = app->add_subcommand(
      "report", "Strategy comparison reports: seeded trials, raw CSV/JSON, figures, report.md");
  CLI::App* merge = rep->add_subcommand(
      "merge", "Combine the results of 'report --shard K/N' runs into one report");
  rep->require_subcommand(0, 1);
  rep->callback([selected, args, merge]() {
    if (!merge->parsed()) *selected = [args]() { return RunReport(*args); };
  });
  merge->callback([selected, merge_args]() {
    *selected = [merge_args]() {
      try {
        return RunMerge(*merge_args);
      } catch (const UsageError& e) {
        std::cerr << "sightline report merge: " << e.what() << "\n";
        return static_cast<int>(kExitUsage);
      }
    };
  });
  rep->add_option("--suite", args->suite, "meger2008 | strategies | stachniss2005");
  rep->add_option("--out", args->out, "output directory");
  rep->add_option("--sizes", args->sizes, "graph sizes: FIRST:LAST:STEP or a comma list")
      ->capture_default_str();
  rep->add_option("--instances", args->instances, "instances (seeds 1..N) per size")
      ->capture_default_str();
  rep->add_option("--seeds", args->seeds,
                  "meger2008: instance seeds (replaces --instances); strategies: N (seeds 1..N) "
                  "or a list");
  rep->add_option("--shard", args->shard, "K/N: run the K-th of N slices of the worlds")
      ->capture_default_str();
  rep->add_option("--threads", args->threads, "worker threads (0: all cores)")
      ->capture_default_str();
  rep->add_flag("--quick", args->quick, "sizes 5:15:5, 3 instances (a smoke run)");
  rep->add_option("--exploration-alpha", args->exploration_alpha,
                  "alpha of the A* exploration strategy (Fig. 7)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  rep->add_option("--max-traversals", args->max_traversals,
                  "A* budget: uncertainty propagations per search (0: unbounded)")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  rep->add_option(
      "--hospital-map", args->hospital_map,
      "map_server YAML of the hospital (default: data/maps/hospital/hospital_trinary.yaml)");
  rep->add_option("--plot-script", args->plot_script,
                  "the figure script (default: tools/report/plot_meger2008.py)");
  rep->add_flag("--no-figures", args->no_figures, "write no figures");
  AddExploreSuiteOptions(rep, &args->explore);
  merge->add_option("--out", merge_args->out, "output directory")->required();
  merge->add_option("parts", merge_args->parts, "output directories of the shards")
      ->required()
      ->check(CLI::ExistingDirectory);
  merge->add_option("--plot-script", merge_args->plot_script, "the figure script");
  merge->add_flag("--no-figures", merge_args->no_figures, "write no figures");
}

}  // namespace sightline::cli
