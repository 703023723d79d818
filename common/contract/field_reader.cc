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

bool FieldReader::Bad(const char* key, const std::string& what, const json& got) {
  Fail(InvalidArgument(where_ + "." + key + " must be " + what + ", got " + DescribeJson(got)));
  return false;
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
  if (!v->is_number_integer()) return Bad(key, what, *v), std::nullopt;
  if (v->is_number_unsigned()) {
    const uint64_t u = v->get<uint64_t>();
    if (u > static_cast<uint64_t>(INT64_MAX) || static_cast<int64_t>(u) > hi || static_cast<int64_t>(u) < lo)
      return Bad(key, what, *v), std::nullopt;
    return static_cast<int64_t>(u);
  }
  const int64_t x = v->get<int64_t>();
  if (x < lo || x > hi) return Bad(key, what, *v), std::nullopt;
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
  if (!v->is_number()) return Bad(key, what, *v), std::nullopt;
  const double x = v->get<double>();
  if (!std::isfinite(x) || x < lo || x > hi) return Bad(key, what, *v), std::nullopt;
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
  if (!v->is_boolean()) return Bad(key, "a boolean", *v);
  return v->get<bool>();
}

std::string FieldReader::String(const char* key, size_t max_length) {
  const json* v = Find(key, true);
  if (v == nullptr) return "";
  const std::string what = "a string of 1 to " + std::to_string(max_length) + " characters";
  if (!v->is_string()) return Bad(key, what, *v), "";
  const std::string& s = v->get_ref<const std::string&>();
  if (s.empty() || s.size() > max_length) return Bad(key, what, *v), "";
  return s;
}

}  // namespace prism::contract
