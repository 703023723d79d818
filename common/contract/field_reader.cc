#include "common/contract/field_reader.h"

#include <cmath>

namespace prism::contract {

using nlohmann::json;

std::string DescribeJson(const json& v) {
  std::string type = v.is_number_integer() ? "integer" : v.is_number() ? "number" : v.type_name();
  std::string text = v.dump();
  if (text.size() > 60) text = text.substr(0, 57) + "...";
  return type + " " + text;
}

FieldReader::FieldReader(const json& j, std::string where) : j_(j), where_(std::move(where)) {
  if (!j_.is_object()) status_ = InvalidArgument(where_ + " must be a JSON object, got " + DescribeJson(j_));
}

void FieldReader::Fail(Status status) {
  if (status_.ok() && !status.ok()) status_ = std::move(status);
}

void FieldReader::Bad(const char* key, const std::string& what, const json& got) {
  Fail(InvalidArgument(where_ + "." + key + " must be " + what + ", got " + DescribeJson(got)));
}

void FieldReader::OnlyFields(std::initializer_list<const char*> known) {
  if (!status_.ok()) return;
  for (const auto& [key, _] : j_.items()) {
    bool ok = false;
    for (const char* k : known) ok = ok || key == k;
    if (ok) continue;
    std::string list;
    for (const char* k : known) list += (list.empty() ? "" : ", ") + std::string(k);
    Fail(InvalidArgument(where_ + " has an unknown field \"" + key + "\" (known: " + list + ")"));
    return;
  }
}

const json* FieldReader::Member(const char* key) const {
  if (!j_.is_object()) return nullptr;
  auto it = j_.find(key);
  return it == j_.end() ? nullptr : &*it;
}

const json* FieldReader::Find(const char* key, bool required) {
  if (!status_.ok()) return nullptr;
  const json* v = Member(key);
  if (v == nullptr && required) Fail(InvalidArgument(where_ + " lacks the required field \"" + std::string(key) + "\""));
  return v;
}

std::optional<int64_t> FieldReader::OptionalInt(const char* key, int64_t lo, int64_t hi) {
  const json* v = Find(key, false);
  if (v == nullptr || v->is_null()) return std::nullopt;
  const std::string what = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
  bool in_range = v->is_number_integer();
  int64_t x = 0;
  if (in_range && v->is_number_unsigned()) {
    const uint64_t u = v->get<uint64_t>();
    in_range = u <= static_cast<uint64_t>(INT64_MAX);
    x = static_cast<int64_t>(u);
  } else if (in_range) {
    x = v->get<int64_t>();
  }
  if (!in_range || x < lo || x > hi) {
    Bad(key, what, *v);
    return std::nullopt;
  }
  return x;
}

int64_t FieldReader::Int(const char* key, int64_t lo, int64_t hi) {
  if (Find(key, true) == nullptr) return lo;
  if (Member(key)->is_null()) {
    Bad(key, "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]", *Member(key));
    return lo;
  }
  return OptionalInt(key, lo, hi).value_or(lo);
}

std::optional<double> FieldReader::OptionalNumber(const char* key, double lo, double hi) {
  const json* v = Find(key, false);
  if (v == nullptr || v->is_null()) return std::nullopt;
  const std::string what = "a finite number in [" + json(lo).dump() + ", " + json(hi).dump() + "]";
  const double x = v->is_number() ? v->get<double>() : NAN;
  if (!std::isfinite(x) || x < lo || x > hi) {
    Bad(key, what, *v);
    return std::nullopt;
  }
  return x;
}

double FieldReader::Number(const char* key, double lo, double hi) {
  if (Find(key, true) == nullptr) return lo;
  if (Member(key)->is_null()) {
    Bad(key, "a number", *Member(key));
    return lo;
  }
  return OptionalNumber(key, lo, hi).value_or(lo);
}

bool FieldReader::Bool(const char* key) {
  const json* v = Find(key, true);
  if (v == nullptr) return false;
  if (!v->is_boolean()) {
    Bad(key, "a boolean", *v);
    return false;
  }
  return v->get<bool>();
}

std::optional<std::string> FieldReader::OptionalString(const char* key, size_t max_length) {
  const json* v = Find(key, false);
  if (v == nullptr || v->is_null()) return std::nullopt;
  if (!v->is_string() || v->get_ref<const std::string&>().empty() || v->get_ref<const std::string&>().size() > max_length) {
    Bad(key, "a string of 1 to " + std::to_string(max_length) + " characters", *v);
    return std::nullopt;
  }
  return v->get<std::string>();
}

std::string FieldReader::String(const char* key, size_t max_length) {
  if (Find(key, true) == nullptr) return "";
  if (Member(key)->is_null()) {
    Bad(key, "a string of 1 to " + std::to_string(max_length) + " characters", *Member(key));
    return "";
  }
  return OptionalString(key, max_length).value_or("");
}

}  // namespace prism::contract
