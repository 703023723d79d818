#include "server/problem.h"

namespace prism::server {
namespace {

const char* Title(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 401: return "Unauthorized";
    case 403: return "Forbidden";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 409: return "Conflict";
    case 413: return "Content Too Large";
    case 415: return "Unsupported Media Type";
    case 422: return "Unprocessable Content";
    case 503: return "Service Unavailable";
    default: return status >= 500 ? "Internal Server Error" : "Error";
  }
}

const char* Slug(int status) {
  switch (status) {
    case 400: return "bad-request";
    case 401: return "unauthorized";
    case 404: return "not-found";
    case 409: return "conflict";
    case 413: return "body-too-large";
    case 422: return "invalid";
    case 503: return "unavailable";
    default: return status >= 500 ? "internal" : "error";
  }
}

}  // namespace

void SendProblem(const httplib::Request& req, httplib::Response& res, int status, const std::string& detail,
                 const nlohmann::json& extra) {
  nlohmann::json body = {{"type", std::string("urn:prism:problem:") + Slug(status)},
                         {"title", Title(status)},
                         {"status", status},
                         {"detail", detail},
                         {"instance", req.path}};
  for (const auto& [k, v] : extra.items()) body[k] = v;
  res.status = status;
  res.set_content(body.dump(), "application/problem+json");
}

int HttpStatusFor(const Status& s) {
  switch (s.code()) {
    case StatusCode::kOk: return 200;
    case StatusCode::kInvalidArgument: return 422;
    case StatusCode::kNotFound: return 404;
    case StatusCode::kFailedPrecondition: return 409;
    case StatusCode::kUnavailable: return 503;
    default: return 500;
  }
}

void SendStatus(const httplib::Request& req, httplib::Response& res, const Status& status) {
  SendProblem(req, res, HttpStatusFor(status), status.message());
}

void SendJson(httplib::Response& res, int status, const nlohmann::json& body) {
  res.status = status;
  res.set_content(body.dump(), "application/json");
}

}  // namespace prism::server
