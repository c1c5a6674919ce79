// The exploration suites of `sightline report` (issue #7 items 3 and 4), on
// grid worlds through the online loop (exploration/explorer), each trial
// exactly a `sightline explore` run with the same world, strategy and seed:
//
//   --suite strategies --worlds W1,W2 --seeds N [--strategies a,b] ...
//       every strategy x world x seed; trials.csv (one row per trial),
//       timeline.csv (one row per decision), summary.csv (mean ± SE per
//       world and strategy), paired.csv (each strategy against --baseline
//       on the same seed at comparable distance), fig_*.png|svg, report.md.
//       --shard K/N runs every N-th trial; `report merge` combines the parts.
//   --suite stachniss2005 [--world W] [--seed S]
//       one infogain run: entropy.csv (Fig. 5), utilities.csv (Fig. 4, three
//       decisions), actions.csv (Fig. 7: action kinds chosen by infogain and
//       nearest-frontier on the same seed), figures, report.md.
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_CMD_REPORT_EXPLORE_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_CMD_REPORT_EXPLORE_H_

#include <CLI/CLI.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace sightline::cli {

struct ExploreSuiteArgs {
  // Shared with the other suites (filled by RunReport).
  std::string suite;
  std::string out;
  std::vector<uint64_t> seeds;  // strategies: one value N means seeds 1..N, more are the list
  std::string shard = "1/1";
  int threads = 0;  // trials in parallel; <= 0: all cores
  std::string plot_script;
  bool no_figures = false;
  // strategies
  std::string worlds = "corridor,loop";  // names of data/worlds/NAME or world.yaml paths
  std::string strategies;                // comma list; empty: all
  std::string baseline;                  // paired against; empty: nearest-frontier or the first
  double max_distance_m = 0.0;           // 0: the suite's default
  int max_decisions = 0;                 // 0: the suite's default
  int particles = 0;                     // 0: the suite's default
  double alpha = -1.0;                   // infogain's (and astar's) alpha; < 0: the suite's default
  // The laser pose-graph back end on every pair at comparable distance
  // (each trial saved under runs/ for it, as `explore --save-log` saves).
  bool laser_graph = true;
  // stachniss2005
  std::string world;  // default: the loop world
  uint64_t seed = 1;
  // Negative: the suite's default (the paper's setting: a 4 m laser and 3x
  // the world's odometry noise); a laser range of 0: the world's.
  double laser_range_m = -1.0;
  double odometry_noise_scale = -1.0;  // the robot's odometry noise and the filters' models
};

// Registers the options only these suites use on the `report` subcommand.
void AddExploreSuiteOptions(CLI::App* report, ExploreSuiteArgs* args);

bool IsExploreSuite(const std::string& suite);
// Throws report::UsageError for a bad command line, InputError for bad files.
int RunExploreSuite(const ExploreSuiteArgs& args);

// `report merge` of strategies shards: true if 'first_part' is one (then
// the merge was done), false to leave the parts to the meger2008 merge.
bool MergeExploreSuite(const std::vector<std::string>& parts, const std::string& out,
                       const std::string& plot_script, bool no_figures, int* exit_code);

}  // namespace sightline::cli

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_CMD_REPORT_EXPLORE_H_
