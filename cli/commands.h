// The prism subcommands. Each Register* adds one subcommand to the app with a
// callback; the callback stores its exit code for main to return.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

namespace prism::cli {

void RegisterDemo(CLI::App& app);   // prism demo
void RegisterBench(CLI::App& app);  // prism bench plan
void RegisterCollect(CLI::App& app);  // prism collect
void RegisterEval(CLI::App& app);     // prism eval
void RegisterProbe(CLI::App& app);    // prism probe
void RegisterPlannerData(CLI::App& app);  // prism planner-data
void RegisterDataInfo(CLI::App& app);     // prism data-info
void RegisterDistanceProbe(CLI::App& app);  // prism distance-probe
void RegisterModelsDigest(CLI::App& app);  // prism models-digest
void RegisterReproduce(CLI::App& app);  // prism reproduce
void RegisterNightly(CLI::App& app);    // prism nightly
void RegisterTrain(CLI::App& app);    // prism train-wm, prism train-prior (when built with training)

int ExitCode();
void SetExitCode(int code);

// The process's own argv and the environment it started with (main records both before any library runs), for
// commands that re-run themselves as helper processes (Subprocess::Spawn says why the starting environment).
void SetCommandLine(int argc, char** argv);
const std::vector<std::string>& CommandLine();
const std::vector<std::string>& StartingEnvironment();

}  // namespace prism::cli
