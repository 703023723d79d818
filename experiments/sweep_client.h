// The submitter's side of the HTTP API (docs/api.md, "Sweeps"): submit a sweep, read its
// summary, its episodes and its jobs. One SweepClient per thread.
//
// Errors carry the server's problem+json detail (and each invalid field's pointer), so a bad
// sweep file reads as "POST /v1/sweeps: 422 ... /grid/K/0: must be >= 1".
#pragma once

#include <memory>
#include <string>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace httplib {
class Client;
}

namespace prism::experiments {

class SweepClient {
 public:
  // `url`: http://host:port. `token`: the submitter token (empty: none sent).
  static StatusOr<std::unique_ptr<SweepClient>> Create(const std::string& url, const std::string& token);
  ~SweepClient();

  // POST /v1/sweeps; the summary ({"id", "created", ...}). An identical spec answers the existing sweep.
  StatusOr<nlohmann::json> Submit(const nlohmann::json& spec);
  StatusOr<nlohmann::json> Summary(int64_t id);   // GET /v1/sweeps/{id}
  StatusOr<nlohmann::json> Episodes(int64_t id);  // the "episodes" array of GET /v1/sweeps/{id}/episodes
  StatusOr<nlohmann::json> Jobs(int64_t id);      // the "jobs" array of GET /v1/sweeps/{id}/jobs
  const std::string& url() const { return url_; }

 private:
  SweepClient() = default;
  StatusOr<nlohmann::json> Request(const std::string& method, const std::string& path, const nlohmann::json* body);
  std::unique_ptr<httplib::Client> http_;
  std::string url_, token_;
};

}  // namespace prism::experiments
