// The HTTP API: routes, authentication, request parsing and responses.
// Endpoints and bodies are documented in docs/api.md. Every error is an
// application/problem+json body; validation never writes a row.
#pragma once

#include <optional>
#include <string>

#include <httplib.h>

#include "server/job_store.h"
#include "server/metrics.h"
#include "server/sweep_spec.h"

namespace prism::server {

struct ApiConfig {
  std::string submit_token;  // required for POST /v1/sweeps and cancel; empty: open
  std::string worker_token;  // required for /v1/jobs/*; empty: open
  // Required for every GET except /healthz (the dashboard, sweeps, results, episodes, jobs, metrics); empty: reads
  // are open. Sent as "Authorization: Bearer <token>", or as HTTP Basic with the token as password (any user
  // name), so a browser prompts for it and the dashboard works without code changes.
  std::string read_token;
  SweepLimits limits;
  size_t max_body_bytes = 1 << 20;
};

class HttpApi {
 public:
  HttpApi(JobStore& store, Metrics& metrics, ApiConfig config)
      : store_(store), metrics_(metrics), config_(std::move(config)) {}
  // Adds every route, the error handler (problem+json for httplib's own 4xx)
  // and the response counter to `server`.
  void Register(httplib::Server& server);

 private:
  bool Authorized(const httplib::Request& req, httplib::Response& res, const std::string& token,
                  const char* role);
  // The read-token check of a GET, run before routing; false when it answered 401.
  bool ReadAuthorized(const httplib::Request& req, httplib::Response& res);
  void PostSweep(const httplib::Request& req, httplib::Response& res);
  void ListSweeps(const httplib::Request& req, httplib::Response& res);
  void GetSweep(const httplib::Request& req, httplib::Response& res);
  void CancelSweep(const httplib::Request& req, httplib::Response& res);
  void Results(const httplib::Request& req, httplib::Response& res);
  void Episodes(const httplib::Request& req, httplib::Response& res);
  void Jobs(const httplib::Request& req, httplib::Response& res);
  void Dashboard(const httplib::Request& req, httplib::Response& res);
  void Claim(const httplib::Request& req, httplib::Response& res);
  // What every call on a leased job carries: /v1/jobs/<id>/..., a JSON object body and its lease token.
  struct LeasedCall {
    int64_t id;
    nlohmann::json body;
    std::string token;
  };
  // Checks the worker token, the job id, the body and its lease token; nullopt when it already answered 4xx.
  std::optional<LeasedCall> ParseLeasedCall(const httplib::Request& req, httplib::Response& res);
  void Heartbeat(const httplib::Request& req, httplib::Response& res);
  void Complete(const httplib::Request& req, httplib::Response& res);
  void Fail(const httplib::Request& req, httplib::Response& res);
  void Release(const httplib::Request& req, httplib::Response& res);

  JobStore& store_;
  Metrics& metrics_;
  ApiConfig config_;
};

}  // namespace prism::server
