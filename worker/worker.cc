#include "worker/worker.h"

#include <unistd.h>

#include <chrono>
#include <thread>

#include <spdlog/spdlog.h>

#include "common/contract/job_spec.h"
#include "worker/job_runner.h"

namespace prism::worker {

Worker::Worker(WorkerOptions options) : options_(std::move(options)), assets_(options_.assets) {
  if (options_.name.empty()) {
    char host[256] = {};
    gethostname(host, sizeof host - 1);
    options_.name = std::string(host) + ":" + std::to_string(getpid());
  }
}

void Worker::RequestStop() {
  {
    std::lock_guard lock(mu_);
    stop_ = true;
  }
  cv_.notify_all();
}

bool Worker::WaitOrStop(int ms) {
  std::unique_lock lock(mu_);
  return cv_.wait_for(lock, std::chrono::milliseconds(ms), [this] { return stop_.load(); });
}

int Worker::Run() {
  auto client = ServerClient::Create(options_.server_url, options_.token);
  if (!client.ok()) {
    spdlog::critical("event=config_error error=\"{}\"", client.status().message());
    return 2;
  }
  spdlog::info("event=worker_start name={} server={} threads={}", options_.name, options_.server_url, options_.threads);
  int backoff_ms = 250;
  while (!Stopping()) {
    auto claim = (*client)->Claim(options_.name);
    if (!claim.ok()) {
      if (claim.status().code() == StatusCode::kInvalidArgument) {
        spdlog::critical("event=claim_refused error=\"{}\"", claim.status().message());
        return 2;
      }
      spdlog::warn("event=server_unreachable error=\"{}\" retry_ms={}", claim.status().message(), backoff_ms);
      if (WaitOrStop(backoff_ms)) break;
      backoff_ms = std::min(backoff_ms * 2, 10000);
      continue;
    }
    backoff_ms = 250;
    if (!*claim) {
      if (options_.once || options_.exit_when_idle) {
        spdlog::info("event=idle_exit");
        break;
      }
      if (WaitOrStop(options_.poll_ms)) break;
      continue;
    }
    RunLease(**client, **claim);
    if (options_.once) break;
  }
  spdlog::info("event=worker_exit name={}", options_.name);
  return 0;
}

void Worker::RunLease(ServerClient& client, const Lease& lease) {
  if (auto spec = contract::JobSpec::FromJson(lease.spec); spec.ok())
    spdlog::info("event=job_start job={} sweep={} attempt={} task={} method={} seed={} first={} episodes={}", lease.job_id,
                 lease.sweep_id, lease.attempt, spec->task, MethodName(spec->method), spec->seed, spec->first_episode,
                 spec->episodes);
  else
    spdlog::warn("event=job_start job={} sweep={} attempt={} payload_error=\"{}\"", lease.job_id, lease.sweep_id, lease.attempt,
                 spec.status().message());
  std::atomic<bool> lease_lost{false}, done{false};
  std::mutex hb_mu;
  std::condition_variable hb_cv;
  const int interval_ms = std::max(50, static_cast<int>(lease.lease_seconds * 1000 / 3));
  std::thread heartbeat([&] {
    auto hb_client = ServerClient::Create(options_.server_url, options_.token);
    if (!hb_client.ok()) return;
    std::unique_lock lock(hb_mu);
    while (!hb_cv.wait_for(lock, std::chrono::milliseconds(interval_ms), [&] { return done.load(); })) {
      lock.unlock();
      Status st = (*hb_client)->Heartbeat(lease);
      lock.lock();
      if (st.code() == StatusCode::kFailedPrecondition || st.code() == StatusCode::kNotFound) {
        spdlog::warn("event=lease_lost job={} reason=\"{}\"", lease.job_id, st.message());
        lease_lost = true;
        return;
      }
      if (!st.ok()) spdlog::warn("event=heartbeat_error job={} error=\"{}\"", lease.job_id, st.message());
    }
  });
  auto stop_heartbeat = [&] {
    {
      std::lock_guard lock(hb_mu);
      done = true;
    }
    hb_cv.notify_all();
    heartbeat.join();
  };

  if (options_.test_delay_ms > 0) {
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(options_.test_delay_ms);
    while (!Stopping() && !lease_lost && std::chrono::steady_clock::now() < until) WaitOrStop(20);
  }
  // No exception may end the worker: whatever a job throws fails that job, and the loop goes on.
  StatusOr<JobOutput> out = Internal("job not run");
  try {
    out = RunJob(lease.spec, assets_, options_.threads, [&] { return Stopping() || lease_lost.load(); });
  } catch (const std::exception& e) {
    out = Internal(std::string("job threw: ") + e.what());
  }
  stop_heartbeat();

  if (lease_lost) {
    spdlog::warn("event=job_abandoned job={} reason=lease_lost", lease.job_id);
    return;
  }
  if (!out.ok() && Stopping()) {
    Status st = client.Release(lease);
    spdlog::info("event=job_released job={} ok={} detail=\"{}\"", lease.job_id, st.ok(), st.message());
    return;
  }
  if (!out.ok()) {
    spdlog::error("event=job_error job={} error=\"{}\"", lease.job_id, out.status().ToString());
    Status st = client.Fail(lease, out.status().ToString());
    if (!st.ok()) spdlog::warn("event=fail_report_error job={} error=\"{}\"", lease.job_id, st.message());
    return;
  }
  // Report; retry while the server is unreachable (it may be restarting).
  out->run["worker"] = options_.name;
  int backoff_ms = 200;
  const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(300);
  for (;;) {
    Status st = client.Complete(lease, out->records, out->run);
    if (st.ok()) {
      spdlog::info("event=job_done job={} episodes={} seconds={:.2f}", lease.job_id, out->records.size(),
                   out->run.value("seconds", 0.0));
      return;
    }
    if (st.code() != StatusCode::kUnavailable || std::chrono::steady_clock::now() > give_up) {
      spdlog::error("event=complete_refused job={} error=\"{}\"", lease.job_id, st.message());
      if (st.code() == StatusCode::kInvalidArgument) (void)client.Fail(lease, "server refused the records: " + st.message());
      return;
    }
    spdlog::warn("event=complete_retry job={} error=\"{}\" retry_ms={}", lease.job_id, st.message(), backoff_ms);
    std::this_thread::sleep_for(std::chrono::milliseconds(backoff_ms));
    backoff_ms = std::min(backoff_ms * 2, 5000);
  }
}

}  // namespace prism::worker
