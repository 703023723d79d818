// The job store's queue contract on a real SQLite file, with an injected clock
// (lease expiry and back-off without sleeping).
#include <gtest/gtest.h>

#include <filesystem>

#include "server/job_store.h"
#include "server/migrations.h"
#include "server/results.h"

namespace prism::server {
namespace {

using nlohmann::json;

std::string TempDb(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("prism_store_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return (dir / "prism.db").string();
}

struct Fixture {
  int64_t now = 1'000'000;
  std::unique_ptr<JobStore> store;
  explicit Fixture(const std::string& name, int64_t lease_ms = 1000) {
    StoreOptions o;
    o.lease_ms = lease_ms;
    o.backoff_base_ms = 100;
    o.backoff_max_ms = 350;
    o.clock = [this] { return now; };
    auto s = JobStore::Open(TempDb(name), o);
    EXPECT_TRUE(s.ok()) << s.status().ToString();
    store = std::move(*s);
  }
  int64_t Submit(const json& spec, std::optional<std::string> key = std::nullopt) {
    std::vector<FieldError> errors;
    auto plan = ValidateAndPlan(spec, SweepLimits{}, &errors);
    EXPECT_TRUE(plan.ok()) << plan.status().ToString();
    auto r = store->CreateSweep(*plan, key);
    EXPECT_TRUE(r.ok()) << r.status().ToString();
    return r->id;
  }
};

json OneJobSpec(const std::string& name = "one", int attempts = 3) {
  return {{"name", name}, {"grid", {{"task", "pusht"}, {"method", "oracle_mppi"}, {"K", 8}}}, {"episodes", 2}, {"batch", 2},
          {"max_attempts", attempts}};
}

json Records(int first, int n, bool success = true) {
  json r = json::array();
  for (int i = 0; i < n; ++i)
    r.push_back({{"episode", first + i}, {"success", success}, {"steps", 10}, {"steps_to_success", success ? json(10) : json(nullptr)},
                 {"final_distance", 0.1}, {"plan_calls", 2}, {"ms_per_plan", 3.5}});
  return r;
}

TEST(Migrations, AppliedOnceAndNewerDatabaseRefused) {
  const std::string path = TempDb("migrations");
  {
    auto db = Database::Open(path);
    ASSERT_TRUE(db.ok());
    auto v = ApplyMigrations(**db, EmbeddedMigrations());
    ASSERT_TRUE(v.ok()) << v.status().ToString();
    EXPECT_EQ(*v, EmbeddedMigrations().back().version);
    auto again = ApplyMigrations(**db, EmbeddedMigrations());
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(*again, *v);
    ASSERT_TRUE((*db)->ExecScript("INSERT INTO schema_version VALUES (9999, '9999_future.sql', 0)").ok());
  }
  auto store = JobStore::Open(path, StoreOptions{});
  ASSERT_FALSE(store.ok());
  EXPECT_EQ(store.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(store.status().message().find("newer than this binary"), std::string::npos) << store.status().message();
}

TEST(JobStore, ClaimHeartbeatComplete) {
  Fixture f("basic");
  const int64_t sweep = f.Submit(OneJobSpec());
  auto s0 = f.store->GetSweep(sweep);
  ASSERT_TRUE(s0.ok());
  EXPECT_EQ(s0->status, "queued");
  auto c = f.store->Claim("w1");
  ASSERT_TRUE(c.ok() && c->has_value());
  const ClaimedJob job = **c;
  EXPECT_EQ(job.attempt, 1);
  EXPECT_EQ(job.payload["seed"], 0);
  auto none = f.store->Claim("w2");
  ASSERT_TRUE(none.ok());
  EXPECT_FALSE(none->has_value());
  EXPECT_EQ(f.store->GetSweep(sweep)->status, "running");
  f.now += 900;
  ASSERT_TRUE(f.store->Heartbeat(job.id, job.lease_token).ok());
  f.now += 900;  // 1800 ms after the claim, but within the extended lease
  ASSERT_TRUE(f.store->ReapExpired().ok());
  auto done = f.store->Complete(job.id, job.lease_token, Records(0, 2), {{"worker", "w1"}});
  ASSERT_TRUE(done.ok()) << done.status().ToString();
  EXPECT_EQ(*done, 2);
  auto s = f.store->GetSweep(sweep);
  EXPECT_EQ(s->status, "succeeded");
  EXPECT_EQ(s->episodes_done, 2);
  EXPECT_DOUBLE_EQ(s->progress, 1.0);
  // A second completion with the same token is refused (the job is no longer running).
  auto twice = f.store->Complete(job.id, job.lease_token, Records(0, 2), {});
  EXPECT_EQ(twice.status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(f.store->SweepEpisodes(sweep)->size(), 2u);
}

TEST(JobStore, ExpiredLeaseIsReleasedAndStaleTokenChangesNothing) {
  Fixture f("expiry");
  const int64_t sweep = f.Submit(OneJobSpec());
  const ClaimedJob first = **f.store->Claim("w1");
  f.now += 1001;
  // The next claim reaps the expired lease; the retry waits out the back-off first (100 ms).
  EXPECT_FALSE(f.store->Claim("w2")->has_value());
  f.now += 100;
  auto second = f.store->Claim("w2");
  ASSERT_TRUE(second.ok() && second->has_value());
  EXPECT_EQ((*second)->id, first.id);
  EXPECT_EQ((*second)->attempt, 2);
  EXPECT_NE((*second)->lease_token, first.lease_token);
  // The first worker's token is stale everywhere.
  EXPECT_EQ(f.store->Heartbeat(first.id, first.lease_token).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(f.store->Complete(first.id, first.lease_token, Records(0, 2), {}).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(f.store->Fail(first.id, first.lease_token, "x").status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(f.store->Release(first.id, first.lease_token).code(), StatusCode::kFailedPrecondition);
  EXPECT_TRUE(f.store->SweepEpisodes(sweep)->empty());
  auto jobs = f.store->SweepJobs(sweep);
  ASSERT_EQ(jobs->size(), 1u);
  EXPECT_EQ((*jobs)[0].state, "running");
  EXPECT_EQ((*jobs)[0].worker.value_or(""), "w2");
  EXPECT_NE((*jobs)[0].errors.find("lease expired"), std::string::npos);
  ASSERT_TRUE(f.store->Complete(first.id, (*second)->lease_token, Records(0, 2), {}).ok());
}

TEST(JobStore, FailuresBackOffThenDie) {
  Fixture f("dead");
  const int64_t sweep = f.Submit(OneJobSpec("dead", 3));
  for (int attempt = 1; attempt <= 3; ++attempt) {
    auto c = f.store->Claim("w");
    ASSERT_TRUE(c.ok() && c->has_value()) << attempt;
    EXPECT_EQ((*c)->attempt, attempt);
    auto st = f.store->Fail((*c)->id, (*c)->lease_token, "boom " + std::to_string(attempt));
    ASSERT_TRUE(st.ok());
    EXPECT_EQ(*st, attempt < 3 ? "failed" : "dead");
    // Back-off: 100 ms after the first failure, 200 after the second.
    if (attempt < 3) {
      const int64_t wait = 100 << (attempt - 1);
      f.now += wait - 1;
      EXPECT_FALSE(f.store->Claim("w")->has_value());
      f.now += 1;
    }
  }
  f.now += 10000;
  EXPECT_FALSE(f.store->Claim("w")->has_value());
  auto s = f.store->GetSweep(sweep);
  EXPECT_EQ(s->status, "failed");
  EXPECT_EQ(s->jobs_by_state["dead"], 1);
  auto jobs = f.store->SweepJobs(sweep);
  const json errors = json::parse((*jobs)[0].errors);
  ASSERT_EQ(errors.size(), 3u);
  EXPECT_EQ(errors[2]["error"], "boom 3");
  EXPECT_EQ((*jobs)[0].last_error.value_or(""), "boom 3");
}

TEST(JobStore, CompleteValidatesRecords) {
  Fixture f("records");
  f.Submit(OneJobSpec());
  const ClaimedJob j = **f.store->Claim("w");
  EXPECT_EQ(f.store->Complete(j.id, j.lease_token, Records(0, 1), {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(f.store->Complete(j.id, j.lease_token, Records(1, 2), {}).status().code(), StatusCode::kInvalidArgument);
  json dup = Records(0, 2);
  dup[1]["episode"] = 0;
  EXPECT_EQ(f.store->Complete(j.id, j.lease_token, dup, {}).status().code(), StatusCode::kInvalidArgument);
  json bad = Records(0, 2);
  bad[0]["success"] = "yes";
  EXPECT_EQ(f.store->Complete(j.id, j.lease_token, bad, {}).status().code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(f.store->Complete(j.id, j.lease_token, Records(0, 2), {}).ok());
}

TEST(JobStore, IdempotentSubmissionAndCancel) {
  Fixture f("idem");
  const int64_t a = f.Submit(OneJobSpec("a"), "key-1");
  std::vector<FieldError> errors;
  auto plan = ValidateAndPlan(OneJobSpec("a"), SweepLimits{}, &errors);
  auto again = f.store->CreateSweep(*plan, "key-1");
  ASSERT_TRUE(again.ok());
  EXPECT_FALSE(again->created);
  EXPECT_EQ(again->id, a);
  auto same_spec = f.store->CreateSweep(*plan, std::nullopt);
  EXPECT_EQ(same_spec->id, a);
  auto other = ValidateAndPlan(OneJobSpec("b"), SweepLimits{}, &errors);
  EXPECT_EQ(f.store->CreateSweep(*other, "key-1").status().code(), StatusCode::kFailedPrecondition);
  const ClaimedJob j = **f.store->Claim("w");
  auto c = f.store->CancelSweep(a);
  ASSERT_TRUE(c.ok());
  EXPECT_EQ(c->status, "cancelled");
  EXPECT_EQ(f.store->Heartbeat(j.id, j.lease_token).status().code(), StatusCode::kFailedPrecondition);
  EXPECT_EQ(f.store->CancelSweep(999).status().code(), StatusCode::kNotFound);
}

TEST(JobStore, ReleaseReturnsTheAttempt) {
  Fixture f("release");
  f.Submit(OneJobSpec());
  const ClaimedJob j = **f.store->Claim("w");
  ASSERT_TRUE(f.store->Release(j.id, j.lease_token).ok());
  auto again = f.store->Claim("w");
  ASSERT_TRUE(again->has_value());
  EXPECT_EQ((*again)->attempt, 1);
}

TEST(JobStore, PaginationNewestFirst) {
  Fixture f("pages");
  for (int i = 0; i < 5; ++i) f.Submit(OneJobSpec("p" + std::to_string(i)));
  auto p1 = f.store->ListSweeps(std::nullopt, 2);
  ASSERT_EQ(p1->sweeps.size(), 2u);
  EXPECT_EQ(p1->sweeps[0].name, "p4");
  ASSERT_TRUE(p1->next.has_value());
  auto p2 = f.store->ListSweeps(p1->next, 2);
  EXPECT_EQ(p2->sweeps[0].name, "p2");
  auto p3 = f.store->ListSweeps(p2->next, 2);
  ASSERT_EQ(p3->sweeps.size(), 1u);
  EXPECT_FALSE(p3->next.has_value());
}

TEST(Results, PairedComparisonsAgainstTheBaseline) {
  std::vector<EpisodeRow> rows;
  // Two seeds x 10 episodes. mppi succeeds on episodes < 3 (seed 0) and < 4 (seed 1);
  // prism_mppi on episodes < 8 and < 9: discordant b = 5 + 5 = 10, c = 0.
  for (const char* method : {"mppi", "prism_mppi"})
    for (int seed = 0; seed < 2; ++seed)
      for (int e = 0; e < 10; ++e) {
        EpisodeRow r;
        r.task = "pusht";
        r.method = method;
        r.k = 64;
        if (std::string(method) == "prism_mppi") r.s = 1.0;
        r.seed = seed;
        r.episode = e;
        const int cut = std::string(method) == "mppi" ? 3 + seed : 8 + seed;
        r.success = e < cut;
        r.ms_per_plan = e;
        rows.push_back(r);
      }
  const json res = AggregateResults(rows, "mppi");
  ASSERT_EQ(res["cells"].size(), 2u);
  const json& base = res["cells"][0];
  const json& cell = res["cells"][1];
  EXPECT_EQ(base["method"], "mppi");
  EXPECT_TRUE(base["comparison"].is_null());
  EXPECT_NEAR(base["mean"].get<double>(), 0.35, 1e-12);
  EXPECT_NEAR(cell["mean"].get<double>(), 0.85, 1e-12);
  EXPECT_NEAR(cell["std"].get<double>(), std::sqrt(0.005), 1e-12);
  EXPECT_EQ(cell["episodes"], 20);
  EXPECT_DOUBLE_EQ(cell["median_ms_per_plan"].get<double>(), 4.5);
  EXPECT_EQ(cell["per_seed"][1]["success_rate"].get<double>(), 0.9);
  const json& cmp = cell["comparison"];
  EXPECT_NEAR(cmp["paired_t"]["mean_diff"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ(cmp["paired_t"]["p_value"].get<double>(), 0.0);  // a constant shift of exactly 0.5
  EXPECT_EQ(cmp["mcnemar"]["matched_episodes"], 20);
  EXPECT_EQ(cmp["mcnemar"]["cell_only_successes"], 10);
  EXPECT_EQ(cmp["mcnemar"]["baseline_only_successes"], 0);
  EXPECT_NEAR(cmp["mcnemar"]["p_value"].get<double>(), 2.0 / 1024, 1e-12);
}

}  // namespace
}  // namespace prism::server
