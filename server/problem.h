// RFC 9457 problem details (application/problem+json) and the mapping from
// Status codes to HTTP statuses used by every endpoint.
#pragma once

#include <string>

#include <httplib.h>
#include <nlohmann/json.hpp>

#include "common/util/status.h"

namespace prism::server {

// Writes {"type", "title", "status", "detail", "instance", ...extra} with the given status.
void SendProblem(const httplib::Request& req, httplib::Response& res, int status, const std::string& detail,
                 const nlohmann::json& extra = nlohmann::json::object());

// InvalidArgument -> 422, NotFound -> 404, FailedPrecondition -> 409, Unavailable -> 503, else 500.
int HttpStatusFor(const Status& status);
void SendStatus(const httplib::Request& req, httplib::Response& res, const Status& status);

void SendJson(httplib::Response& res, int status, const nlohmann::json& body);

}  // namespace prism::server
