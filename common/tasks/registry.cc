// The task registry: adding a task touches its folder and one line here.
#include <functional>
#include <utility>

#include "common/tasks/task_factories.h"

namespace prism {
namespace {

struct Entry {
  const char* name;
  std::function<StatusOr<std::unique_ptr<Task>>(const nlohmann::json&)> make_task;
  std::function<std::unique_ptr<Expert>(const ExpertOptions&)> make_expert;
};

const std::vector<Entry>& Registry() {
  static const std::vector<Entry> entries = {
      {"pusht", NewPushTTask, NewPushTExpert},
      {"cube", NewCubeTask, NewCubeExpert},
  };
  return entries;
}

Status UnknownTask(std::string_view name) {
  std::string valid;
  for (const Entry& e : Registry()) valid += (valid.empty() ? "" : ", ") + std::string(e.name);
  return NotFound("unknown task '" + std::string(name) + "' (valid: " + valid + ")");
}

}  // namespace

StatusOr<std::unique_ptr<Task>> MakeTask(std::string_view name, const nlohmann::json& options) {
  if (!options.is_object() && !options.is_null())
    return InvalidArgument("task options for '" + std::string(name) + "' must be a JSON object, got " + options.dump());
  const nlohmann::json opts = options.is_null() ? nlohmann::json::object() : options;
  for (const Entry& e : Registry())
    if (name == e.name) return e.make_task(opts);
  return UnknownTask(name);
}

StatusOr<std::unique_ptr<Expert>> MakeExpert(std::string_view name, const ExpertOptions& options) {
  for (const Entry& e : Registry())
    if (name == e.name) return e.make_expert(options);
  return UnknownTask(name);
}

std::vector<std::string> TaskNames() {
  std::vector<std::string> names;
  for (const Entry& e : Registry()) names.emplace_back(e.name);
  return names;
}

}  // namespace prism
