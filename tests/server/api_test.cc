// The HTTP API of a real prism-server process on loopback: bad input, tokens,
// the lease protocol, idempotency, pagination, metrics and the dashboard.
#include <gtest/gtest.h>

#include <sqlite3.h>

#include "tests/server/harness.h"

namespace prism::testing {
namespace {

const char* kSubmit = "submit-secret";
const char* kWorker = "worker-secret";

std::string SweepPath(int64_t id) { return std::string("/v1/sweeps/").append(std::to_string(id)); }

json SmallSpec(const std::string& name, int seeds = 1) {
  json s = json::array();
  for (int i = 0; i < seeds; ++i) s.push_back(i);
  return {{"name", name},
          {"grid", {{"task", "pusht"}, {"method", "oracle_mppi"}, {"K", 8}, {"seed", s}}},
          {"episodes", 2},
          {"batch", 2},
          {"planner", {{"iterations", 2}}}};
}

class ApiTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("api");
    server_ = std::make_unique<ServerProcess>(
        dir_, std::vector<std::string>{"--lease-seconds", "0.6", "--backoff-seconds", "0", "--max-jobs", "50", "--max-body-kib", "64"},
        std::map<std::string, std::string>{{"PRISM_SUBMIT_TOKEN", kSubmit}, {"PRISM_WORKER_TOKEN", kWorker}});
    ASSERT_TRUE(server_->ready()) << server_->Log();
    submit_ = std::make_unique<Http>(server_->url(), kSubmit);
    worker_ = std::make_unique<Http>(server_->url(), kWorker);
    anon_ = std::make_unique<Http>(server_->url());
  }
  int64_t SweepCount() {
    Response r = anon_->Get("/v1/sweeps");
    EXPECT_EQ(r.status, 200);
    return static_cast<int64_t>(r.Json()["sweeps"].size());
  }
  void ExpectProblem(const Response& r, int status, const std::string& what) {
    EXPECT_EQ(r.status, status) << what << ": " << r.body;
    EXPECT_EQ(r.content_type, "application/problem+json") << what;
    const json j = r.Json();
    ASSERT_TRUE(j.is_object()) << what << ": " << r.body;
    EXPECT_EQ(j.value("status", 0), status) << what;
    EXPECT_FALSE(j.value("detail", "").empty()) << what;
    EXPECT_TRUE(j.contains("type") && j.contains("title")) << what;
  }
  std::string dir_;
  std::unique_ptr<ServerProcess> server_;
  std::unique_ptr<Http> submit_, worker_, anon_;
};

TEST_F(ApiTest, BadInputGetsProblemDetailsAndWritesNothing) {
  struct Case {
    std::string what, body;
    int status;
  };
  std::string huge(70 * 1024, ' ');
  huge = "{\"name\": \"" + std::string(70 * 1024, 'x') + "\"}";
  const std::vector<Case> cases = {
      {"malformed JSON", "{\"name\": ", 400},
      {"empty body", "", 400},
      {"not an object", "[1, 2]", 400},
      {"wrong type", R"({"name": 5, "grid": {"task": "pusht", "method": "mppi"}})", 422},
      {"K as string", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi", "K": "64"}})", 422},
      {"unknown method", R"({"name": "x", "grid": {"task": "pusht", "method": "magic"}})", 422},
      {"unknown task", R"({"name": "x", "grid": {"task": "mars", "method": "mppi"}})", 422},
      {"K zero", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi", "K": 0}})", 422},
      {"K negative in list", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi", "K": [8, -1]}})", 422},
      {"empty grid axis", R"({"name": "x", "grid": {"task": [], "method": "mppi"}})", 422},
      {"empty grid", R"({"name": "x", "grid": {}})", 422},
      {"grid too large", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi", "seed": [0,1,2,3,4,5,6,7,8,9,10]}, "episodes": 100, "batch": 20})", 422},
      {"unknown planner field", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "planner": {"iters": 3}})", 422},
      {"bad protocol", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "protocol": {"budget": -5}})", 422},
      {"oversized body", huge, 413},
      // Model references: a name under the worker's --models-dir, never a path.
      {"models traversal", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": "../../../../etc"}})", 422},
      {"models absolute path", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": "/etc"}})", 422},
      {"models with a separator", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": "a/b"}})", 422},
      {"models parent", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": ".."}})", 422},
      {"models empty", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": ""}})", 422},
      {"models too long", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": ")" + std::string(101, 'a') + R"("}})", 422},
      {"models wrong type", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": 7}})", 422},
      {"models not an object", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": "pusht-v2"})", 422},
      {"models unknown task", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"mars": "v2"}})", 422},
      {"models bad digest", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": {"name": "v2", "sha256": "abc"}}})", 422},
      {"models unknown pin field", R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": {"name": "v2", "path": "/etc"}}})", 422},
  };
  for (const Case& c : cases) ExpectProblem(submit_->Post("/v1/sweeps", c.body), c.status, c.what);
  EXPECT_EQ(SweepCount(), 0);
  // The validation problem lists each error with a JSON pointer.
  Response r = submit_->Post("/v1/sweeps", std::string(R"({"name": "", "grid": {"task": "mars", "method": "mppi", "K": 0}})"));
  ASSERT_EQ(r.status, 422);
  EXPECT_GE(r.Json()["errors"].size(), 3u) << r.body;
  r = submit_->Post("/v1/sweeps", std::string(R"({"name": "x", "grid": {"task": "pusht", "method": "mppi"}, "models": {"pusht": "/etc"}})"));
  ASSERT_EQ(r.status, 422);
  ASSERT_EQ(r.Json()["errors"].size(), 1u) << r.body;
  EXPECT_EQ(r.Json()["errors"][0]["pointer"], "/models/pusht") << r.body;
  EXPECT_NE(r.Json()["errors"][0]["detail"].get<std::string>().find("never a path"), std::string::npos) << r.body;
  // Nothing was queued either.
  EXPECT_EQ(worker_->Post("/v1/jobs/claim", json::object()).status, 204);
  EXPECT_NE(server_->Log().find("event=listening"), std::string::npos);
}

TEST_F(ApiTest, TokensAreRequiredAndSeparate) {
  const json spec = SmallSpec("auth");
  ExpectProblem(anon_->Post("/v1/sweeps", spec), 401, "no token");
  Http wrong(server_->url(), "not-the-token");
  ExpectProblem(wrong.Post("/v1/sweeps", spec), 401, "wrong token");
  ExpectProblem(worker_->Post("/v1/sweeps", spec), 401, "worker token used to submit");
  ExpectProblem(submit_->Post("/v1/jobs/claim", json::object()), 401, "submit token used to claim");
  ExpectProblem(anon_->Post("/v1/jobs/claim", json::object()), 401, "claim without token");
  ExpectProblem(anon_->Post("/v1/sweeps/1/cancel", json::object()), 401, "cancel without token");
  EXPECT_EQ(SweepCount(), 0);
  // Reads are open.
  EXPECT_EQ(anon_->Get("/healthz").status, 200);
  EXPECT_EQ(anon_->Get("/v1/dashboard").status, 200);
}

TEST_F(ApiTest, SubmitIsIdempotentAndPaginated) {
  Response a = submit_->Post("/v1/sweeps", SmallSpec("one", 2), {{"Idempotency-Key", "k1"}});
  ASSERT_EQ(a.status, 202) << a.body;
  const int64_t id = a.Json()["id"];
  EXPECT_EQ(a.location, SweepPath(id));
  EXPECT_EQ(a.Json()["jobs"], 2);
  EXPECT_EQ(a.Json()["status"], "queued");
  Response again = submit_->Post("/v1/sweeps", SmallSpec("one", 2), {{"Idempotency-Key", "k1"}});
  EXPECT_EQ(again.status, 200);
  EXPECT_EQ(again.Json()["id"], id);
  EXPECT_FALSE(again.Json()["created"].get<bool>());
  Response same = submit_->Post("/v1/sweeps", SmallSpec("one", 2));
  EXPECT_EQ(same.Json()["id"], id);
  ExpectProblem(submit_->Post("/v1/sweeps", SmallSpec("other"), {{"Idempotency-Key", "k1"}}), 409, "key reuse");
  for (int i = 0; i < 4; ++i) ASSERT_EQ(submit_->Post("/v1/sweeps", SmallSpec(std::string("s").append(std::to_string(i)))).status, 202);
  std::vector<std::string> names;
  std::string path = "/v1/sweeps?limit=2";
  for (int pages = 0; pages < 10; ++pages) {
    const json page = anon_->Get(path).Json();
    for (const auto& s : page["sweeps"]) names.push_back(s["name"]);
    if (page["next"].is_null()) break;
    path = "/v1/sweeps?limit=2&cursor=" + page["next"].get<std::string>();
  }
  EXPECT_EQ(names, (std::vector<std::string>{"s3", "s2", "s1", "s0", "one"}));
  ExpectProblem(anon_->Get("/v1/sweeps?cursor=abc"), 400, "bad cursor");
  ExpectProblem(anon_->Get("/v1/sweeps/999"), 404, "missing sweep");
  ExpectProblem(anon_->Get("/v1/nothing-here"), 404, "unknown route");
  ExpectProblem(anon_->Get(SweepPath(id) + "/results?baseline=nope"), 400, "bad baseline");
}

TEST_F(ApiTest, StaleLeaseGets409AndChangesNothing) {
  Response s = submit_->Post("/v1/sweeps", SmallSpec("lease"));
  ASSERT_EQ(s.status, 202);
  const int64_t sweep = s.Json()["id"];
  Response c1 = worker_->Post("/v1/jobs/claim", json{{"worker", "a"}});
  ASSERT_EQ(c1.status, 200) << c1.body;
  const json j1 = c1.Json();
  const std::string job = "/v1/jobs/" + std::to_string(j1["id"].get<int64_t>());
  EXPECT_EQ(j1["spec"]["task"], "pusht");
  EXPECT_EQ(j1["spec"]["K"], 8);  // K travels once, at the top level (common/contract/job_spec.h)
  EXPECT_FALSE(j1["spec"]["planner"].contains("samples"));
  // Worker a stops heartbeating; the 0.6 s lease expires and worker b gets the job.
  std::this_thread::sleep_for(std::chrono::milliseconds(900));
  Response c2 = worker_->Post("/v1/jobs/claim", json{{"worker", "b"}});
  ASSERT_EQ(c2.status, 200) << c2.body;
  const json j2 = c2.Json();
  EXPECT_EQ(j2["id"], j1["id"]);
  EXPECT_EQ(j2["attempt"], 2);
  json records = json::array();
  for (int e = 0; e < 2; ++e)
    records.push_back({{"episode", e}, {"success", true}, {"steps", 3}, {"final_distance", 0.0}, {"plan_calls", 1}, {"ms_per_plan", 1.0}});
  ExpectProblem(worker_->Post(job + "/heartbeat", json{{"lease_token", j1["lease_token"]}}), 409, "stale heartbeat");
  ExpectProblem(worker_->Post(job + "/complete", json{{"lease_token", j1["lease_token"]}, {"records", records}}), 409, "stale complete");
  ExpectProblem(worker_->Post(job + "/fail", json{{"lease_token", j1["lease_token"]}, {"error", "x"}}), 409, "stale fail");
  EXPECT_TRUE(anon_->Get(SweepPath(sweep) + "/episodes").Json()["episodes"].empty());
  // Malformed worker bodies are 4xx too.
  ExpectProblem(worker_->Post(job + "/complete", json{{"records", records}}), 400, "no token");
  ExpectProblem(worker_->Post(job + "/complete", json{{"lease_token", j2["lease_token"]}, {"records", "x"}}), 422, "records not a list");
  ExpectProblem(worker_->Post("/v1/jobs/999/heartbeat", json{{"lease_token", "x"}}), 404, "unknown job");
  // The current holder's result is accepted, once.
  EXPECT_EQ(worker_->Post(job + "/heartbeat", json{{"lease_token", j2["lease_token"]}}).status, 200);
  EXPECT_EQ(worker_->Post(job + "/complete", json{{"lease_token", j2["lease_token"]}, {"records", records}}).status, 200);
  ExpectProblem(worker_->Post(job + "/complete", json{{"lease_token", j2["lease_token"]}, {"records", records}}), 409, "second complete");
  const json eps = anon_->Get(SweepPath(sweep) + "/episodes").Json()["episodes"];
  EXPECT_EQ(eps.size(), 2u);
  const json jobs = anon_->Get(SweepPath(sweep) + "/jobs").Json()["jobs"];
  EXPECT_EQ(jobs[0]["attempts"], 2);
  EXPECT_EQ(jobs[0]["worker"], "b");
  const json sum = anon_->Get(SweepPath(sweep)).Json();
  EXPECT_EQ(sum["status"], "succeeded");
  EXPECT_DOUBLE_EQ(sum["progress"].get<double>(), 1.0);
}

TEST_F(ApiTest, CancelStopsTheSweep) {
  const int64_t sweep = submit_->Post("/v1/sweeps", SmallSpec("cancel", 3)).Json()["id"];
  const json j = worker_->Post("/v1/jobs/claim", json::object()).Json();
  Response c = submit_->Post(SweepPath(sweep) + "/cancel", json::object());
  ASSERT_EQ(c.status, 200);
  EXPECT_EQ(c.Json()["status"], "cancelled");
  EXPECT_EQ(c.Json()["jobs_by_state"]["cancelled"], 3);
  ExpectProblem(worker_->Post("/v1/jobs/" + std::to_string(j["id"].get<int64_t>()) + "/heartbeat",
                              json{{"lease_token", j["lease_token"]}}),
                409, "heartbeat after cancel");
  EXPECT_EQ(worker_->Post("/v1/jobs/claim", json::object()).status, 204);
}

TEST_F(ApiTest, MetricsDashboardAndHtml) {
  ASSERT_EQ(submit_->Post("/v1/sweeps", SmallSpec("m")).status, 202);
  ASSERT_EQ(worker_->Post("/v1/jobs/claim", json::object()).status, 200);
  Response m = anon_->Get("/metrics");
  ASSERT_EQ(m.status, 200);
  EXPECT_NE(m.content_type.find("text/plain"), std::string::npos);
  for (const char* s : {"prism_jobs{state=\"running\"} 1", "prism_claim_duration_seconds_count 1",
                        "prism_http_responses_total{code=\"202\"}", "prism_episodes_per_second", "# TYPE prism_claim_duration_seconds histogram"})
    EXPECT_NE(m.body.find(s), std::string::npos) << s << "\n" << m.body;
  const json d = anon_->Get("/v1/dashboard").Json();
  ASSERT_EQ(d["sweeps"].size(), 1u);
  EXPECT_TRUE(d["sweeps"][0].contains("results"));
  Response html = anon_->Get("/");
  EXPECT_EQ(html.status, 200);
  EXPECT_NE(html.content_type.find("text/html"), std::string::npos);
  EXPECT_NE(html.body.find("/v1/dashboard"), std::string::npos);
  EXPECT_EQ(html.body.find("http://"), html.body.find("http://www.w3.org/2000/svg"));  // no external resources
}

TEST_F(ApiTest, SigtermStopsGracefully) {
  server_->process().Signal(SIGTERM);
  EXPECT_EQ(server_->process().WaitFor(std::chrono::seconds(10)), 0) << server_->Log();
  EXPECT_NE(server_->Log().find("event=stopped"), std::string::npos);
}

TEST(ServerStartup, RefusesOpenNonLoopbackAndNewerDatabase) {
  const std::string dir = MakeTempDir("startup");
  {
    Process p({PRISM_SERVER_BIN, "--listen", "0.0.0.0:0", "--db", dir + "/a.db"}, {}, dir + "/a.log");
    EXPECT_NE(p.WaitFor(std::chrono::seconds(10)), 0);
    EXPECT_NE(p.Log().find("without both tokens"), std::string::npos) << p.Log();
  }
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir + "/b.db").c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE schema_version (version INTEGER PRIMARY KEY, name TEXT NOT NULL, applied_at INTEGER NOT NULL);"
                               "INSERT INTO schema_version VALUES (4242, '4242_future.sql', 0);", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
    Process p({PRISM_SERVER_BIN, "--listen", "127.0.0.1:0", "--db", dir + "/b.db"}, {}, dir + "/b.log");
    EXPECT_EQ(p.WaitFor(std::chrono::seconds(10)), 1);
    EXPECT_NE(p.Log().find("schema version 4242, newer than this binary"), std::string::npos) << p.Log();
  }
  {
    Process p({PRISM_SERVER_BIN, "--listen", "nonsense", "--db", dir + "/c.db"}, {}, dir + "/c.log");
    EXPECT_EQ(p.WaitFor(std::chrono::seconds(10)), 2);
  }
}

TEST(ServerStartup, ReaderTokenGuardsEveryGetButHealthz) {
  const std::string dir = MakeTempDir("read_token");
  ServerProcess server(dir, {}, {{"PRISM_SUBMIT_TOKEN", kSubmit}, {"PRISM_WORKER_TOKEN", kWorker}, {"PRISM_READ_TOKEN", "r3ad-t0ken"}});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http anon(server.url()), reader(server.url(), "r3ad-t0ken"), wrong(server.url(), "nope"), submit(server.url(), kSubmit);
  for (const char* path : {"/", "/v1/sweeps", "/v1/sweeps/1", "/v1/dashboard", "/metrics"}) {
    const Response r = anon.Get(path);
    EXPECT_EQ(r.status, 401) << path;
    EXPECT_EQ(r.content_type, "application/problem+json") << path;
    EXPECT_EQ(wrong.Get(path).status, 401) << path;
  }
  EXPECT_EQ(anon.Get("/healthz").status, 200);
  EXPECT_EQ(reader.Get("/v1/sweeps").status, 200);
  EXPECT_EQ(reader.Get("/").status, 200);
  // HTTP Basic with the token as password (what a browser sends after its prompt); "x:r3ad-t0ken" in base64.
  EXPECT_EQ(anon.Get("/v1/sweeps", {{"Authorization", "Basic eDpyM2FkLXQwa2Vu"}}).status, 200);
  EXPECT_EQ(anon.Get("/v1/sweeps", {{"Authorization", "Basic eDpub3Bl"}}).status, 401);  // "x:nope"
  EXPECT_NE(anon.Get("/v1/sweeps").www_authenticate.find("Basic"), std::string::npos);
  // Writes keep their own tokens: submitting needs the submit token, not the reader's.
  EXPECT_EQ(submit.Post("/v1/sweeps", SmallSpec("guarded")).status, 202);
  EXPECT_EQ(reader.Post("/v1/sweeps", SmallSpec("guarded-2")).status, 401);
  EXPECT_NE(server.Log().find("reads=token"), std::string::npos) << server.Log();
}

TEST(ServerStartup, SaysReadsAreOpenOffLoopbackWithoutAReaderToken) {
  const std::string dir = MakeTempDir("reads_open");
  Process p({PRISM_SERVER_BIN, "--listen", "0.0.0.0:0", "--db", dir + "/a.db", "--port-file", dir + "/port"},
            {{"PRISM_SUBMIT_TOKEN", kSubmit}, {"PRISM_WORKER_TOKEN", kWorker}}, dir + "/a.log");
  ASSERT_TRUE(WaitFor([&] { return p.Log().find("event=listening") != std::string::npos; }, std::chrono::seconds(10))) << p.Log();
  EXPECT_NE(p.Log().find("event=reads_open"), std::string::npos) << p.Log();
  p.Signal(SIGTERM);
  EXPECT_EQ(p.WaitFor(std::chrono::seconds(10)), 0) << p.Log();
}

}  // namespace
}  // namespace prism::testing
