#include "experiments/outcomes.h"

#include <cstdio>

namespace prism::experiments {

using nlohmann::json;

std::string CellKey::ToString() const {
  char buf[64];
  std::string out = task + " " + method;
  if (K > 0) out += " K=" + std::to_string(K);
  if (s > 0) {
    std::snprintf(buf, sizeof buf, " s=%g", s);
    out += buf;
  }
  if (variant != "{}") out += " " + variant;
  return out;
}

int CellOutcomes::Episodes() const {
  int n = 0;
  for (const auto& [seed, eps] : success) n += static_cast<int>(eps.size());
  return n;
}

int CellOutcomes::Successes() const {
  int n = 0;
  for (const auto& [seed, eps] : success)
    for (const auto& [e, ok] : eps) n += ok;
  return n;
}

std::vector<int64_t> CellOutcomes::Seeds() const {
  std::vector<int64_t> out;
  for (const auto& [seed, eps] : success) out.push_back(seed);
  return out;
}

double CellOutcomes::SeedRate(int64_t seed) const {
  auto it = success.find(seed);
  if (it == success.end() || it->second.empty()) return 0;
  int ok = 0;
  for (const auto& [e, s] : it->second) ok += s;
  return static_cast<double>(ok) / static_cast<double>(it->second.size());
}

MeanStd CellOutcomes::Rate() const {
  std::vector<double> rates;
  for (const auto& [seed, eps] : success) rates.push_back(SeedRate(seed));
  return ComputeMeanStd(rates);
}

json Comparison::ToJson() const {
  json j = {{"seeds", seeds}, {"episodes", episodes}, {"diff", diff},
            {"mcnemar", {{"a_only", mcnemar.b}, {"b_only", mcnemar.c}, {"p_value", mcnemar.p_value}}}};
  if (t) j["paired_t"] = {{"t", t->t ? json(*t->t) : json(nullptr)}, {"df", t->df}, {"p_value", t->p_value}};
  else j["paired_t"] = nullptr;
  return j;
}

Comparison Compare(const CellOutcomes& a, const CellOutcomes& b) {
  Comparison c;
  std::vector<double> ra, rb;
  int only_a = 0, only_b = 0;
  for (const auto& [seed, eps_a] : a.success) {
    auto it = b.success.find(seed);
    if (it == b.success.end()) continue;
    int ok_a = 0, ok_b = 0, n = 0;
    for (const auto& [e, sa] : eps_a) {
      auto jt = it->second.find(e);
      if (jt == it->second.end()) continue;
      ++n;
      ok_a += sa;
      ok_b += jt->second;
      if (sa && !jt->second) ++only_a;
      if (!sa && jt->second) ++only_b;
    }
    if (n == 0) continue;
    c.episodes += n;
    ra.push_back(static_cast<double>(ok_a) / n);
    rb.push_back(static_cast<double>(ok_b) / n);
  }
  c.seeds = static_cast<int>(ra.size());
  for (size_t i = 0; i < ra.size(); ++i) c.diff += (ra[i] - rb[i]) / static_cast<double>(ra.size());
  if (ra.size() >= 2) {
    auto t = PairedTTest(ra, rb);
    if (t.ok()) c.t = *t;
  }
  c.mcnemar = McNemarExact(only_a, only_b);
  return c;
}

Status OutcomeTable::AddEpisode(const json& row, const std::string& variant) {
  for (const char* f : {"task", "method", "seed", "episode", "success"})
    if (!row.contains(f)) return InvalidArgument(std::string("episode row without '") + f + "': " + row.dump());
  CellKey k;
  k.task = row["task"].get<std::string>();
  k.method = row["method"].get<std::string>();
  k.K = row.contains("K") && row["K"].is_number() ? row["K"].get<int>() : 0;
  k.s = row.contains("s") && row["s"].is_number() ? row["s"].get<double>() : 0.0;
  k.variant = variant;
  CellOutcomes& cell = cells_[k];
  const int64_t seed = row["seed"].get<int64_t>();
  const int episode = row["episode"].get<int>();
  const bool ok = row["success"].get<bool>();
  auto& eps = cell.success[seed];
  auto it = eps.find(episode);
  if (it != eps.end()) {
    ++repeats_;
    if (it->second != ok) ++conflicts_;
    return Status::Ok();
  }
  eps[episode] = ok;
  const int plan_calls = row.value("plan_calls", 0);
  if (plan_calls > 0) {
    cell.ms_per_plan.push_back(row.value("ms_per_plan", 0.0));
    if (row.contains("record") && row["record"].is_object() && row["record"].contains("prior_ms_per_plan"))
      cell.prior_ms_per_plan.push_back(row["record"]["prior_ms_per_plan"].get<double>());
  }
  return Status::Ok();
}

const CellOutcomes* OutcomeTable::Find(const CellKey& key) const {
  auto it = cells_.find(key);
  return it == cells_.end() ? nullptr : &it->second;
}

json OutcomeTable::ToJson() const {
  json cells = json::array();
  for (const auto& [k, c] : cells_) {
    json seeds = json::object();
    for (const auto& [seed, eps] : c.success) {
      const int last = eps.empty() ? -1 : eps.rbegin()->first;
      std::string s(static_cast<size_t>(last + 1), '.');
      for (const auto& [e, ok] : eps) s[static_cast<size_t>(e)] = ok ? '1' : '0';
      seeds[std::to_string(seed)] = s;
    }
    cells.push_back({{"task", k.task}, {"method", k.method}, {"K", k.K}, {"s", k.s}, {"variant", k.variant},
                     {"outcomes", seeds}, {"ms_per_plan", c.ms_per_plan}, {"prior_ms_per_plan", c.prior_ms_per_plan}});
  }
  return {{"format", "prism-outcomes-v1"}, {"cells", cells}};
}

StatusOr<OutcomeTable> OutcomeTable::FromJson(const json& j) {
  if (!j.is_object() || j.value("format", "") != "prism-outcomes-v1" || !j.contains("cells") || !j["cells"].is_array())
    return InvalidArgument("not a prism-outcomes-v1 document (want {\"format\": \"prism-outcomes-v1\", \"cells\": [...]})");
  OutcomeTable t;
  try {
    for (const auto& c : j["cells"]) {
      CellKey k{c.at("task").get<std::string>(), c.at("method").get<std::string>(), c.at("K").get<int>(),
                c.at("s").get<double>(), c.at("variant").get<std::string>()};
      CellOutcomes& cell = t.cells_[k];
      for (const auto& [seed, s] : c.at("outcomes").items()) {
        auto& eps = cell.success[std::stoll(seed)];
        const std::string str = s.get<std::string>();
        for (size_t e = 0; e < str.size(); ++e)
          if (str[e] != '.') eps[static_cast<int>(e)] = str[e] == '1';
      }
      cell.ms_per_plan = c.value("ms_per_plan", std::vector<double>{});
      cell.prior_ms_per_plan = c.value("prior_ms_per_plan", std::vector<double>{});
    }
  } catch (const std::exception& e) {
    return InvalidArgument(std::string("outcomes document: ") + e.what());
  }
  return t;
}

}  // namespace prism::experiments
