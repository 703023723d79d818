// FieldReader: reads typed fields of one JSON object without ever throwing.
//
// Every parser of wire data (JobSpec, EpisodeRecord, ModelRef) reads through it, so a wrong type,
// an out-of-range or non-finite number, or a missing field becomes one InvalidArgument naming the
// field ("job.seed must be an integer in [0, 9223372036854775807], got \"7\""), never a
// nlohmann::json exception. The first error wins; later reads return defaults and do nothing.
//
//   FieldReader r(j, "job");
//   const int64_t seed = r.Int("seed", 0, INT64_MAX);
//   const std::optional<int64_t> k = r.OptionalInt("K", 1, 65536);   // absent or null: nullopt
//   PRISM_RETURN_IF_ERROR(r.status());
#pragma once

#include <cstdint>
#include <initializer_list>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::contract {

class FieldReader {
 public:
  // `where` names the object in messages ("job", "records[2]"). A non-object is an error at once. The reader
  // keeps a reference to `j`, which must outlive it (not a temporary).
  FieldReader(const nlohmann::json& j, std::string where);

  int64_t Int(const char* key, int64_t lo, int64_t hi);
  std::optional<int64_t> OptionalInt(const char* key, int64_t lo, int64_t hi);  // absent or null: nullopt
  double Number(const char* key, double lo, double hi);                         // finite, in [lo, hi]
  std::optional<double> OptionalNumber(const char* key, double lo, double hi);
  bool Bool(const char* key);
  std::string String(const char* key, size_t max_length);                         // 1 to max_length characters
  std::optional<std::string> OptionalString(const char* key, size_t max_length);  // absent or null: nullopt
  // Records an error naming the first member not in `known` ("job has an unknown field \"x\" (known: a, b)").
  void OnlyFields(std::initializer_list<const char*> known);
  // The raw member (absent: nullptr); for nested objects parsed by their own FromJson.
  const nlohmann::json* Member(const char* key) const;

  // Records an error found by a caller (e.g. a nested parser); ignored when one is already recorded.
  void Fail(Status status);
  const Status& status() const { return status_; }
  const std::string& where() const { return where_; }

 private:
  const nlohmann::json* Find(const char* key, bool required);
  void Bad(const char* key, const std::string& what, const nlohmann::json& got);

  const nlohmann::json& j_;
  std::string where_;
  Status status_;
};

// "integer 7", "string \"7\"", "object {...}" (long values cut): for error messages.
std::string DescribeJson(const nlohmann::json& v);

}  // namespace prism::contract
