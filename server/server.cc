#include "server/server.h"

#include <chrono>
#include <filesystem>
#include <fstream>

#include <spdlog/spdlog.h>

#include "server/auth.h"

namespace prism::server {

Status ParseListen(const std::string& listen, std::string* host, int* port) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos) return InvalidArgument("--listen '" + listen + "' must be HOST:PORT, e.g. 127.0.0.1:8080");
  std::string h = listen.substr(0, colon);
  if (h.size() >= 2 && h.front() == '[' && h.back() == ']') h = h.substr(1, h.size() - 2);
  if (h.empty()) h = "127.0.0.1";
  int p = -1;
  try {
    size_t used = 0;
    p = std::stoi(listen.substr(colon + 1), &used);
    if (used != listen.size() - colon - 1) p = -1;
  } catch (...) {
    p = -1;
  }
  if (p < 0 || p > 65535) return InvalidArgument("--listen '" + listen + "': the port must be 0 to 65535");
  *host = h;
  *port = p;
  return Status::Ok();
}

StatusOr<std::unique_ptr<Server>> Server::Create(ServerConfig config) {
  if (!IsLoopbackHost(config.host) && (config.api.submit_token.empty() || config.api.worker_token.empty()))
    return FailedPrecondition("refusing to listen on non-loopback address '" + config.host +
                              "' without both tokens: set PRISM_SUBMIT_TOKEN and PRISM_WORKER_TOKEN (or "
                              "--submit-token-file / --worker-token-file), or listen on 127.0.0.1");
  if (config.store.lease_ms < 100) return InvalidArgument("--lease-seconds must be at least 0.1");
  std::unique_ptr<Server> s(new Server(std::move(config)));
  PRISM_ASSIGN_OR_RETURN(s->store_, JobStore::Open(s->config_.db_path, s->config_.store));
  s->api_ = std::make_unique<HttpApi>(*s->store_, s->metrics_, s->config_.api);
  const int threads = std::max(2, s->config_.http_threads);
  s->http_.new_task_queue = [threads] { return new httplib::ThreadPool(threads); };
  s->http_.set_keep_alive_max_count(1000);
  s->http_.set_keep_alive_timeout(2);
  s->http_.set_tcp_nodelay(true);  // small JSON responses: don't wait for Nagle + delayed ACK
  s->api_->Register(s->http_);
  return s;
}

Server::~Server() {
  stopping_ = true;
  listen_done_ = true;
  if (reaper_.joinable()) reaper_.join();
}

Status Server::Run() {
  int port = config_.port;
  if (port == 0) {
    port = http_.bind_to_any_port(config_.host);
    if (port < 0) return Status(StatusCode::kUnavailable, "cannot bind " + config_.host + " to any port");
  } else if (!http_.bind_to_port(config_.host, port)) {
    return Status(StatusCode::kUnavailable, "cannot bind " + config_.host + ":" + std::to_string(port) +
                                                " (in use, or not an address of this machine?)");
  }
  bound_port_ = port;
  if (!config_.port_file.empty()) {
    const std::string tmp = config_.port_file + ".tmp";
    {
      std::ofstream out(tmp);
      out << port << "\n";
      if (!out) return FailedPrecondition("cannot write port file '" + tmp + "'");
    }
    std::filesystem::rename(tmp, config_.port_file);
  }
  const bool open = config_.api.submit_token.empty() || config_.api.worker_token.empty();
  if (config_.api.read_token.empty() && !IsLoopbackHost(config_.host))
    spdlog::warn("event=reads_open address={} detail=\"every GET (sweeps, results, episodes, dashboard, metrics) is open to "
                 "anyone who can reach this address: set PRISM_READ_TOKEN or --read-token-file to guard them\"",
                 config_.host);
  spdlog::info("event=listening address=http://{}:{} db={} lease_s={} auth={} reads={}", config_.host, port, config_.db_path,
               config_.store.lease_ms / 1000.0, open ? "partly-open(loopback)" : "tokens", config_.api.read_token.empty() ? "open" : "token");
  // This thread reaps expired leases and is the only caller of http_.stop(): it sends the stop
  // once the server runs, so a Stop() that lands between bind and listen is never lost.
  reaper_ = std::thread([this] {
    int since_reap_ms = 0;
    bool stop_sent = false;
    while (!listen_done_) {
      if (stopping_ && !stop_sent && http_.is_running()) {
        http_.stop();
        stop_sent = true;
      }
      if (!stopping_ && since_reap_ms >= config_.reap_interval_ms) {
        since_reap_ms = 0;
        auto n = store_->ReapExpired();
        if (!n.ok()) spdlog::error("event=reap_error error=\"{}\"", n.status().message());
        else if (*n > 0) spdlog::warn("event=lease_expired jobs={}", *n);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
      since_reap_ms += 10;
    }
  });
  // Returns after the stop, once in-flight requests have finished.
  if (!stopping_) http_.listen_after_bind();
  listen_done_ = true;
  if (reaper_.joinable()) reaper_.join();
  spdlog::info("event=stopped");
  return Status::Ok();
}

void Server::Stop() { stopping_ = true; }

}  // namespace prism::server
