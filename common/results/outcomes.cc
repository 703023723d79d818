#include "common/results/outcomes.h"

#include <cstdio>

#include "common/contract/episode_record.h"
#include "common/contract/field_reader.h"
#include "common/contract/job_spec.h"

namespace prism {

using nlohmann::json;

std::string CellKey::ToString() const {
  char buf[64];
  std::string out = task + " " + method;
  if (k) out += " K=" + std::to_string(*k);
  if (s) {
    std::snprintf(buf, sizeof buf, " s=%g", *s);
    out += buf;
  }
  if (variant != "{}") out += " " + variant;
  return out;
}

CellKey CellKey::Make(const std::string& task, const std::string& method, int k, double s, const std::string& variant) {
  CellKey key{task, method, k, s, variant};
  if (auto m = ParseMethod(method); m.ok()) {
    const contract::CellAxes axes = contract::AxesOf(*m, k, s);
    key.k = axes.k;
    key.s = axes.s;
  }
  return key;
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

int CellOutcomes::SeedEpisodes(int64_t seed) const {
  auto it = success.find(seed);
  return it == success.end() ? 0 : static_cast<int>(it->second.size());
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
  contract::FieldReader r(row, "episode row");
  CellKey k;
  k.task = r.String("task", 64);
  k.method = r.String("method", 64);
  if (auto K = r.OptionalInt("K", 1, 65536)) k.k = static_cast<int>(*K);
  k.s = r.OptionalNumber("s", 0, 1e6);
  k.variant = variant;
  const int64_t seed = r.Int("seed", 0, INT64_MAX);
  const int episode = static_cast<int>(r.Int("episode", 0, 1000000000));
  const bool ok = r.Bool("success");
  const int plan_calls = static_cast<int>(r.OptionalInt("plan_calls", 0, 1000000000).value_or(0));
  const double ms_per_plan = r.OptionalNumber("ms_per_plan", 0, 1e300).value_or(0.0);
  std::optional<std::string> digest;
  if (const json* d = r.Member("models_sha256"); d != nullptr && d->is_string()) digest = d->get<std::string>();
  std::optional<contract::EpisodeRecord> record;
  if (const json* rec = r.Member("record"); rec != nullptr && !rec->is_null()) {
    auto parsed = contract::EpisodeRecord::FromJson(*rec, "episode row.record");
    if (!parsed.ok()) r.Fail(parsed.status());
    else record = *parsed;
  }
  if (!r.status().ok()) return InvalidArgument(r.status().message() + ": " + row.dump().substr(0, 300));
  Add(k, seed, episode, ok, plan_calls, ms_per_plan, record ? record->prior_ms_per_plan : 0.0, digest);
  return Status::Ok();
}

void OutcomeTable::Add(const CellKey& key, int64_t seed, int episode, bool success, int plan_calls, double ms_per_plan,
                       double prior_ms_per_plan, const std::optional<std::string>& models_sha256) {
  CellOutcomes& cell = cells_[key];
  auto& eps = cell.success[seed];
  auto it = eps.find(episode);
  if (it != eps.end()) {
    ++repeats_;
    if (it->second != success) ++conflicts_;
    return;
  }
  eps[episode] = success;
  if (models_sha256) cell.models_sha256.insert(*models_sha256);
  if (plan_calls > 0) {
    cell.ms_per_plan.push_back(ms_per_plan);
    cell.prior_ms_per_plan.push_back(prior_ms_per_plan);
  }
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
    cells.push_back({{"task", k.task}, {"method", k.method}, {"K", k.k.value_or(0)}, {"s", k.s.value_or(0.0)}, {"variant", k.variant},
                     {"outcomes", seeds}, {"ms_per_plan", c.ms_per_plan}, {"prior_ms_per_plan", c.prior_ms_per_plan},
                     {"models_sha256", c.models_sha256}});
  }
  // The determinism check's counts travel with the outcomes, so a document rebuilt from them (--from) reports it.
  return {{"format", "prism-outcomes-v1"}, {"cells", cells}, {"repeats", repeats_}, {"conflicts", conflicts_}};
}

StatusOr<OutcomeTable> OutcomeTable::FromJson(const json& j) {
  if (!j.is_object() || j.value("format", "") != "prism-outcomes-v1" || !j.contains("cells") || !j["cells"].is_array())
    return InvalidArgument("not a prism-outcomes-v1 document (want {\"format\": \"prism-outcomes-v1\", \"cells\": [...]})");
  OutcomeTable t;
  try {
    for (const auto& c : j["cells"]) {
      CellKey k{c.at("task").get<std::string>(), c.at("method").get<std::string>(), std::nullopt, std::nullopt,
                c.at("variant").get<std::string>()};
      if (const int K = c.at("K").get<int>(); K > 0) k.k = K;  // 0: no K (the format's sentinel)
      if (const double sc = c.at("s").get<double>(); sc > 0) k.s = sc;
      CellOutcomes& cell = t.cells_[k];
      for (const auto& [seed, s] : c.at("outcomes").items()) {
        auto& eps = cell.success[std::stoll(seed)];
        const std::string str = s.get<std::string>();
        for (size_t e = 0; e < str.size(); ++e)
          if (str[e] != '.') eps[static_cast<int>(e)] = str[e] == '1';
      }
      cell.ms_per_plan = c.value("ms_per_plan", std::vector<double>{});
      cell.prior_ms_per_plan = c.value("prior_ms_per_plan", std::vector<double>{});
      for (const auto& d : c.value("models_sha256", std::vector<std::string>{})) cell.models_sha256.insert(d);
    }
    t.repeats_ = j.value("repeats", 0);  // absent in documents written before the counts were kept
    t.conflicts_ = j.value("conflicts", 0);
  } catch (const std::exception& e) {
    return InvalidArgument(std::string("outcomes document: ") + e.what());
  }
  return t;
}

}  // namespace prism
