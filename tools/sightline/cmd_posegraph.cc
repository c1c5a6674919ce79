// sightline posegraph: the smoother's g2o benchmark mode
// (estimation/smoother/g2o_mode.h). Reads a 2D or 3D g2o file (plain or
// .gz), initialises it, optimises it with Ceres and prints a JSON summary;
// --out writes the optimised graph.
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "estimation/geometry/error.h"
#include "estimation/smoother/g2o_mode.h"
#include "frontends/io/g2o.h"
#include "tools/sightline/command.h"

namespace sightline::cli {

namespace {

struct PosegraphArgs {
  std::string g2o;
  std::string init = "chordal";
  std::string cost = "mahalanobis";
  std::string out;
  std::string loss = "none";
  double loss_scale = 1.0;
  std::string trust_region = "dogleg";
  int threads = 1;
  int max_iterations = 100;
  bool report = false;
};

int RunPosegraph(const PosegraphArgs& args) {
  smoother::G2oSolveOptions options;
  // CLI11 has checked the names (IsMember); parsing cannot fail here.
  smoother::ParseG2oInit(args.init, &options.init);
  smoother::ParseG2oCost(args.cost, &options.cost);
  options.solver.num_threads = args.threads;
  options.solver.max_iterations = args.max_iterations;
  options.solver.trust_region = args.trust_region == "lm"
                                    ? smoother::SmootherOptions::TrustRegion::kLevenbergMarquardt
                                    : smoother::SmootherOptions::TrustRegion::kDogleg;
  if (args.loss == "huber") options.loss.type = smoother::RobustLoss::Type::kHuber;
  if (args.loss == "cauchy") options.loss.type = smoother::RobustLoss::Type::kCauchy;
  options.loss.scale = args.loss_scale;
  std::string why;
  if (!options.solver.IsValid(&why)) throw InputError("posegraph: " + why);

  io::G2oReadReport report;
  io::G2oGraph graph = io::ReadG2o(args.g2o, {}, &report);
  if (args.init == "file" && report.created_vertices > 0) {
    std::cerr << "sightline posegraph: warning: --init file with " << report.created_vertices
              << " vertices that have no VERTEX line (they start at the identity); use "
                 "--init chordal or odometry\n";
  }
  for (const auto& [type, count] : report.skipped_types) {
    std::cerr << "sightline posegraph: warning: skipped " << count << " '" << type
              << "' records (not SE2/SE3 pose-graph records)\n";
  }
  const smoother::G2oSolveResult r = smoother::SolveG2oGraph(&graph, options, args.g2o);
  if (!args.out.empty()) io::WriteG2o(graph, args.out);

  const smoother::SmootherSummary& s = r.summary;
  nlohmann::json skipped = nlohmann::json::object();
  for (const auto& [type, count] : report.skipped_types) skipped[type] = count;
  const nlohmann::json j{
      {"input", args.g2o},
      {"dimension", graph.dimension},
      {"vertices", graph.num_vertices()},
      {"edges", graph.num_edges()},
      {"created_vertices", report.created_vertices},
      {"skipped_records", skipped},
      {"fixed", r.fixed_ids},
      {"init", smoother::G2oInitName(options.init)},
      {"cost", smoother::G2oCostName(options.cost)},
      {"loss", args.loss},
      {"trust_region", args.trust_region},
      {"threads", args.threads},
      {"initial_cost", s.initial_cost},
      {"final_cost", s.final_cost},
      {"iterations", s.iterations},
      {"init_time_s", r.init_time_s},
      {"solve_time_s", s.solve_time_s},
      {"termination", s.termination},
      {"message", s.message},
      {"output", args.out.empty() ? nlohmann::json(nullptr) : nlohmann::json(args.out)},
  };
  std::cout << j.dump(2) << "\n";
  if (args.report) std::cerr << s.full_report;
  if (!s.usable) {
    std::cerr << "sightline posegraph: solver failed: " << s.message << "\n";
    return kExitFailure;
  }
  return kExitOk;
}

}  // namespace

void AddPosegraphCommand(CLI::App* app, CommandRunner* selected) {
  auto args = std::make_shared<PosegraphArgs>();
  CLI::App* pg = AddCommand(app, "posegraph",
                            "solve a g2o pose graph (2D or 3D) with the Ceres smoother, print JSON",
                            selected, [args]() { return RunPosegraph(*args); });
  pg->add_option("--g2o", args->g2o, "input g2o file (.gz ok)")->required();
  pg->add_option("--init", args->init,
                 "initial guess: chordal (Carlone et al. 2015, default), odometry (spanning "
                 "tree of the edges) or file (the VERTEX values)")
      ->check(CLI::IsMember({"odometry", "chordal", "file"}));
  pg->add_option("--cost", args->cost,
                 "mahalanobis (sum e^T Omega e, g2o error; default) or sesync (Rosen et al. "
                 "2019 objective, compare with SE-Sync's f*)")
      ->check(CLI::IsMember({"mahalanobis", "sesync"}));
  pg->add_option("--out", args->out, "write the optimised graph (g2o) here");
  pg->add_option("--loss", args->loss, "robust loss on every edge: none (default), huber, cauchy")
      ->check(CLI::IsMember({"none", "huber", "cauchy"}));
  pg->add_option("--loss-scale", args->loss_scale, "robust loss scale (residual units)")
      ->check(CLI::PositiveNumber);
  pg->add_option("--trust-region", args->trust_region,
                 "dogleg (Powell's dogleg, default) or lm (Levenberg-Marquardt)")
      ->check(CLI::IsMember({"dogleg", "lm"}));
  pg->add_option("--threads", args->threads, "Ceres threads (default 1)")
      ->check(CLI::PositiveNumber);
  pg->add_option("--max-iterations", args->max_iterations, "trust-region iterations (default 100)")
      ->check(CLI::NonNegativeNumber);
  pg->add_flag("--report", args->report, "print Ceres' full solver report on stderr");
}

}  // namespace sightline::cli
