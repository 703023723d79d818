#include "server/http_api.h"

#include <charconv>
#include <chrono>

#include <spdlog/spdlog.h>

#include "common/planning/method.h"
#include "server/auth.h"
#include "server/dashboard.h"
#include "server/problem.h"
#include "server/results.h"

namespace prism::server {
namespace {

using nlohmann::json;

std::optional<int64_t> ParseId(const std::string& s) {
  int64_t v = 0;
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || v < 1) return std::nullopt;
  return v;
}

// Parses a JSON request body; on failure sends 400 and returns discarded.
json ParseBody(const httplib::Request& req, httplib::Response& res, bool allow_empty = false) {
  if (req.body.empty() && allow_empty) return json::object();
  json j = json::parse(req.body, nullptr, false);
  if (j.is_discarded()) {
    SendProblem(req, res, 400, "the request body is not valid JSON" +
                                   std::string(req.body.empty() ? " (it is empty)" : ""));
    return j;
  }
  if (!j.is_object()) {
    SendProblem(req, res, 400, std::string("the request body must be a JSON object, got ") + j.type_name());
    return json::value_t::discarded;
  }
  return j;
}

// The lease token of a worker-protocol body, or sends 400.
std::optional<std::string> LeaseToken(const json& body, const httplib::Request& req, httplib::Response& res) {
  if (!body.contains("lease_token") || !body["lease_token"].is_string() || body["lease_token"].get<std::string>().empty()) {
    SendProblem(req, res, 400, "missing \"lease_token\" (a string): send the token POST /v1/jobs/claim returned");
    return std::nullopt;
  }
  return body["lease_token"].get<std::string>();
}

}  // namespace

bool HttpApi::Authorized(const httplib::Request& req, httplib::Response& res, const std::string& token,
                         const char* role) {
  if (token.empty()) return true;
  const std::string given = BearerToken(req.get_header_value("Authorization"));
  if (!given.empty() && SecretsEqual(given, token)) return true;
  res.set_header("WWW-Authenticate", "Bearer realm=\"prism\"");
  SendProblem(req, res, 401,
              given.empty() ? std::string("missing bearer token: send \"Authorization: Bearer <") + role + " token>\""
                            : std::string("the bearer token is not a valid ") + role + " token");
  return false;
}

bool HttpApi::ReadAuthorized(const httplib::Request& req, httplib::Response& res) {
  if (config_.read_token.empty() || req.method != "GET" || req.path == "/healthz") return true;
  const std::string header = req.get_header_value("Authorization");
  std::string given = BearerToken(header);
  if (given.empty()) given = BasicPassword(header);
  if (!given.empty() && SecretsEqual(given, config_.read_token)) return true;
  res.set_header("WWW-Authenticate", "Basic realm=\"prism (reader token as password)\"");
  SendProblem(req, res, 401,
              given.empty() ? std::string("reads need the reader token: send \"Authorization: Bearer <reader token>\" "
                                          "(or HTTP Basic with the token as password)")
                            : std::string("the token is not a valid reader token"));
  return false;
}

void HttpApi::Register(httplib::Server& s) {
  auto bind = [this](void (HttpApi::*fn)(const httplib::Request&, httplib::Response&)) {
    return [this, fn](const httplib::Request& req, httplib::Response& res) { (this->*fn)(req, res); };
  };
  s.set_payload_max_length(config_.max_body_bytes);
  s.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    return ReadAuthorized(req, res) ? httplib::Server::HandlerResponse::Unhandled : httplib::Server::HandlerResponse::Handled;
  });
  s.Get("/", [](const httplib::Request&, httplib::Response& res) { res.set_content(DashboardHtml(), "text/html; charset=utf-8"); });
  s.Get("/healthz", [](const httplib::Request&, httplib::Response& res) { SendJson(res, 200, {{"status", "ok"}}); });
  s.Get("/metrics", [this](const httplib::Request& req, httplib::Response& res) {
    auto counts = store_.JobCountsByState();
    if (!counts.ok()) return SendStatus(req, res, counts.status());
    res.set_content(metrics_.Render(*counts), "text/plain; version=0.0.4");
  });
  s.Post("/v1/sweeps", bind(&HttpApi::PostSweep));
  s.Get("/v1/sweeps", bind(&HttpApi::ListSweeps));
  s.Get(R"(/v1/sweeps/(\d+))", bind(&HttpApi::GetSweep));
  s.Post(R"(/v1/sweeps/(\d+)/cancel)", bind(&HttpApi::CancelSweep));
  s.Get(R"(/v1/sweeps/(\d+)/results)", bind(&HttpApi::Results));
  s.Get(R"(/v1/sweeps/(\d+)/episodes)", bind(&HttpApi::Episodes));
  s.Get(R"(/v1/sweeps/(\d+)/jobs)", bind(&HttpApi::Jobs));
  s.Get("/v1/dashboard", bind(&HttpApi::Dashboard));
  s.Post("/v1/jobs/claim", bind(&HttpApi::Claim));
  s.Post(R"(/v1/jobs/(\d+)/heartbeat)", bind(&HttpApi::Heartbeat));
  s.Post(R"(/v1/jobs/(\d+)/complete)", bind(&HttpApi::Complete));
  s.Post(R"(/v1/jobs/(\d+)/fail)", bind(&HttpApi::Fail));
  s.Post(R"(/v1/jobs/(\d+)/release)", bind(&HttpApi::Release));

  const size_t limit = config_.max_body_bytes;
  // httplib answers some errors itself (404 for unknown routes, 413 for big bodies); give them problem bodies.
  s.set_error_handler(httplib::Server::HandlerWithResponse([limit](const httplib::Request& req, httplib::Response& res) {
    if (!res.body.empty()) return httplib::Server::HandlerResponse::Unhandled;
    std::string detail = "HTTP " + std::to_string(res.status);
    if (res.status == 404) detail = "no endpoint " + req.method + " " + req.path + " (see docs/api.md)";
    if (res.status == 413) detail = "the request body is larger than this server's limit of " + std::to_string(limit) + " bytes";
    if (res.status == 400) detail = "malformed HTTP request";
    SendProblem(req, res, res.status, detail);
    return httplib::Server::HandlerResponse::Handled;
  }));
  s.set_exception_handler([](const httplib::Request& req, httplib::Response& res, std::exception_ptr ep) {
    std::string what = "unknown exception";
    try {
      if (ep) std::rethrow_exception(ep);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    spdlog::error("event=exception path={} what=\"{}\"", req.path, what);
    SendProblem(req, res, 500, "internal error: " + what);
  });
  s.set_logger([this](const httplib::Request& req, const httplib::Response& res) {
    metrics_.CountResponse(res.status);
    if (res.status >= 500) spdlog::error("event=http method={} path={} status={}", req.method, req.path, res.status);
    else spdlog::debug("event=http method={} path={} status={}", req.method, req.path, res.status);
  });
}

void HttpApi::PostSweep(const httplib::Request& req, httplib::Response& res) {
  if (!Authorized(req, res, config_.submit_token, "submitter")) return;
  std::optional<std::string> key;
  if (req.has_header("Idempotency-Key")) {
    key = req.get_header_value("Idempotency-Key");
    if (key->empty() || key->size() > 200)
      return SendProblem(req, res, 400, "Idempotency-Key must be 1 to 200 characters");
  }
  json spec = ParseBody(req, res);
  if (spec.is_discarded()) return;
  std::vector<FieldError> errors;
  auto plan = ValidateAndPlan(spec, config_.limits, &errors);
  if (!plan.ok()) {
    json list = json::array();
    for (const auto& e : errors) list.push_back(e.ToJson());
    return SendProblem(req, res, 422,
                       "the sweep spec is invalid (" + std::to_string(errors.size()) + " problem" +
                           (errors.size() == 1 ? "" : "s") + "; see errors and schemas/sweep.schema.json): " +
                           plan.status().message(),
                       {{"errors", list}});
  }
  auto created = store_.CreateSweep(*plan, key);
  if (!created.ok()) return SendStatus(req, res, created.status());
  auto summary = store_.GetSweep(created->id);
  if (!summary.ok()) return SendStatus(req, res, summary.status());
  json body = summary->ToJson();
  body["created"] = created->created;
  res.set_header("Location", "/v1/sweeps/" + std::to_string(created->id));
  if (created->created)
    spdlog::info("event=sweep_created sweep={} name=\"{}\" cells={} jobs={} episodes={}", created->id, plan->name,
                 plan->cells, plan->jobs.size(), plan->episodes_total);
  SendJson(res, created->created ? 202 : 200, body);
}

void HttpApi::ListSweeps(const httplib::Request& req, httplib::Response& res) {
  int limit = 50;
  std::optional<int64_t> cursor;
  if (req.has_param("limit")) {
    auto l = ParseId(req.get_param_value("limit"));
    if (!l || *l > 500) return SendProblem(req, res, 400, "limit must be an integer in [1, 500]");
    limit = static_cast<int>(*l);
  }
  if (req.has_param("cursor")) {
    cursor = ParseId(req.get_param_value("cursor"));
    if (!cursor) return SendProblem(req, res, 400, "cursor must be the \"next\" value of a previous page");
  }
  auto page = store_.ListSweeps(cursor, limit);
  if (!page.ok()) return SendStatus(req, res, page.status());
  json list = json::array();
  for (auto& s : page->sweeps) {
    json j = s.ToJson();
    j.erase("spec");
    list.push_back(std::move(j));
  }
  SendJson(res, 200, {{"sweeps", list}, {"next", page->next ? json(std::to_string(*page->next)) : json(nullptr)}});
}

void HttpApi::GetSweep(const httplib::Request& req, httplib::Response& res) {
  auto id = ParseId(req.matches[1]);
  if (!id) return SendProblem(req, res, 404, "no such sweep");
  auto s = store_.GetSweep(*id);
  if (!s.ok()) return SendStatus(req, res, s.status());
  SendJson(res, 200, s->ToJson());
}

void HttpApi::CancelSweep(const httplib::Request& req, httplib::Response& res) {
  if (!Authorized(req, res, config_.submit_token, "submitter")) return;
  auto id = ParseId(req.matches[1]);
  if (!id) return SendProblem(req, res, 404, "no such sweep");
  auto s = store_.CancelSweep(*id);
  if (!s.ok()) return SendStatus(req, res, s.status());
  spdlog::info("event=sweep_cancelled sweep={}", *id);
  SendJson(res, 200, s->ToJson());
}

void HttpApi::Results(const httplib::Request& req, httplib::Response& res) {
  auto id = ParseId(req.matches[1]);
  if (!id) return SendProblem(req, res, 404, "no such sweep");
  const std::string baseline = req.has_param("baseline") ? req.get_param_value("baseline") : "mppi";
  if (auto m = ParseMethod(baseline); !m.ok()) return SendProblem(req, res, 400, "baseline: " + m.status().message());
  auto rows = store_.SweepEpisodes(*id);
  if (!rows.ok()) return SendStatus(req, res, rows.status());
  json body = AggregateResults(*rows, baseline);
  body["sweep"] = *id;
  const std::string format = req.has_param("format") ? req.get_param_value("format") : "json";
  if (format == "text") return res.set_content(ResultsTable(body), "text/plain; charset=utf-8");
  if (format != "json") return SendProblem(req, res, 400, "format must be json or text");
  SendJson(res, 200, body);
}

namespace {

// {"sweep": id, <key>: [row.ToJson(), ...]} for GET /v1/sweeps/{id}/episodes and .../jobs.
template <typename Load>
void SendSweepRows(const httplib::Request& req, httplib::Response& res, const char* key, Load load) {
  auto id = ParseId(req.matches[1]);
  if (!id) return SendProblem(req, res, 404, "no such sweep");
  auto rows = load(*id);
  if (!rows.ok()) return SendStatus(req, res, rows.status());
  json list = json::array();
  for (const auto& r : *rows) list.push_back(r.ToJson());
  SendJson(res, 200, {{"sweep", *id}, {key, list}});
}

}  // namespace

void HttpApi::Episodes(const httplib::Request& req, httplib::Response& res) {
  SendSweepRows(req, res, "episodes", [this](int64_t id) { return store_.SweepEpisodes(id); });
}

void HttpApi::Jobs(const httplib::Request& req, httplib::Response& res) {
  SendSweepRows(req, res, "jobs", [this](int64_t id) { return store_.SweepJobs(id); });
}

void HttpApi::Dashboard(const httplib::Request& req, httplib::Response& res) {
  const std::string baseline = req.has_param("baseline") ? req.get_param_value("baseline") : "mppi";
  if (auto m = ParseMethod(baseline); !m.ok()) return SendProblem(req, res, 400, "baseline: " + m.status().message());
  json sweeps = json::array();
  std::optional<int64_t> cursor;
  do {
    auto page = store_.ListSweeps(cursor, 500);
    if (!page.ok()) return SendStatus(req, res, page.status());
    for (auto& s : page->sweeps) {
      auto rows = store_.SweepEpisodes(s.id);
      if (!rows.ok()) return SendStatus(req, res, rows.status());
      json j = s.ToJson();
      j["results"] = AggregateResults(*rows, baseline)["cells"];
      sweeps.push_back(std::move(j));
    }
    cursor = page->next;
  } while (cursor);
  auto counts = store_.JobCountsByState();
  if (!counts.ok()) return SendStatus(req, res, counts.status());
  const int64_t now = std::chrono::duration_cast<std::chrono::milliseconds>(
                          std::chrono::system_clock::now().time_since_epoch()).count();
  SendJson(res, 200, {{"generated_at_ms", now}, {"baseline", baseline}, {"jobs_by_state", *counts}, {"sweeps", sweeps}});
}

void HttpApi::Claim(const httplib::Request& req, httplib::Response& res) {
  const auto t0 = std::chrono::steady_clock::now();
  if (!Authorized(req, res, config_.worker_token, "worker")) return;
  json body = ParseBody(req, res, /*allow_empty=*/true);
  if (body.is_discarded()) return;
  std::string worker = req.remote_addr;
  if (body.contains("worker")) {
    if (!body["worker"].is_string() || body["worker"].get<std::string>().size() > 200)
      return SendProblem(req, res, 400, "\"worker\" must be a string of at most 200 characters naming the worker");
    worker = body["worker"].get<std::string>();
  }
  auto job = store_.Claim(worker);
  metrics_.ObserveClaim(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  if (!job.ok()) return SendStatus(req, res, job.status());
  if (!*job) {
    res.status = 204;
    return;
  }
  spdlog::info("event=claim job={} sweep={} attempt={} worker=\"{}\"", (*job)->id, (*job)->sweep_id, (*job)->attempt, worker);
  SendJson(res, 200, (*job)->ToJson(store_.options().lease_ms));
}

std::optional<HttpApi::LeasedCall> HttpApi::ParseLeasedCall(const httplib::Request& req, httplib::Response& res) {
  if (!Authorized(req, res, config_.worker_token, "worker")) return std::nullopt;
  auto id = ParseId(req.matches[1]);
  if (!id) {
    SendProblem(req, res, 404, "no such job");
    return std::nullopt;
  }
  json body = ParseBody(req, res);
  if (body.is_discarded()) return std::nullopt;
  auto token = LeaseToken(body, req, res);
  if (!token) return std::nullopt;
  return LeasedCall{*id, std::move(body), std::move(*token)};
}

void HttpApi::Heartbeat(const httplib::Request& req, httplib::Response& res) {
  auto call = ParseLeasedCall(req, res);
  if (!call) return;
  const int64_t id = call->id;
  auto expires = store_.Heartbeat(id, call->token);
  if (!expires.ok()) return SendStatus(req, res, expires.status());
  SendJson(res, 200, {{"id", id}, {"lease_expires_ms", *expires}, {"lease_seconds", store_.options().lease_ms / 1000.0}});
}

void HttpApi::Complete(const httplib::Request& req, httplib::Response& res) {
  auto call = ParseLeasedCall(req, res);
  if (!call) return;
  const int64_t id = call->id;
  const json& body = call->body;
  if (!body.contains("records")) return SendProblem(req, res, 400, "missing \"records\": one EpisodeRecord per episode");
  const json run = body.contains("run") ? body["run"] : json::object();
  auto stored = store_.Complete(id, call->token, body["records"], run);
  if (!stored.ok()) {
    spdlog::warn("event=complete_refused job={} reason=\"{}\"", id, stored.status().message());
    return SendStatus(req, res, stored.status());
  }
  metrics_.AddEpisodes(*stored);
  spdlog::info("event=complete job={} episodes={}", id, *stored);
  SendJson(res, 200, {{"id", id}, {"state", "succeeded"}, {"episodes", *stored}});
}

void HttpApi::Fail(const httplib::Request& req, httplib::Response& res) {
  auto call = ParseLeasedCall(req, res);
  if (!call) return;
  const int64_t id = call->id;
  const json& body = call->body;
  if (!body.contains("error") || !body["error"].is_string())
    return SendProblem(req, res, 400, "missing \"error\" (a string saying what went wrong)");
  std::string error = body["error"].get<std::string>();
  if (error.size() > 8000) error.resize(8000);
  auto state = store_.Fail(id, call->token, error);
  if (!state.ok()) return SendStatus(req, res, state.status());
  spdlog::warn("event=job_failed job={} state={} error=\"{}\"", id, *state, error);
  SendJson(res, 200, {{"id", id}, {"state", *state}});
}

void HttpApi::Release(const httplib::Request& req, httplib::Response& res) {
  auto call = ParseLeasedCall(req, res);
  if (!call) return;
  const int64_t id = call->id;
  if (Status st = store_.Release(id, call->token); !st.ok()) return SendStatus(req, res, st);
  spdlog::info("event=release job={}", id);
  SendJson(res, 200, {{"id", id}, {"state", "queued"}});
}

}  // namespace prism::server
