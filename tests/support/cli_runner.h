// Runs the `sightline` tool in-process, as a user would from the shell, and
// captures what it prints.
#ifndef SIGHTLINE_TESTS_SUPPORT_CLI_RUNNER_H_
#define SIGHTLINE_TESTS_SUPPORT_CLI_RUNNER_H_

#include <string>
#include <vector>

namespace sightline::testing {

struct CliResult {
  int code = 0;
  std::string out;
  std::string err;
};

// 'args' without the program name.
CliResult RunCli(std::vector<std::string> args);

}  // namespace sightline::testing

#endif  // SIGHTLINE_TESTS_SUPPORT_CLI_RUNNER_H_
