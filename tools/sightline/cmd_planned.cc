// Subcommands whose implementation belongs to a later issue. Each already has
// its final name, options and --help so scripts can be written against it;
// running one answers "not built yet" with exit code 3.
#include <iostream>

#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {
struct Planned {
  const char* name;
  const char* description;
  const char* issue;
};

CommandRunner NotBuilt(const std::string& name, const std::string& issue) {
  return [name, issue]() {
    std::cerr << "sightline " << name << ": not built yet (planned in " << issue << ")\n";
    return static_cast<int>(kExitNotBuilt);
  };
}
}  // namespace

void AddPlannedCommands(CLI::App* app, CommandRunner* selected) {
  // Option sets are declared so that --help documents the planned interface;
  // the values are parsed and ignored until the command exists.
  static std::string s1, s2, s3, s4, s5;
  static int n1 = 0, n2 = 0;
  static double d1 = 0.0;
  static std::vector<std::string> files;

  CLI::App* cc = AddCommand(app, "crosscheck", "compare EKF, RBPF and smoother on a run log",
                            selected, NotBuilt("crosscheck", "issue #5"));
  cc->add_option("--log", s1, "run log")->required();
  cc->add_option("--out", s2, "output directory")->required();

  CLI::App* ex = AddCommand(app, "explore", "the online exploration loop", selected,
                            NotBuilt("explore", "issue #6"));
  ex->add_option("--world", s1, "world file")->required();
  ex->add_option("--strategy", s2,
                 "infogain|astar|dfs|return-to-origin|return-to-nearest|nearest-frontier");
  ex->add_option("--alpha", d1, "cost weight");
  ex->add_option("--seed", n1, "random seed");
  ex->add_option("--max-distance", n2, "stop after this many metres");
  ex->add_option("--out", s3, "output directory")->required();

  CLI::App* rep = AddCommand(app, "report", "strategy comparison reports", selected,
                             NotBuilt("report", "issue #7"));
  rep->add_option("--suite", s1, "meger2008|stachniss2005|strategies");
  rep->add_option("--out", s2, "output directory");
  rep->add_option("--shard", s5, "K/N: run one slice of the trials");
}

}  // namespace sightline::cli
