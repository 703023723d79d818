#include "worker/server_client.h"

#include <httplib.h>

#include "common/contract/field_reader.h"

namespace prism::worker {

using nlohmann::json;

StatusOr<std::unique_ptr<ServerClient>> ServerClient::Create(const std::string& url, const std::string& token) {
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0)
    return InvalidArgument("--server '" + url + "' must be a URL like http://127.0.0.1:8080");
  std::unique_ptr<ServerClient> c(new ServerClient());
  c->http_ = std::make_unique<httplib::Client>(url);
  if (!c->http_->is_valid()) return InvalidArgument("--server '" + url + "' is not a usable URL");
  if (!token.empty()) c->http_->set_bearer_token_auth(token);
  c->http_->set_connection_timeout(5, 0);
  c->http_->set_read_timeout(60, 0);
  c->http_->set_write_timeout(60, 0);
  c->http_->set_tcp_nodelay(true);
  return c;
}

ServerClient::~ServerClient() = default;

StatusOr<json> ServerClient::Post(const std::string& path, const json& body, int* http_status) {
  auto res = http_->Post(path.c_str(), body.dump(), "application/json");
  if (!res) return Status(StatusCode::kUnavailable, "POST " + path + ": " + httplib::to_string(res.error()));
  *http_status = res->status;
  json j = res->body.empty() ? json::object() : json::parse(res->body, nullptr, false);
  if (res->status >= 200 && res->status < 300) return j;
  const std::string detail = (!j.is_discarded() && j.contains("detail") && j["detail"].is_string())
                                 ? j["detail"].get<std::string>()
                                 : res->body;
  const std::string msg = "POST " + path + ": HTTP " + std::to_string(res->status) + ": " + detail;
  if (res->status == 409) return FailedPrecondition(msg);
  if (res->status >= 500) return Status(StatusCode::kUnavailable, msg);
  return InvalidArgument(msg);
}

StatusOr<std::optional<Lease>> ServerClient::Claim(const std::string& worker_name) {
  int status = 0;
  PRISM_ASSIGN_OR_RETURN(json j, Post("/v1/jobs/claim", {{"worker", worker_name}}, &status));
  if (status == 204) return std::optional<Lease>();
  if (j.is_discarded()) return Internal("claim: the server's response is not JSON");
  contract::FieldReader r(j, "claim response");
  Lease l;
  l.job_id = r.Int("id", 1, INT64_MAX);
  l.sweep_id = r.OptionalInt("sweep_id", 0, INT64_MAX).value_or(0);
  l.attempt = static_cast<int>(r.OptionalInt("attempt", 1, 1000000).value_or(1));
  l.token = r.String("lease_token", 256);
  l.lease_seconds = r.OptionalNumber("lease_seconds", 0.001, 1e9).value_or(60.0);
  if (const json* spec = r.Member("spec")) l.spec = *spec;
  else r.Fail(Internal("claim response lacks \"spec\""));
  if (!r.status().ok()) return Internal("claim: malformed response from the server: " + r.status().message());
  return std::optional<Lease>(std::move(l));
}

Status ServerClient::Heartbeat(const Lease& l) {
  int status = 0;
  return Post("/v1/jobs/" + std::to_string(l.job_id) + "/heartbeat", {{"lease_token", l.token}}, &status).status();
}

Status ServerClient::Complete(const Lease& l, const json& records, const json& run) {
  int status = 0;
  return Post("/v1/jobs/" + std::to_string(l.job_id) + "/complete",
              {{"lease_token", l.token}, {"records", records}, {"run", run}}, &status)
      .status();
}

Status ServerClient::Fail(const Lease& l, const std::string& error) {
  int status = 0;
  return Post("/v1/jobs/" + std::to_string(l.job_id) + "/fail", {{"lease_token", l.token}, {"error", error}}, &status)
      .status();
}

Status ServerClient::Release(const Lease& l) {
  int status = 0;
  return Post("/v1/jobs/" + std::to_string(l.job_id) + "/release", {{"lease_token", l.token}}, &status).status();
}

}  // namespace prism::worker
