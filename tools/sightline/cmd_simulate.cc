// Placeholder until the command lands.
#include "tools/sightline/command.h"

namespace sightline::cli {
void AddSimulateCommand(CLI::App* app, CommandRunner* selected) {}
}  // namespace sightline::cli
