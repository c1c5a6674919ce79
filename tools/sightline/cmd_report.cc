// sightline report: strategy comparison reports (issue #7).
#include <iostream>

#include "tools/sightline/command.h"

namespace sightline::cli {

void AddReportCommand(CLI::App* app, CommandRunner* selected) {
  static std::string suite, out, shard;
  CLI::App* rep = AddCommand(app, "report", "strategy comparison reports", selected, []() {
    std::cerr << "sightline report: not built yet (issue #7)\n";
    return static_cast<int>(kExitNotBuilt);
  });
  rep->add_option("--suite", suite, "meger2008|stachniss2005|strategies");
  rep->add_option("--out", out, "output directory");
  rep->add_option("--shard", shard, "K/N: run one slice of the trials");
}

}  // namespace sightline::cli
