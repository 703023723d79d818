// An embedded evaluation cluster: prism-server's Server on a loopback port (any free one) with a
// SQLite file, and N in-process workers (one episode thread each) pulling from it. What
// `prism reproduce` and `prism nightly` start when no --server is given.
//
// The database file persists: submitting the same sweeps again (same spec, same name) answers
// the stored sweeps, so an interrupted run resumes where it stopped and finished work is reused.
// Callers put what must invalidate that (model digest, git commit) into the sweep names.
#pragma once

#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "common/util/status.h"
#include "experiments/sweep_client.h"
#include "worker/eval_assets.h"

namespace prism::server {
class Server;
}
namespace prism::worker {
class Worker;
}

namespace prism::experiments {

struct LocalClusterOptions {
  std::string db_path = "var/reproduce.db";
  int workers = 2;
  int batch = 25;  // episodes per job
  worker::AssetOptions assets;
};

// The options both commands build from their flags; workers <= 0 means one per core.
LocalClusterOptions MakeLocalClusterOptions(const std::string& db_path, int workers, const std::string& models_dir,
                                            const std::string& data_dir, int eval_episodes);

class LocalCluster {
 public:
  static StatusOr<std::unique_ptr<LocalCluster>> Start(const LocalClusterOptions& options);
  ~LocalCluster();  // stops the workers (finishing the episodes they are running), then the server
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }

 private:
  LocalCluster() = default;
  std::unique_ptr<server::Server> server_;
  std::thread server_thread_;
  std::vector<std::unique_ptr<worker::Worker>> workers_;
  std::vector<std::thread> worker_threads_;
  int port_ = -1;
};

// Where `prism reproduce` / `prism nightly` send sweeps: a running server (`server_url` set; the
// token is the submitter token), or a LocalCluster started here. Keep it alive while using client.
struct SweepTarget {
  std::unique_ptr<LocalCluster> cluster;  // null for a remote server
  std::unique_ptr<SweepClient> client;
};
StatusOr<SweepTarget> OpenSweepTarget(const std::string& server_url, const std::string& token,
                                      const LocalClusterOptions& local);

}  // namespace prism::experiments
