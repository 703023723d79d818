// In-process counters for GET /metrics (Prometheus text exposition format 0.0.4):
//   prism_jobs{state="..."}                 gauge, from the job store
//   prism_episodes_completed_total          counter
//   prism_episodes_per_second               gauge, over the last 60 s
//   prism_claim_duration_seconds            histogram of POST /v1/jobs/claim handling time
//   prism_http_responses_total{code="..."}  counter
// Thread-safe.
#pragma once

#include <chrono>
#include <cstdint>
#include <deque>
#include <map>
#include <mutex>
#include <string>
#include <vector>

namespace prism::server {

class Metrics {
 public:
  Metrics();
  void CountResponse(int status);
  void ObserveClaim(double seconds);
  void AddEpisodes(int n);
  std::string Render(const std::map<std::string, int64_t>& jobs_by_state);

 private:
  using Clock = std::chrono::steady_clock;
  std::mutex mu_;
  std::map<int, int64_t> responses_;
  std::vector<double> bounds_;
  std::vector<int64_t> buckets_;  // cumulative counts are computed at render time
  int64_t claims_ = 0;
  double claim_seconds_ = 0;
  int64_t episodes_ = 0;
  std::deque<std::pair<Clock::time_point, int>> recent_;  // episodes completed in the last 60 s
};

}  // namespace prism::server
