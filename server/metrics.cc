#include "server/metrics.h"

#include <sstream>

namespace prism::server {

Metrics::Metrics()
    : bounds_({0.0005, 0.001, 0.0025, 0.005, 0.01, 0.025, 0.05, 0.1, 0.25, 0.5, 1.0}), buckets_(bounds_.size() + 1, 0) {}

void Metrics::CountResponse(int status) {
  std::lock_guard lock(mu_);
  ++responses_[status];
}

void Metrics::ObserveClaim(double seconds) {
  std::lock_guard lock(mu_);
  size_t i = 0;
  while (i < bounds_.size() && seconds > bounds_[i]) ++i;
  ++buckets_[i];
  ++claims_;
  claim_seconds_ += seconds;
}

void Metrics::AddEpisodes(int n) {
  std::lock_guard lock(mu_);
  episodes_ += n;
  recent_.emplace_back(Clock::now(), n);
}

std::string Metrics::Render(const std::map<std::string, int64_t>& jobs_by_state) {
  std::lock_guard lock(mu_);
  std::ostringstream o;
  o << "# HELP prism_jobs Jobs by state.\n# TYPE prism_jobs gauge\n";
  for (const auto& [state, n] : jobs_by_state) o << "prism_jobs{state=\"" << state << "\"} " << n << "\n";
  o << "# HELP prism_episodes_completed_total Episodes stored from completed jobs.\n"
       "# TYPE prism_episodes_completed_total counter\nprism_episodes_completed_total "
    << episodes_ << "\n";
  const auto now = Clock::now();
  while (!recent_.empty() && now - recent_.front().first > std::chrono::seconds(60)) recent_.pop_front();
  int64_t window = 0;
  for (const auto& [_, n] : recent_) window += n;
  o << "# HELP prism_episodes_per_second Episodes completed per second over the last 60 s.\n"
       "# TYPE prism_episodes_per_second gauge\nprism_episodes_per_second "
    << window / 60.0 << "\n";
  o << "# HELP prism_claim_duration_seconds Time to handle POST /v1/jobs/claim.\n"
       "# TYPE prism_claim_duration_seconds histogram\n";
  int64_t cumulative = 0;
  for (size_t i = 0; i < bounds_.size(); ++i) {
    cumulative += buckets_[i];
    o << "prism_claim_duration_seconds_bucket{le=\"" << bounds_[i] << "\"} " << cumulative << "\n";
  }
  cumulative += buckets_.back();
  o << "prism_claim_duration_seconds_bucket{le=\"+Inf\"} " << cumulative << "\n"
    << "prism_claim_duration_seconds_sum " << claim_seconds_ << "\n"
    << "prism_claim_duration_seconds_count " << claims_ << "\n";
  o << "# HELP prism_http_responses_total HTTP responses by status code.\n# TYPE prism_http_responses_total counter\n";
  for (const auto& [code, n] : responses_) o << "prism_http_responses_total{code=\"" << code << "\"} " << n << "\n";
  return o.str();
}

}  // namespace prism::server
