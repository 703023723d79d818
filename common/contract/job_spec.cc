#include "common/contract/job_spec.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <tuple>

#include "common/contract/field_reader.h"

namespace prism::contract {

using nlohmann::json;

namespace {
const std::set<std::string> kJobFields = {"task", "method", "K", "s", "seed", "first_episode", "episodes",
                                          "planner", "protocol", "models"};
}  // namespace

const std::vector<std::string>& TaskNames() {
  static const std::vector<std::string> tasks = {"pusht", "cube"};
  return tasks;
}

const std::vector<std::string>& MethodNames() {
  static const std::vector<std::string> methods = [] {
    std::vector<std::string> m;
    for (Method x : AllMethods()) m.emplace_back(MethodName(x));
    return m;
  }();
  return methods;
}

CellAxes AxesOf(Method method, int k, double s) {
  CellAxes a;
  if (MethodUsesSamples(method)) a.k = k;
  if (MethodUsesPriorScale(method)) a.s = s;
  return a;
}

json JobSpec::ToJson() const {
  json planner_json = planner.ToJson();
  planner_json.erase("samples");
  planner_json.erase("prior_scale");
  return {{"task", task},
          {"method", std::string(MethodName(method))},
          {"K", k ? json(*k) : json(nullptr)},
          {"s", s ? json(*s) : json(nullptr)},
          {"seed", seed},
          {"first_episode", first_episode},
          {"episodes", episodes},
          {"planner", planner_json},
          {"protocol", protocol.ToJson()},
          {"models", models ? models->ToJson() : json(nullptr)}};
}

StatusOr<JobSpec> JobSpec::FromJson(const json& j) {
  FieldReader r(j, "job");
  PRISM_RETURN_IF_ERROR(r.status());
  for (const auto& [key, _] : j.items())
    if (!kJobFields.count(key)) return InvalidArgument("job has an unknown field \"" + key + "\"");
  JobSpec spec;
  spec.task = r.String("task", 64);
  const std::string method = r.String("method", 64);
  spec.seed = r.Int("seed", 0, INT64_MAX);
  spec.first_episode = static_cast<int>(r.Int("first_episode", 0, 1000000000));
  spec.episodes = static_cast<int>(r.Int("episodes", 1, 1000000));
  const std::optional<int64_t> k = r.OptionalInt("K", 1, 65536);
  const std::optional<double> s = r.OptionalNumber("s", 0, 1e6);
  PRISM_RETURN_IF_ERROR(r.status());
  if (std::find(TaskNames().begin(), TaskNames().end(), spec.task) == TaskNames().end())
    return InvalidArgument("job.task: unknown task '" + spec.task + "'");
  auto parsed = ParseMethod(method);
  if (!parsed.ok()) return InvalidArgument("job.method: " + parsed.status().message());
  spec.method = *parsed;

  if (MethodUsesSamples(spec.method) != k.has_value())
    return InvalidArgument("job.K must be " + std::string(k ? "null" : "an integer") + " for method " + method);
  if (MethodUsesPriorScale(spec.method) != s.has_value())
    return InvalidArgument("job.s must be " + std::string(s ? "null" : "a number > 0") + " for method " + method);
  if (s && !(*s > 0)) return InvalidArgument("job.s must be > 0, got " + json(*s).dump());
  if (k) spec.k = static_cast<int>(*k);
  spec.s = s;

  const json* planner = r.Member("planner");
  if (planner == nullptr) return InvalidArgument("job lacks the required field \"planner\"");
  if (!planner->is_object()) return InvalidArgument("job.planner must be an object, got " + DescribeJson(*planner));
  // Payloads from before the contract repeat K and s inside the planner; accept them only when they agree.
  json overrides = *planner;
  for (const auto& [field, top, name] : {std::tuple{"samples", k ? json(*k) : json(nullptr), "K"},
                                         std::tuple{"prior_scale", s ? json(*s) : json(nullptr), "s"}}) {
    auto it = overrides.find(field);
    if (it == overrides.end()) continue;
    if (!top.is_null() && (!it->is_number() || std::abs(it->get<double>() - top.get<double>()) > 1e-6 * std::abs(top.get<double>())))
      return InvalidArgument(std::string("job.planner.") + field + " = " + it->dump() + " disagrees with job." + name + " = " +
                             top.dump() + " (" + name + " travels at the top level only)");
    overrides.erase(it);
  }
  if (Status st = spec.planner.ApplyJson(overrides); !st.ok()) return InvalidArgument("job.planner: " + st.message());
  if (spec.k) spec.planner.samples = *spec.k;
  if (spec.s) spec.planner.prior_scale = static_cast<float>(*spec.s);
  if (Status st = spec.planner.Validate(); !st.ok()) return InvalidArgument("job.planner: " + st.message());

  if (const json* p = r.Member("protocol"); p != nullptr && !p->is_null())
    if (Status st = spec.protocol.ApplyJson(*p); !st.ok()) return InvalidArgument("job." + st.message());
  if (const json* m = r.Member("models"); m != nullptr && !m->is_null()) {
    auto ref = ModelRef::FromJson(*m);
    if (!ref.ok()) return InvalidArgument("job." + ref.status().message());
    spec.models = *ref;
  }
  return spec;
}

}  // namespace prism::contract
