// prism demo: every planning method on the toy reach problem (no trained models needed).
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>

#include "cli/commands.h"
#include "cli/toy_problem.h"
#include "common/latent/latent_planner.h"
#include "common/planning/make_planner.h"
#include "common/planning/method.h"
#include "common/planning/prior_fusion.h"
#include "common/util/random.h"

namespace prism::cli {
namespace {

struct DemoOptions {
  int seeds = 20;
  int iterations = 10;
  float prior_sigma = 0.4f;
  float prior_bias = 0.3f;
  bool json = false;
};

int RunDemo(const DemoOptions& o) {
  const std::vector<Method> methods = {Method::kBc, Method::kMppi, Method::kMppiWarm, Method::kCem,
                                       Method::kPrismCem, Method::kPrismMppi};
  const std::vector<int> ks = {16, 32, 128};
  constexpr float kSuccessCost = 0.05f;
  nlohmann::json rows = nlohmann::json::array();
  for (Method m : methods) {
    for (int k : ks) {
      if (m == Method::kBc && k != ks.front()) continue;
      PlannerConfig c;
      c.samples = k;
      c.iterations = o.iterations;
      toy::ReachCost cost(c);
      const DiagonalGaussian prior = toy::SyntheticPrior(c, o.prior_sigma, o.prior_bias);
      auto planner = MakePlanner(MethodOptimizer(m), c);
      double sum_cost = 0;
      int successes = 0;
      for (int s = 0; s < o.seeds; ++s) {
        Eigen::VectorXf plan;
        if (m == Method::kBc) {
          plan = prior.mean;
        } else {
          DiagonalGaussian init;
          Status st = InitialDistribution(MethodInitMode(m), c, c.PlanSize(toy::kActionDim), &prior, &init);
          if (!st.ok()) { std::cerr << "prism demo: " << st.ToString() << "\n"; return 1; }
          PlanResult r;
          planner->Plan(init, DeriveKey({static_cast<uint64_t>(s), 1}), cost, &r);
          plan = r.plan;
        }
        const float f = cost.Score(plan);
        sum_cost += f;
        successes += f < kSuccessCost;
      }
      rows.push_back({{"method", MethodName(m)},
                      {"K", m == Method::kBc ? nlohmann::json(nullptr) : nlohmann::json(k)},
                      {"mean_final_cost", sum_cost / o.seeds},
                      {"success_rate", static_cast<double>(successes) / o.seeds}});
    }
  }
  if (o.json) {
    nlohmann::json out = {{"problem", "toy 2-D reach around an obstacle"},
                          {"seeds", o.seeds},
                          {"iterations", o.iterations},
                          {"success_threshold", kSuccessCost},
                          {"prior", {{"sigma", o.prior_sigma}, {"bias", o.prior_bias}}},
                          {"results", rows}};
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("prism demo: a 2-D point must reach a goal behind an obstacle (H=5, B=5, J=%d, %d seeds)\n",
              o.iterations, o.seeds);
  std::printf("synthetic prior: the path over the obstacle, per-step std %.2f, bias %+.2f\n\n", o.prior_sigma,
              o.prior_bias);
  std::printf("%-12s %6s %16s %14s\n", "method", "K", "mean final cost", "success rate");
  for (const auto& r : rows)
    std::printf("%-12s %6s %16.4f %13.0f%%\n", r["method"].get<std::string>().c_str(),
                r["K"].is_null() ? "-" : std::to_string(r["K"].get<int>()).c_str(),
                r["mean_final_cost"].get<double>(), 100.0 * r["success_rate"].get<double>());
  std::printf("\nsuccess = final cost < %.2f. Methods: %s\n", kSuccessCost,
              "bc executes the prior mean; prism_* fuse it by product of Gaussians.");
  return 0;
}

}  // namespace

void RegisterDemo(CLI::App& app) {
  auto o = std::make_shared<DemoOptions>();
  CLI::App* cmd = app.add_subcommand("demo", "Plan on a toy reach problem with every method and print the results");
  cmd->add_option("--seeds", o->seeds, "plan calls (seeds) per method and K")->check(CLI::Range(1, 100000));
  cmd->add_option("--iterations", o->iterations, "planner iterations J")->check(CLI::Range(1, 1000));
  cmd->add_option("--prior-sigma", o->prior_sigma, "std of the synthetic prior")->check(CLI::PositiveNumber);
  cmd->add_option("--prior-bias", o->prior_bias, "bias added to the synthetic prior's mean");
  cmd->add_flag("--json", o->json, "print JSON instead of a table");
  cmd->callback([o] { SetExitCode(RunDemo(*o)); });
}

}  // namespace prism::cli
