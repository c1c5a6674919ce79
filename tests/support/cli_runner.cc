#include "tests/support/cli_runner.h"

#include <iostream>
#include <sstream>

#include "tools/sightline/command.h"

namespace sightline::testing {

CliResult RunCli(std::vector<std::string> args) {
  args.insert(args.begin(), "sightline");
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  std::ostringstream out, err;
  std::streambuf* old_out = std::cout.rdbuf(out.rdbuf());
  std::streambuf* old_err = std::cerr.rdbuf(err.rdbuf());
  const int code = cli::RunSightline(static_cast<int>(argv.size()), argv.data());
  std::cout.rdbuf(old_out);
  std::cerr.rdbuf(old_err);
  return {code, out.str(), err.str()};
}

}  // namespace sightline::testing
