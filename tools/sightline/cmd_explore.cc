// sightline explore: the online exploration loop (issue #6).
#include <iostream>

#include "tools/sightline/command.h"

namespace sightline::cli {

void AddExploreCommand(CLI::App* app, CommandRunner* selected) {
  static std::string world, strategy, out;
  static double alpha = 0.0, max_distance = 0.0;
  static int seed = 0;
  CLI::App* ex = AddCommand(app, "explore", "the online exploration loop", selected, []() {
    std::cerr << "sightline explore: not built yet (issue #6)\n";
    return static_cast<int>(kExitNotBuilt);
  });
  ex->add_option("--world", world, "world file")->required();
  ex->add_option("--strategy", strategy,
                 "infogain|astar|dfs|return-to-origin|return-to-nearest|nearest-frontier");
  ex->add_option("--alpha", alpha, "cost weight");
  ex->add_option("--seed", seed, "random seed");
  ex->add_option("--max-distance", max_distance, "stop after this many metres");
  ex->add_option("--out", out, "output directory")->required();
}

}  // namespace sightline::cli
