#include "tools/sightline/command.h"

#include <cmath>
#include <iostream>

#include "estimation/geometry/error.h"

namespace sightline::cli {

namespace {
// 'text' is a finite number at least 'min' (above it, with 'strict').
bool IsFiniteNumber(const std::string& text, double min, bool strict) {
  double v = 0.0;
  return CLI::detail::lexical_cast(text, v) && std::isfinite(v) && v >= min &&
         !(strict && v == min);
}
}  // namespace

CLI::Validator FiniteNumber(double min, bool strict) {
  const std::string bound = (strict ? "above " : "at least ") + CLI::detail::to_string(min);
  return CLI::Validator(
      [min, strict, bound](std::string& text) -> std::string {
        if (!IsFiniteNumber(text, min, strict))
          return "must be a finite number " + bound + ", not '" + text + "'";
        return "";
      },
      "NUMBER " + bound);
}

CLI::Validator NonNegativeValues(int count) {
  const std::string n = std::to_string(count);
  return CLI::Validator(
      [n](std::string& text) -> std::string {
        if (IsFiniteNumber(text, 0.0, false)) return "";
        double v = 0.0;
        if (text.size() > 1 && text[0] == '-' && !CLI::detail::lexical_cast(text, v))
          return "takes " + n + " numbers, and '" + text + "' is the next option: fewer were given";
        return "each of its " + n + " values must be a finite number at least 0, not '" + text +
               "'";
      },
      n + " NUMBERS at least 0");
}

CLI::App* AddCommand(CLI::App* app, const std::string& name, const std::string& description,
                     CommandRunner* selected, CommandRunner run) {
  CLI::App* sub = app->add_subcommand(name, description);
  sub->callback([selected, run = std::move(run)]() { *selected = run; });
  return sub;
}

int RunSightline(int argc, char** argv) {
  CLI::App app{
      "sightline: uncertainty-aware exploration. Maps a building with an RBPF, calibrates its\n"
      "camera network with an EKF and a Ceres smoother, and chooses where to drive next."};
  app.name("sightline");
  app.set_version_flag("--version", std::string("sightline ") + SIGHTLINE_VERSION);
  app.require_subcommand(1);
  CommandRunner selected;
  AddSimulateCommand(&app, &selected);
  AddWorldCommand(&app, &selected);
  AddCheckCommand(&app, &selected);
  AddSlamCommand(&app, &selected);
  AddEvalCommand(&app, &selected);
  AddCalibrateCommand(&app, &selected);
  AddDetectCommand(&app, &selected);
  AddIntrinsicsCommand(&app, &selected);
  AddPosegraphCommand(&app, &selected);
  AddCrosscheckCommand(&app, &selected);
  AddExploreCommand(&app, &selected);
  AddBackendCommand(&app, &selected);
  AddReportCommand(&app, &selected);
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return kExitUsage;
  }
  if (!selected) return kExitUsage;
  try {
    return selected();
  } catch (const InputError& e) {
    std::cerr << "sightline: error: " << e.what() << "\n";
    return kExitInputError;
  } catch (const std::exception& e) {
    std::cerr << "sightline: error: " << e.what() << "\n";
    return kExitFailure;
  }
}

}  // namespace sightline::cli
