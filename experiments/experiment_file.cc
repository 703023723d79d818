#include "experiments/experiment_file.h"

#include "common/util/file_io.h"

#include <algorithm>
#include <filesystem>
#include <set>
#include <sstream>

namespace prism::experiments {

using nlohmann::json;

StatusOr<Experiment> LoadExperiment(const std::string& path) {
  auto read = ReadJsonFile(path);
  if (!read.ok()) return Status(read.status().code(), "experiment file: " + read.status().message());
  const json& j = *read;
  if (!j.is_object()) return InvalidArgument("experiment file '" + path + "': must be a JSON object");
  for (const auto& [key, _] : j.items())
    if (key != "experiment" && key != "title" && key != "sweeps")
      return InvalidArgument("experiment file '" + path + "': unknown field '" + key + "' (experiment, title, sweeps)");
  if (!j.contains("experiment") || !j["experiment"].is_string() || j["experiment"].get<std::string>().empty())
    return InvalidArgument("experiment file '" + path + "': needs a non-empty string 'experiment'");
  if (!j.contains("sweeps") || !j["sweeps"].is_array() || j["sweeps"].empty())
    return InvalidArgument("experiment file '" + path + "': needs a non-empty array 'sweeps'");
  Experiment e;
  e.path = path;
  e.name = j["experiment"].get<std::string>();
  e.title = j.value("title", e.name);
  std::set<std::string> names;
  for (size_t i = 0; i < j["sweeps"].size(); ++i) {
    const json& s = j["sweeps"][i];
    const std::string where = "experiment file '" + path + "': sweeps[" + std::to_string(i) + "]";
    if (!s.is_object() || !s.contains("name") || !s["name"].is_string())
      return InvalidArgument(where + " must be a sweep spec with a string 'name'");
    if (!names.insert(s["name"].get<std::string>()).second)
      return InvalidArgument(where + ": name '" + s["name"].get<std::string>() + "' is used twice");
    if (s.contains("planner") && !s["planner"].is_object()) return InvalidArgument(where + ": 'planner' must be an object");
    if (!s.contains("grid") || !s["grid"].is_object() || !s["grid"].contains("task"))
      return InvalidArgument(where + ": needs a 'grid' object with 'task' and 'method'");
    const json& task = s["grid"]["task"];
    const bool tasks_ok = task.is_string() || (task.is_array() && !task.empty() &&
                                               std::all_of(task.begin(), task.end(), [](const json& t) { return t.is_string(); }));
    if (!tasks_ok) return InvalidArgument(where + ": grid.task must be a task name or a list of names");
    e.sweeps.push_back(s);
  }
  return e;
}

StatusOr<std::vector<Experiment>> LoadExperiments(const std::string& dir, const std::string& only) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return NotFound("sweep directory '" + dir + "' does not exist");
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir))
    if (entry.is_regular_file() && entry.path().extension() == ".json") files.push_back(entry.path().string());
  std::sort(files.begin(), files.end());
  std::vector<Experiment> all;
  for (const auto& f : files) {
    PRISM_ASSIGN_OR_RETURN(Experiment e, LoadExperiment(f));
    all.push_back(std::move(e));
  }
  if (all.empty()) return NotFound("sweep directory '" + dir + "' holds no *.json experiment files");
  if (only.empty()) return all;
  std::set<std::string> wanted;
  std::stringstream ss(only);
  for (std::string item; std::getline(ss, item, ',');)
    if (!item.empty()) wanted.insert(item);
  std::vector<Experiment> kept;
  std::string names;
  for (const auto& e : all) names += (names.empty() ? "" : ", ") + e.name;
  for (const auto& w : wanted) {
    auto it = std::find_if(all.begin(), all.end(), [&](const Experiment& e) { return e.name == w; });
    if (it == all.end()) return InvalidArgument("--only: no experiment named '" + w + "' in " + dir + " (there are: " + names + ")");
  }
  for (const auto& e : all)
    if (wanted.count(e.name)) kept.push_back(e);
  return kept;
}

std::string PlannerVariant(const json& sweep) {
  json v = sweep.contains("planner") && sweep["planner"].is_object() ? sweep["planner"] : json::object();
  for (const char* k : {"protocol", "models"})
    if (sweep.contains(k) && !sweep[k].empty()) v[k] = sweep[k];
  return v.dump();  // nlohmann's objects are key-sorted: canonical
}

std::vector<std::string> SweepTasks(const json& sweep) {
  std::vector<std::string> out;
  const json& t = sweep["grid"]["task"];
  if (t.is_string()) out.push_back(t.get<std::string>());
  else
    for (const auto& x : t) out.push_back(x.get<std::string>());
  return out;
}

}  // namespace prism::experiments
