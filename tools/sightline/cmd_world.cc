// Placeholder until the command lands.
#include "tools/sightline/command.h"

namespace sightline::cli {
void AddWorldCommand(CLI::App* app, CommandRunner* selected) {}
}  // namespace sightline::cli
