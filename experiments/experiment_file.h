// Experiment files: the paper's experiments as sweep specs (bench/sweeps/*.json).
//
// One file is one experiment of the paper:
//   {"experiment": "main", "title": "Main result (paper Table 1)",
//    "sweeps": [<a POST /v1/sweeps body>, ...]}
// Each element of "sweeps" is exactly what the server accepts (schemas/sweep.schema.json),
// so any of them can be submitted by hand:
//   jq '.sweeps[0]' bench/sweeps/main.json | curl -X POST $U/v1/sweeps -d @-
// An experiment needs several sweeps only where it varies a planner setting that is not a grid
// axis (the sigma-floor sweep: one sweep per floor).
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::experiments {

struct Experiment {
  std::string name;   // "main", "variance", ...; the file's "experiment"
  std::string title;  // a line for people
  std::string path;   // where it was read from
  std::vector<nlohmann::json> sweeps;
};

// Reads and checks one file (shape only; the server validates each sweep in full).
StatusOr<Experiment> LoadExperiment(const std::string& path);

// Every *.json in `dir`, sorted by file name. `only` (comma-separated experiment names) keeps a
// subset; a name that matches no file is an error that lists the names there are.
StatusOr<std::vector<Experiment>> LoadExperiments(const std::string& dir, const std::string& only = "");

// The planner overrides of a sweep (plus its "protocol" and "models" blocks, when set) as a
// canonical string ("{}" when none): the "variant" that, with task, method, K and s, identifies a
// cell across sweeps (e.g. {"sigma_floor":0.1}).
std::string PlannerVariant(const nlohmann::json& sweep);

// grid.task as a list (LoadExperiment has checked its shape).
std::vector<std::string> SweepTasks(const nlohmann::json& sweep);

}  // namespace prism::experiments
