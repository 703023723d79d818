// prism: the command-line entry point. Thin: parses flags and calls into common/.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <iostream>
#include <nlohmann/json.hpp>
#include <unistd.h>

#include "cli/commands.h"
#include "common/util/build_commit.h"

namespace prism::cli {
namespace {
std::vector<std::string>& Argv() {
  static std::vector<std::string> argv;
  return argv;
}
std::vector<std::string>& Env() {
  static std::vector<std::string> env;
  return env;
}
}  // namespace
void SetCommandLine(int argc, char** argv) {
  Argv().assign(argv, argv + argc);
  Env().clear();
  for (char** e = environ; e && *e; ++e) Env().emplace_back(*e);
}
const std::vector<std::string>& CommandLine() { return Argv(); }
const std::vector<std::string>& StartingEnvironment() { return Env(); }
}  // namespace prism::cli

int main(int argc, char** argv) {
  prism::cli::SetCommandLine(argc, argv);
  CLI::App app{"prism: PRISM (prior-guided imagination sampling in world models) on the CPU"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("prism 0.1.0 (") + prism::BuildCommit() + ")");
  prism::cli::RegisterDemo(app);
  prism::cli::RegisterBench(app);
  prism::cli::RegisterCollect(app);
  prism::cli::RegisterEval(app);
  prism::cli::RegisterProbe(app);
  prism::cli::RegisterPlannerData(app);
  prism::cli::RegisterDataInfo(app);
  prism::cli::RegisterDistanceProbe(app);
  prism::cli::RegisterModelsDigest(app);
  prism::cli::RegisterReproduce(app);
  prism::cli::RegisterNightly(app);
#ifdef PRISM_WITH_TRAINING
  prism::cli::RegisterTrain(app);
#endif
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  }
  return prism::cli::ExitCode();
}
