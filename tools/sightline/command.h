// How subcommands plug into the `sightline` tool: each cmd_*.cc defines one
// Add*Command that registers a CLI11 subcommand and the function that runs
// it. Commands return an exit code; bad user data is reported by throwing
// sightline::InputError, which main() prints to stderr (exit 1).
#ifndef SIGHTLINE_TOOLS_SIGHTLINE_COMMAND_H_
#define SIGHTLINE_TOOLS_SIGHTLINE_COMMAND_H_

#include <CLI/CLI.hpp>
#include <functional>
#include <string>

namespace sightline::cli {

enum ExitCode : int {
  kExitOk = 0,
  kExitInputError = 1,  // bad input data or file
  kExitUsage = 2,       // bad command line (CLI11)
  kExitNotBuilt = 3,    // subcommand planned but not implemented yet
  kExitFailure = 4,     // the job ran but failed (e.g. did not converge)
};

using CommandRunner = std::function<int()>;

// Registers 'name' on 'app' and wires 'run' to be called when it is chosen.
CLI::App* AddCommand(CLI::App* app, const std::string& name, const std::string& description,
                     CommandRunner* selected, CommandRunner run);

void AddSimulateCommand(CLI::App* app, CommandRunner* selected);
void AddWorldCommand(CLI::App* app, CommandRunner* selected);
void AddCheckCommand(CLI::App* app, CommandRunner* selected);
void AddSlamCommand(CLI::App* app, CommandRunner* selected);
void AddEvalCommand(CLI::App* app, CommandRunner* selected);
void AddCalibrateCommand(CLI::App* app, CommandRunner* selected);
void AddDetectCommand(CLI::App* app, CommandRunner* selected);
void AddIntrinsicsCommand(CLI::App* app, CommandRunner* selected);
void AddPosegraphCommand(CLI::App* app, CommandRunner* selected);
void AddCrosscheckCommand(CLI::App* app, CommandRunner* selected);
void AddExploreCommand(CLI::App* app, CommandRunner* selected);
void AddBackendCommand(CLI::App* app, CommandRunner* selected);
void AddReportCommand(CLI::App* app, CommandRunner* selected);

// Option checks CLI11's ranges miss: NaN passes CLI::PositiveNumber (every
// comparison with it is false). A finite number at least 'min' (or, with
// 'strict', above it).
CLI::Validator FiniteNumber(double min, bool strict);

// Each of an option's 'count' values: a finite number at least 0. A value
// that looks like the next option says that fewer than 'count' were given
// (CLI11 alone reports "Could not convert: --opt = 1,2,3,--out").
CLI::Validator NonNegativeValues(int count);

// Builds the whole tool; main() and the CLI tests call it.
int RunSightline(int argc, char** argv);

}  // namespace sightline::cli

#endif  // SIGHTLINE_TOOLS_SIGHTLINE_COMMAND_H_
