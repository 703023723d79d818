// The worker loop: claim a job, heartbeat while running it, report the records.
//
//   * Nothing here is local state: a worker can die at any point and its job is
//     re-leased by the server after the lease expires.
//   * Heartbeats run on their own thread every third of the lease. A 409 means
//     the lease is gone (expired and re-leased, or the sweep was cancelled): the
//     job is abandoned before its next episode starts and its result is never sent.
//   * Network errors never lose a result: claim retries with back-off, and
//     complete is retried until the server answers (or the lease is lost).
//   * RequestStop() (SIGTERM): the episodes already running finish, no further one
//     starts, the lease is released (the job goes straight back to the queue), the loop exits.
#pragma once

#include <atomic>
#include <condition_variable>
#include <mutex>
#include <string>

#include "worker/eval_assets.h"
#include "worker/server_client.h"

namespace prism::worker {

struct WorkerOptions {
  std::string server_url = "http://127.0.0.1:8080";
  std::string token;
  std::string name;  // reported to the server; default host:pid
  int threads = 1;
  bool once = false;            // run at most one job, then exit
  bool exit_when_idle = false;  // exit when the queue is empty
  int poll_ms = 2000;           // wait between claims when the queue is empty
  int test_delay_ms = 0;        // testing: wait this long after each claim (heartbeats continue)
  AssetOptions assets;
};

class Worker {
 public:
  explicit Worker(WorkerOptions options);
  // Returns 0 when done (stopped, --once or idle), 2 on a configuration error.
  int Run();
  void RequestStop();

 private:
  // Sleeps up to `ms`; true when a stop was requested.
  bool WaitOrStop(int ms);
  void RunLease(ServerClient& client, const Lease& lease);
  bool Stopping() const { return stop_.load(); }

  WorkerOptions options_;
  EvalAssets assets_;
  std::atomic<bool> stop_{false};
  std::mutex mu_;
  std::condition_variable cv_;
};

}  // namespace prism::worker
