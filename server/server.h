// prism-server's lifecycle: configuration checks, opening the store (with
// migrations), binding, serving, a lease reaper, and graceful stop.
//
// Safety rules enforced by Create(): binding to a non-loopback address needs
// both tokens (submitter and worker); the database is opened by this process
// only.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <thread>

#include <httplib.h>

#include "server/http_api.h"
#include "server/job_store.h"
#include "server/metrics.h"

namespace prism::server {

struct ServerConfig {
  std::string host = "127.0.0.1";
  int port = 8080;  // 0: any free port (see port_file)
  std::string db_path = "var/prism.db";
  std::string port_file;  // when set, the bound port is written here once listening
  int http_threads = 16;
  int reap_interval_ms = 1000;
  ApiConfig api;
  StoreOptions store;
};

// "HOST:PORT" (or ":PORT", or "[v6]:PORT") into host and port.
Status ParseListen(const std::string& listen, std::string* host, int* port);

class Server {
 public:
  static StatusOr<std::unique_ptr<Server>> Create(ServerConfig config);
  ~Server();
  // Binds and serves until Stop(); returns once in-flight requests finished.
  Status Run();
  // Asks Run() to stop accepting, finish in-flight requests and return.
  // Safe from any thread (e.g. a signal-waiting thread), before or during Run().
  void Stop();
  // The port Run() bound (useful with port 0); -1 until it has bound.
  int port() const { return bound_port_.load(); }

 private:
  explicit Server(ServerConfig config) : config_(std::move(config)) {}
  ServerConfig config_;
  std::unique_ptr<JobStore> store_;
  Metrics metrics_;
  std::unique_ptr<HttpApi> api_;
  httplib::Server http_;
  std::atomic<bool> stopping_{false};
  std::atomic<bool> listen_done_{false};
  std::atomic<int> bound_port_{-1};
  std::thread reaper_;
};

}  // namespace prism::server
