#include "experiments/sweep_client.h"

#include <httplib.h>

namespace prism::experiments {

using nlohmann::json;

StatusOr<std::unique_ptr<SweepClient>> SweepClient::Create(const std::string& url, const std::string& token) {
  if (url.rfind("http://", 0) != 0 && url.rfind("https://", 0) != 0)
    return InvalidArgument("--server '" + url + "' must be a URL like http://127.0.0.1:8080");
  std::unique_ptr<SweepClient> c(new SweepClient());
  c->http_ = std::make_unique<httplib::Client>(url);
  if (!c->http_->is_valid()) return InvalidArgument("--server '" + url + "' is not a usable URL");
  c->http_->set_connection_timeout(5);
  c->http_->set_read_timeout(120);
  c->url_ = url;
  c->token_ = token;
  return c;
}

SweepClient::~SweepClient() = default;

StatusOr<json> SweepClient::Request(const std::string& method, const std::string& path, const json* body) {
  httplib::Headers headers;
  if (!token_.empty()) headers.emplace("Authorization", "Bearer " + token_);
  httplib::Result r = method == "POST" ? http_->Post(path, headers, body->dump(), "application/json")
                                       : http_->Get(path, headers);
  const std::string what = method + " " + url_ + path;
  if (!r) return Status(StatusCode::kUnavailable, what + ": " + httplib::to_string(r.error()) + " (is the server running?)");
  json j = json::parse(r->body, nullptr, false);
  if (r->status >= 400) {
    std::string msg = what + ": HTTP " + std::to_string(r->status);
    if (!j.is_discarded() && j.is_object()) {
      msg += ": " + j.value("title", std::string()) + (j.contains("detail") ? ": " + j["detail"].get<std::string>() : "");
      if (j.contains("errors") && j["errors"].is_array())
        for (const auto& e : j["errors"]) msg += "\n  " + e.value("pointer", std::string()) + ": " + e.value("detail", std::string());
    }
    if (r->status == 401 || r->status == 403) msg += " (pass the submitter token with --token-file or PRISM_SUBMIT_TOKEN)";
    return Status(r->status >= 500 ? StatusCode::kUnavailable : StatusCode::kInvalidArgument, msg);
  }
  if (j.is_discarded()) return Status(StatusCode::kDataLoss, what + ": the answer is not JSON");
  return j;
}

StatusOr<json> SweepClient::Submit(const json& spec) { return Request("POST", "/v1/sweeps", &spec); }

StatusOr<json> SweepClient::Summary(int64_t id) { return Request("GET", "/v1/sweeps/" + std::to_string(id), nullptr); }

StatusOr<json> SweepClient::Episodes(int64_t id) {
  PRISM_ASSIGN_OR_RETURN(json j, Request("GET", "/v1/sweeps/" + std::to_string(id) + "/episodes", nullptr));
  if (!j.contains("episodes") || !j["episodes"].is_array()) return Status(StatusCode::kDataLoss, "episodes answer without 'episodes'");
  return j["episodes"];
}

StatusOr<json> SweepClient::Jobs(int64_t id) {
  PRISM_ASSIGN_OR_RETURN(json j, Request("GET", "/v1/sweeps/" + std::to_string(id) + "/jobs", nullptr));
  if (!j.contains("jobs") || !j["jobs"].is_array()) return Status(StatusCode::kDataLoss, "jobs answer without 'jobs'");
  return j["jobs"];
}

}  // namespace prism::experiments
