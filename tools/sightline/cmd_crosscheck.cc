// sightline crosscheck: EKF vs RBPF vs smoother on a run log (issue #5).
#include <iostream>

#include "tools/sightline/command.h"

namespace sightline::cli {

void AddCrosscheckCommand(CLI::App* app, CommandRunner* selected) {
  static std::string log, out;
  CLI::App* cc = AddCommand(app, "crosscheck", "compare EKF, RBPF and smoother on a run log",
                            selected, []() {
                              std::cerr << "sightline crosscheck: not built yet (issue #5)\n";
                              return static_cast<int>(kExitNotBuilt);
                            });
  cc->add_option("--log", log, "run log")->required();
  cc->add_option("--out", out, "output directory")->required();
}

}  // namespace sightline::cli
