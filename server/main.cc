// prism-server: the evaluation service's HTTP API and job store (docs/server.md).
#include <cstdlib>
#include <iostream>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/util/stop_signal.h"
#include "server/auth.h"
#include "server/server.h"

namespace {

std::string Env(const char* name) {
  const char* v = std::getenv(name);
  return v ? v : "";
}

}  // namespace

int main(int argc, char** argv) {
  using namespace prism::server;
  using prism::Status;
  CLI::App app{"prism-server: accepts sweeps, queues their jobs in SQLite, leases them to prism-worker, serves results"};
  std::string listen = "127.0.0.1:8080", submit_file, worker_file, read_file, log_level = "info";
  double lease_s = 60, backoff_s = 5, backoff_max_s = 300;
  ServerConfig cfg;
  int max_body_kib = 1024;
  app.add_option("--listen", listen, "HOST:PORT to bind (port 0: any free port)")->envname("PRISM_LISTEN")->capture_default_str();
  app.add_option("--db", cfg.db_path, "SQLite database file (created with its directory)")->envname("PRISM_DB")->capture_default_str();
  app.add_option("--submit-token-file", submit_file, "file holding the submitter token (default: $PRISM_SUBMIT_TOKEN)");
  app.add_option("--worker-token-file", worker_file, "file holding the worker token (default: $PRISM_WORKER_TOKEN)");
  app.add_option("--read-token-file", read_file,
                 "file holding the reader token that every GET but /healthz then needs (default: $PRISM_READ_TOKEN; "
                 "none: reads are open)");
  app.add_option("--lease-seconds", lease_s, "job lease; workers heartbeat every third of it")->check(CLI::Range(0.1, 86400.0))->capture_default_str();
  app.add_option("--backoff-seconds", backoff_s, "retry back-off base: attempt n waits base * 2^(n-1)")->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  app.add_option("--backoff-max-seconds", backoff_max_s, "cap of the retry back-off")->check(CLI::Range(0.0, 86400.0))->capture_default_str();
  app.add_option("--max-attempts", cfg.api.limits.default_max_attempts, "claims per job before it is dead (a sweep may override)")->check(CLI::Range(1, 100))->capture_default_str();
  app.add_option("--batch", cfg.api.limits.default_batch, "episodes per job when a sweep has no \"batch\"")->check(CLI::Range(1, 100000))->capture_default_str();
  app.add_option("--max-jobs", cfg.api.limits.max_jobs, "largest grid a sweep may expand to, in jobs")->check(CLI::Range(1, 10000000))->capture_default_str();
  app.add_option("--max-body-kib", max_body_kib, "request body limit in KiB")->check(CLI::Range(1, 1 << 20))->capture_default_str();
  app.add_option("--http-threads", cfg.http_threads, "HTTP worker threads")->check(CLI::Range(2, 1024))->capture_default_str();
  app.add_option("--port-file", cfg.port_file, "write the bound port to this file once listening");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e%z level=%l prog=prism-server %v");
  spdlog::set_level(spdlog::level::from_str(log_level));
  if (Status st = ParseListen(listen, &cfg.host, &cfg.port); !st.ok()) {
    std::cerr << "prism-server: " << st.message() << "\n";
    return 2;
  }
  std::string err;
  cfg.api.submit_token = submit_file.empty() ? Env("PRISM_SUBMIT_TOKEN") : ReadTokenFile(submit_file, &err);
  if (!err.empty()) { std::cerr << "prism-server: " << err << "\n"; return 2; }
  cfg.api.worker_token = worker_file.empty() ? Env("PRISM_WORKER_TOKEN") : ReadTokenFile(worker_file, &err);
  if (!err.empty()) { std::cerr << "prism-server: " << err << "\n"; return 2; }
  cfg.api.read_token = read_file.empty() ? Env("PRISM_READ_TOKEN") : ReadTokenFile(read_file, &err);
  if (!err.empty()) { std::cerr << "prism-server: " << err << "\n"; return 2; }
  cfg.api.max_body_bytes = static_cast<size_t>(max_body_kib) * 1024;
  cfg.store.lease_ms = static_cast<int64_t>(lease_s * 1000);
  cfg.store.backoff_base_ms = static_cast<int64_t>(backoff_s * 1000);
  cfg.store.backoff_max_ms = static_cast<int64_t>(backoff_max_s * 1000);
  cfg.reap_interval_ms = static_cast<int>(std::clamp(lease_s * 250.0, 50.0, 1000.0));

  auto server = Server::Create(cfg);
  if (!server.ok()) {
    spdlog::critical("event=start_failed error=\"{}\"", server.status().message());
    std::cerr << "prism-server: " << server.status().message() << "\n";
    return 1;
  }
  // SIGTERM/SIGINT: stop accepting, finish in-flight requests, return from Run().
  auto watcher = prism::StopSignalWatcher::Start([&](int sig) {
    spdlog::info("event=signal signal={} action=stop_accepting_and_drain", sig);
    (*server)->Stop();
  });
  if (!watcher.ok()) {
    std::cerr << "prism-server: " << watcher.status().message() << "\n";
    return 1;
  }
  Status st = (*server)->Run();
  watcher->reset();
  if (!st.ok()) {
    spdlog::critical("event=serve_failed error=\"{}\"", st.message());
    std::cerr << "prism-server: " << st.message() << "\n";
    return 1;
  }
  return 0;
}
