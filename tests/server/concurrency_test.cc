// 8 HTTP "workers" (threads of this test) against 1,000 small jobs on a real
// prism-server: every job completes exactly once, no episode is stored twice.
// Also a bounded load measurement: claims per second and claim latency
// percentiles (printed; the figures in docs/server.md come from here).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <mutex>
#include <set>

#include "tests/server/harness.h"

namespace prism::testing {
namespace {

TEST(Concurrency, EightWorkersThousandJobsEachCompletedOnce) {
  const std::string dir = MakeTempDir("concurrency");
  ServerProcess server(dir, {"--lease-seconds", "30", "--max-jobs", "5000", "--log-level", "warn"});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http http(server.url());
  json seeds = json::array();
  for (int i = 0; i < 1000; ++i) seeds.push_back(i);
  Response sub = http.Post("/v1/sweeps", json{{"name", "load"},
                                              {"grid", {{"task", "pusht"}, {"method", "oracle_mppi"}, {"K", 8}, {"seed", seeds}}},
                                              {"episodes", 1},
                                              {"batch", 1}});
  ASSERT_EQ(sub.status, 202) << sub.body;
  const int64_t sweep = sub.Json()["id"];
  ASSERT_EQ(sub.Json()["jobs"], 1000);

  constexpr int kWorkers = 8;
  std::mutex mu;
  std::vector<double> claim_ms;
  std::multiset<int64_t> completed;
  std::atomic<int> errors{0}, duplicate_ok{0};
  const auto t0 = std::chrono::steady_clock::now();
  std::vector<std::thread> threads;
  for (int w = 0; w < kWorkers; ++w)
    threads.emplace_back([&, w] {
      Http client(server.url());
      std::vector<double> local_ms;
      std::vector<int64_t> local_done;
      for (;;) {
        const auto c0 = std::chrono::steady_clock::now();
        Response c = client.Post("/v1/jobs/claim", json{{"worker", std::string("t").append(std::to_string(w))}});
        local_ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - c0).count());
        if (c.status == 204) break;
        if (c.status != 200) {
          ++errors;
          break;
        }
        const json job = c.Json();
        const int64_t id = job["id"];
        const int first = job["spec"]["first_episode"];
        const json records = json::array({{{"episode", first}, {"success", (id % 3) == 0}, {"steps", 5}, {"final_distance", 0.5},
                                           {"plan_calls", 1}, {"ms_per_plan", 0.1}}});
        const std::string path = "/v1/jobs/" + std::to_string(id) + "/complete";
        Response done = client.Post(path, json{{"lease_token", job["lease_token"]}, {"records", records}});
        if (done.status != 200) ++errors;
        // A second completion must be refused: exactly once.
        if (client.Post(path, json{{"lease_token", job["lease_token"]}, {"records", records}}).status == 200) ++duplicate_ok;
        local_done.push_back(id);
      }
      std::lock_guard lock(mu);
      claim_ms.insert(claim_ms.end(), local_ms.begin(), local_ms.end());
      completed.insert(local_done.begin(), local_done.end());
    });
  for (auto& t : threads) t.join();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  EXPECT_EQ(errors.load(), 0);
  EXPECT_EQ(duplicate_ok.load(), 0);
  EXPECT_EQ(completed.size(), 1000u);
  EXPECT_EQ(std::set<int64_t>(completed.begin(), completed.end()).size(), 1000u) << "a job was handed out twice";
  const json summary = http.Get("/v1/sweeps/" + std::to_string(sweep)).Json();
  EXPECT_EQ(summary["status"], "succeeded");
  EXPECT_EQ(summary["jobs_by_state"]["succeeded"], 1000);
  const json episodes = http.Get("/v1/sweeps/" + std::to_string(sweep) + "/episodes").Json()["episodes"];
  EXPECT_EQ(episodes.size(), 1000u);
  const json results = http.Get("/v1/sweeps/" + std::to_string(sweep) + "/results").Json();
  ASSERT_EQ(results["cells"].size(), 1u);
  EXPECT_EQ(results["cells"][0]["episodes"], 1000);
  EXPECT_EQ(results["cells"][0]["seeds"], 1000);

  std::sort(claim_ms.begin(), claim_ms.end());
  auto pct = [&](double p) { return claim_ms[std::min(claim_ms.size() - 1, static_cast<size_t>(p * claim_ms.size()))]; };
  std::printf("[ load     ] %d workers, 1000 jobs (claim + complete + refused duplicate each) in %.2f s: "
              "%.0f claims/s, claim latency p50 %.2f ms, p99 %.2f ms, max %.2f ms\n",
              kWorkers, seconds, 1000 / seconds, pct(0.5), pct(0.99), claim_ms.back());
}

}  // namespace
}  // namespace prism::testing
