#include "experiments/local_cluster.h"

#include <algorithm>
#include <chrono>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "experiments/sweep_client.h"
#include "server/server.h"
#include "worker/worker.h"

namespace prism::experiments {

LocalClusterOptions MakeLocalClusterOptions(const std::string& db_path, int workers, const std::string& models_dir,
                                            const std::string& data_dir, int eval_episodes) {
  LocalClusterOptions o;
  o.db_path = db_path;
  o.workers = workers > 0 ? workers : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  o.assets.models_dir = models_dir;
  o.assets.data_dir = data_dir;
  o.assets.eval_episodes = eval_episodes;
  return o;
}

StatusOr<std::unique_ptr<LocalCluster>> LocalCluster::Start(const LocalClusterOptions& o) {
  if (o.workers < 1) return InvalidArgument("--workers must be >= 1");
  const auto parent = std::filesystem::path(o.db_path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    std::filesystem::create_directories(parent, ec);
    if (ec) return FailedPrecondition("cannot create '" + parent.string() + "': " + ec.message());
  }
  std::unique_ptr<LocalCluster> c(new LocalCluster());
  server::ServerConfig sc;
  sc.host = "127.0.0.1";
  sc.port = 0;
  sc.db_path = o.db_path;
  sc.http_threads = 4;
  sc.api.limits.default_batch = o.batch;
  PRISM_ASSIGN_OR_RETURN(c->server_, server::Server::Create(sc));
  server::Server* srv = c->server_.get();
  c->server_thread_ = std::thread([srv] {
    Status s = srv->Run();
    if (!s.ok()) spdlog::error("event=embedded_server_error error=\"{}\"", s.message());
  });
  for (int i = 0; i < 500 && srv->port() < 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  if (srv->port() < 0) return Status(StatusCode::kUnavailable, "the embedded server did not bind a loopback port");
  c->port_ = srv->port();
  for (int i = 0; i < o.workers; ++i) {
    worker::WorkerOptions wo;
    wo.server_url = c->url();
    wo.name = "embedded-" + std::to_string(i);
    wo.threads = 1;
    wo.poll_ms = 200;
    wo.assets = o.assets;
    c->workers_.push_back(std::make_unique<worker::Worker>(wo));
  }
  for (auto& w : c->workers_) c->worker_threads_.emplace_back([p = w.get()] { p->Run(); });
  return c;
}

LocalCluster::~LocalCluster() {
  for (auto& w : workers_) w->RequestStop();
  for (auto& t : worker_threads_) t.join();
  if (server_) server_->Stop();
  if (server_thread_.joinable()) server_thread_.join();
}

StatusOr<SweepTarget> OpenSweepTarget(const std::string& server_url, const std::string& token,
                                      const LocalClusterOptions& local) {
  SweepTarget t;
  std::string url = server_url;
  if (url.empty()) {
    PRISM_ASSIGN_OR_RETURN(t.cluster, LocalCluster::Start(local));
    url = t.cluster->url();
  }
  PRISM_ASSIGN_OR_RETURN(t.client, SweepClient::Create(url, token));
  return t;
}

}  // namespace prism::experiments
