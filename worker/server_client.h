// The worker's side of the job protocol (docs/api.md, "Worker protocol"),
// over HTTP with a bearer token. One ServerClient per thread.
//
// Errors: 409 (stale lease, cancelled job) -> FailedPrecondition; 401/403 ->
// InvalidArgument (a configuration problem, retrying won't help); network
// errors and 5xx -> Unavailable (retry later); other 4xx -> InvalidArgument.
#pragma once

#include <memory>
#include <optional>
#include <string>

#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace httplib {
class Client;
}

namespace prism::worker {

struct Lease {
  int64_t job_id = 0;
  int64_t sweep_id = 0;
  int attempt = 0;
  std::string token;
  double lease_seconds = 60;
  nlohmann::json spec;  // the job: task, method, K, s, seed, first_episode, episodes, planner, protocol, models
};

class ServerClient {
 public:
  // `url`: http://host:port. `token`: the worker token (empty: none sent).
  static StatusOr<std::unique_ptr<ServerClient>> Create(const std::string& url, const std::string& token);
  ~ServerClient();

  // An empty optional when there is nothing to do (204).
  StatusOr<std::optional<Lease>> Claim(const std::string& worker_name);
  Status Heartbeat(const Lease& lease);
  Status Complete(const Lease& lease, const nlohmann::json& records, const nlohmann::json& run);
  Status Fail(const Lease& lease, const std::string& error);
  Status Release(const Lease& lease);

 private:
  ServerClient() = default;
  StatusOr<nlohmann::json> Post(const std::string& path, const nlohmann::json& body, int* http_status);
  std::unique_ptr<httplib::Client> http_;
};

}  // namespace prism::worker
