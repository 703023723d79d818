#include "common/contract/eval_protocol.h"

#include <set>

#include "common/contract/field_reader.h"

namespace prism::contract {
namespace {

const std::set<std::string> kFields = {"goal_offset",   "budget",        "mode",    "pairs",     "stored_frames",
                                       "set_state_substep", "cem_std_floor", "history", "warm_start"};
constexpr const char* kFieldList =
    "goal_offset, budget, mode, pairs, stored_frames, set_state_substep, cem_std_floor, history, warm_start";

}  // namespace

const char* PairSourceName(PairSource p) { return p == PairSource::kTrainSet ? "train" : "eval"; }
const char* WarmStartName(WarmStart w) { return w == WarmStart::kShift ? "shift" : "reset"; }

EvalProtocol EvalProtocol::Reference() {
  EvalProtocol p;
  p.pairs = PairSource::kTrainSet;
  p.stored_frames = true;
  p.set_state_substep = true;
  p.cem_std_floor = false;
  p.history = 1;
  p.warm_start = WarmStart::kShift;
  return p;
}

std::optional<EvalProtocol> EvalProtocol::Preset(const std::string& mode) {
  if (mode == "heldout") return Heldout();
  if (mode == "reference") return Reference();
  return std::nullopt;
}

bool EvalProtocol::SwitchesEqual(const EvalProtocol& o) const {
  return pairs == o.pairs && stored_frames == o.stored_frames && set_state_substep == o.set_state_substep &&
         cem_std_floor == o.cem_std_floor && history == o.history && warm_start == o.warm_start;
}

std::string EvalProtocol::Mode() const {
  if (SwitchesEqual(Heldout())) return "heldout";
  if (SwitchesEqual(Reference())) return "reference";
  return "custom";
}

Status EvalProtocol::ApplyJson(const nlohmann::json& j, std::vector<FieldError>* errors) {
  if (errors) errors->clear();
  std::vector<FieldError> found;
  auto done = [&]() -> Status {
    if (found.empty()) return Status::Ok();
    const Status first = InvalidArgument(found.front().message);
    if (errors) *errors = std::move(found);
    return first;
  };
  if (!j.is_object()) {
    found.push_back({"", "protocol must be a JSON object, got " + DescribeJson(j)});
    return done();
  }
  for (const auto& [k, v] : j.items())
    if (!kFields.count(k)) found.push_back({k, "unknown protocol field '" + k + "' (known: " + std::string(kFieldList) + ")"});
  EvalProtocol p = *this;
  auto fail = [&](const std::string& field, const std::string& what) {
    found.push_back({field, "protocol." + field + " " + what + ", got " + DescribeJson(j[field])});
  };
  // The preset first, so the other fields override it; goal_offset and budget are not part of it.
  if (j.contains("mode")) {
    const auto& m = j["mode"];
    const std::optional<EvalProtocol> preset = m.is_string() ? Preset(m.get<std::string>()) : std::nullopt;
    if (!preset && m != "custom") {
      fail("mode", "must be \"heldout\", \"reference\" or \"custom\"");
    } else if (preset) {  // "custom" (what ToJson writes for a mix) applies no preset: the fields say everything
      const int g = p.goal_offset, b = p.budget;
      p = *preset;
      p.goal_offset = g, p.budget = b;
    }
  }
  auto choice = [&](const char* field, const char* a, const char* b, bool* is_b) {
    if (!j.contains(field)) return;
    const auto& v = j[field];
    if (v.is_string() && (v == a || v == b))
      *is_b = v == b;
    else
      fail(field, std::string("must be \"") + a + "\" or \"" + b + "\"");
  };
  bool train = p.pairs == PairSource::kTrainSet, shift = p.warm_start == WarmStart::kShift;
  choice("pairs", "eval", "train", &train);
  choice("warm_start", "reset", "shift", &shift);
  p.pairs = train ? PairSource::kTrainSet : PairSource::kEvalSet;
  p.warm_start = shift ? WarmStart::kShift : WarmStart::kReset;
  for (const auto& [field, dst] : {std::pair{"stored_frames", &p.stored_frames}, std::pair{"set_state_substep", &p.set_state_substep},
                                   std::pair{"cem_std_floor", &p.cem_std_floor}}) {
    if (!j.contains(field)) continue;
    if (j[field].is_boolean())
      *dst = j[field].get<bool>();
    else
      fail(field, "must be true or false");
  }
  struct IntField {
    const char* name;
    int64_t lo, hi;
    int* dst;
  };
  for (const IntField& f : {IntField{"goal_offset", 1, 10000, &p.goal_offset}, IntField{"budget", 1, 100000, &p.budget},
                            IntField{"history", 0, 16, &p.history}}) {
    if (!j.contains(f.name)) continue;
    FieldReader r(j, "protocol");
    const std::optional<int64_t> v = r.OptionalInt(f.name, f.lo, f.hi);
    if (!r.status().ok())
      found.push_back({f.name, r.status().message()});
    else if (v)
      *f.dst = static_cast<int>(*v);  // null: absent, as before the switches existed
  }
  if (!found.empty()) return done();
  *this = p;
  return Status::Ok();
}

nlohmann::json EvalProtocol::ToJson() const {
  nlohmann::json j = {{"goal_offset", goal_offset}, {"budget", budget}};
  if (SwitchesEqual(Heldout())) return j;
  j["mode"] = Mode();
  j["pairs"] = PairSourceName(pairs);
  j["stored_frames"] = stored_frames;
  j["set_state_substep"] = set_state_substep;
  j["cem_std_floor"] = cem_std_floor;
  j["history"] = history;
  j["warm_start"] = WarmStartName(warm_start);
  return j;
}

}  // namespace prism::contract
