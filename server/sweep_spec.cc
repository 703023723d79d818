#include "server/sweep_spec.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <tuple>

#include "common/planning/method.h"
#include "common/planning/planner_config.h"

namespace prism::server {
namespace {

using nlohmann::json;

const std::set<std::string> kTopLevel = {"name", "grid", "episodes", "batch", "max_attempts", "planner", "protocol", "models"};
const std::set<std::string> kGridAxes = {"task", "method", "K", "seed", "s"};

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (const auto& s : v) out += (out.empty() ? "" : ", ") + s;
  return out;
}

std::string Join(const std::set<std::string>& v) { return Join(std::vector<std::string>(v.begin(), v.end())); }

std::string TypeName(const json& j) {
  if (j.is_number_integer()) return "integer";
  if (j.is_number()) return "number";
  return j.type_name();
}

// Collects errors; each check returns whether the value passed.
class Checker {
 public:
  explicit Checker(std::vector<FieldError>* errors) : errors_(errors) {}
  bool Fail(const std::string& pointer, const std::string& message) {
    errors_->push_back({pointer, message});
    return false;
  }
  bool Integer(const json& v, const std::string& p, int64_t lo, int64_t hi) {
    if (!v.is_number_integer()) return Fail(p, "must be an integer, got " + TypeName(v) + " " + v.dump());
    const bool neg = v.is_number_unsigned() ? false : v.get<int64_t>() < 0;
    if (v.is_number_unsigned() && v.get<uint64_t>() > static_cast<uint64_t>(hi))
      return Fail(p, "must be at most " + std::to_string(hi) + ", got " + v.dump());
    const int64_t x = neg ? v.get<int64_t>() : static_cast<int64_t>(v.get<uint64_t>());
    if (x < lo || x > hi)
      return Fail(p, "must be in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got " + v.dump());
    return true;
  }
  bool Number(const json& v, const std::string& p, double exclusive_lo, double hi) {
    if (!v.is_number()) return Fail(p, "must be a number, got " + TypeName(v) + " " + v.dump());
    const double x = v.get<double>();
    if (!(x > exclusive_lo) || !(x <= hi) || !std::isfinite(x))
      return Fail(p, "must be > " + json(exclusive_lo).dump() + " and <= " + json(hi).dump() + ", got " + v.dump());
    return true;
  }
  bool Enum(const json& v, const std::string& p, const std::vector<std::string>& names, const std::string& what) {
    if (!v.is_string()) return Fail(p, "must be a " + what + " name (string), got " + TypeName(v) + " " + v.dump());
    if (std::find(names.begin(), names.end(), v.get<std::string>()) == names.end())
      return Fail(p, "unknown " + what + " '" + v.get<std::string>() + "' (valid: " + Join(names) + ")");
    return true;
  }
  // A grid axis: a scalar or a non-empty list of unique scalars, each passing `item`.
  std::vector<json> Axis(const json& v, const std::string& p, const std::function<bool(const json&, const std::string&)>& item) {
    std::vector<json> out;
    if (!v.is_array()) {
      if (item(v, p)) out.push_back(v);
      return out;
    }
    if (v.empty()) {
      Fail(p, "must not be an empty list (give one value or a list of at least one)");
      return out;
    }
    bool ok = true;
    for (size_t i = 0; i < v.size(); ++i) {
      const std::string pi = p + "/" + std::to_string(i);
      if (!item(v[i], pi)) {
        ok = false;
        continue;
      }
      for (size_t j = 0; j < i; ++j)
        if (v[j] == v[i]) {
          ok = Fail(pi, "duplicate value " + v[i].dump() + " (also at index " + std::to_string(j) + ")");
          break;
        }
      out.push_back(v[i]);
    }
    if (!ok) out.clear();
    return out;
  }

 private:
  std::vector<FieldError>* errors_;
};

}  // namespace

StatusOr<SweepPlan> ValidateAndPlan(const json& spec, const SweepLimits& limits, std::vector<FieldError>* errors) {
  const size_t errors_before = errors->size();
  Checker c(errors);
  auto failed = [&] { return errors->size() > errors_before; };
  auto result_error = [&]() -> Status {
    const FieldError& e = (*errors)[errors_before];
    return InvalidArgument((e.pointer.empty() ? std::string("spec") : e.pointer) + ": " + e.message);
  };

  if (!spec.is_object()) {
    c.Fail("", "a sweep spec must be a JSON object, got " + TypeName(spec));
    return result_error();
  }
  for (const auto& [key, _] : spec.items())
    if (!kTopLevel.count(key)) c.Fail("/" + key, "unknown field '" + key + "' (known: " + Join(kTopLevel) + ")");

  SweepPlan plan;
  plan.canonical_spec = spec.dump();
  if (!spec.contains("name")) {
    c.Fail("/name", "is required: a short label for the sweep");
  } else if (!spec["name"].is_string() || spec["name"].get<std::string>().empty() ||
             spec["name"].get<std::string>().size() > 200) {
    c.Fail("/name", "must be a string of 1 to 200 characters, got " + spec["name"].dump());
  } else {
    plan.name = spec["name"].get<std::string>();
  }

  int episodes = 50, batch = limits.default_batch;
  if (spec.contains("episodes") && c.Integer(spec["episodes"], "/episodes", 1, 100000)) episodes = spec["episodes"].get<int>();
  if (spec.contains("batch") && c.Integer(spec["batch"], "/batch", 1, 100000)) batch = spec["batch"].get<int>();
  plan.max_attempts = limits.default_max_attempts;
  if (spec.contains("max_attempts") && c.Integer(spec["max_attempts"], "/max_attempts", 1, 100))
    plan.max_attempts = spec["max_attempts"].get<int>();

  PlannerConfig base;
  if (spec.contains("planner")) {
    const json& p = spec["planner"];
    if (!p.is_object()) {
      c.Fail("/planner", "must be an object of planner overrides, got " + TypeName(p));
    } else if (p.contains("samples") || p.contains("prior_scale")) {
      c.Fail(p.contains("samples") ? "/planner/samples" : "/planner/prior_scale",
             "is set by the grid: use grid.K for samples and grid.s for prior_scale");
    } else if (Status st = base.ApplyJson(p); !st.ok()) {
      c.Fail("/planner", st.message());
    }
  }

  contract::EvalProtocol protocol;
  if (spec.contains("protocol")) {
    const json& p = spec["protocol"];
    std::vector<contract::EvalProtocol::FieldError> bad;
    if (!p.is_object()) {
      c.Fail("/protocol", "must be an object {mode, goal_offset, budget, ...}, got " + TypeName(p));
    } else if (!protocol.ApplyJson(p, &bad).ok()) {
      for (const auto& e : bad) c.Fail(e.field.empty() ? "/protocol" : "/protocol/" + e.field, e.message);
    }
  }

  std::map<std::string, contract::ModelRef> models;
  if (spec.contains("models")) {
    const json& m = spec["models"];
    if (!m.is_object()) {
      c.Fail("/models", "must be an object {task: model-set name or {\"name\", \"sha256\"}}, got " + TypeName(m));
    } else {
      for (const auto& [task, ref] : m.items()) {
        if (!c.Enum(json(task), "/models/" + task, contract::TaskNames(), "task")) continue;
        auto parsed = contract::ModelRef::FromJson(ref);
        if (!parsed.ok())
          c.Fail("/models/" + task, parsed.status().message());
        else
          models[task] = *parsed;
      }
    }
  }

  std::vector<json> tasks, methods, ks, seeds, scales;
  if (!spec.contains("grid")) {
    c.Fail("/grid", "is required: {\"task\": ..., \"method\": ..., \"K\": ..., \"seed\": ..., \"s\": ...}");
  } else if (!spec["grid"].is_object()) {
    c.Fail("/grid", "must be an object of axes, got " + TypeName(spec["grid"]));
  } else {
    const json& g = spec["grid"];
    for (const auto& [key, _] : g.items())
      if (!kGridAxes.count(key)) c.Fail("/grid/" + key, "unknown grid axis '" + key + "' (known: " + Join(kGridAxes) + ")");
    if (!g.contains("task")) c.Fail("/grid/task", "is required: a task name or a list of them");
    if (!g.contains("method")) c.Fail("/grid/method", "is required: a method name or a list of them");
    if (g.contains("task"))
      tasks = c.Axis(g["task"], "/grid/task", [&](const json& v, const std::string& p) { return c.Enum(v, p, contract::TaskNames(), "task"); });
    if (g.contains("method"))
      methods = c.Axis(g["method"], "/grid/method", [&](const json& v, const std::string& p) { return c.Enum(v, p, contract::MethodNames(), "method"); });
    if (g.contains("K"))
      ks = c.Axis(g["K"], "/grid/K", [&](const json& v, const std::string& p) { return c.Integer(v, p, 1, 65536); });
    else
      ks = {json(base.samples)};
    if (g.contains("seed"))
      seeds = c.Axis(g["seed"], "/grid/seed", [&](const json& v, const std::string& p) { return c.Integer(v, p, 0, 2147483647); });
    else
      seeds = {json(0)};
    if (g.contains("s"))
      scales = c.Axis(g["s"], "/grid/s", [&](const json& v, const std::string& p) { return c.Number(v, p, 0.0, 1e6); });
    else
      scales = {json(base.prior_scale)};
  }
  if (failed()) return result_error();

  // Count before building anything, so a huge grid costs nothing.
  const int64_t jobs_per_seed = (episodes + batch - 1) / batch;
  long double cells_count = 0;
  for (const json& m : methods) {
    const Method method = ParseMethod(m.get<std::string>()).value();
    const long double per_task = (MethodUsesSamples(method) ? ks.size() : 1.0L) * (MethodUsesPriorScale(method) ? scales.size() : 1.0L);
    cells_count += per_task * tasks.size();
  }
  const long double jobs_count = cells_count * seeds.size() * jobs_per_seed;
  if (jobs_count > static_cast<long double>(limits.max_jobs)) {
    c.Fail("/grid", "expands to " + std::to_string(static_cast<long long>(jobs_count)) + " jobs (" +
                        std::to_string(static_cast<long long>(cells_count)) + " cells x " + std::to_string(seeds.size()) +
                        " seeds x " + std::to_string(jobs_per_seed) + " jobs per seed), more than this server's limit of " +
                        std::to_string(limits.max_jobs) + "; split the sweep or raise the batch size");
    return result_error();
  }

  std::set<std::tuple<std::string, std::string, int, double>> seen;
  for (const json& t : tasks)
    for (const json& m : methods) {
      const Method method = ParseMethod(m.get<std::string>()).value();
      for (const json& kj : ks)
        for (const json& sj : scales) {
          const contract::CellAxes axes = contract::AxesOf(method, kj.get<int>(), sj.get<double>());
          const std::optional<int> k = axes.k;
          const std::optional<double> s = axes.s;
          if (!seen.insert({t.get<std::string>(), m.get<std::string>(), k.value_or(-1), s.value_or(-1)}).second) continue;
          PlannerConfig cfg = base;
          if (k) cfg.samples = *k;
          if (s) cfg.prior_scale = static_cast<float>(*s);
          if (Status st = cfg.Validate(); !st.ok()) {
            c.Fail(k ? "/grid/K" : "/planner", st.message());
            return result_error();
          }
          ++plan.cells;
          for (const json& seed : seeds)
            for (int first = 0; first < episodes; first += batch) {
              contract::JobSpec j;
              j.task = t.get<std::string>();
              j.method = method;
              j.k = k;
              j.s = s;
              j.seed = seed.get<int64_t>();
              j.first_episode = first;
              j.episodes = std::min(batch, episodes - first);
              j.planner = cfg;
              j.protocol = protocol;
              if (auto it = models.find(j.task); it != models.end()) j.models = it->second;
              plan.episodes_total += j.episodes;
              plan.jobs.push_back(std::move(j));
            }
        }
    }
  return plan;
}

}  // namespace prism::server
