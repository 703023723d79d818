// End to end and faults: a real prism-server, real prism-worker processes and
// a real SQLite file on loopback, running oracle_mppi on pusht with tiny
// planner settings on a tiny evaluation set made here with Collect(). Results
// are checked episode by episode against a direct in-process RunEvaluation.
#include <gtest/gtest.h>
#include <hdf5.h>
#include <sqlite3.h>

#include <algorithm>
#include <filesystem>
#include <map>
#include <set>
#include <tuple>

#include "common/contract/model_ref.h"
#include "common/dataset/collect.h"
#include "common/evaluation/evaluation.h"
#include "common/nn/model_bundle.h"
#include "common/nn/world_model.h"
#include "common/tasks/task.h"
#include "tests/server/harness.h"
#include "tests/testing/tiny_models.h"

namespace prism::testing {
namespace {

constexpr int kEvalEpisodes = 3;
constexpr uint64_t kEvalSeed = 11;
constexpr int kImageSize = 16;

class EndToEnd : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    auto task = MakeTask("pusht");
    if (!task.ok()) {
      skip_reason_ = "pusht is not available in this build: " + task.status().ToString();
      return;
    }
    data_dir_ = MakeTempDir("e2e_data");
    CollectOptions c;
    c.task = "pusht";
    c.episodes = kEvalEpisodes;
    c.seed = kEvalSeed;
    c.image_size = kImageSize;
    c.out = data_dir_ + "/pusht-eval.h5";
    c.progress = false;
    auto s = Collect(c);
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    auto d = EpisodeDataset::Open(c.out);
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    data_ = std::move(*d);
  }
  static void TearDownTestSuite() { data_.reset(); }
  void SetUp() override {
    if (!skip_reason_.empty()) GTEST_SKIP() << skip_reason_;
    ASSERT_TRUE(data_);
    dir_ = MakeTempDir("e2e");
  }

  std::vector<std::string> WorkerFlags(int threads) const {
    return {"--data-dir", data_dir_, "--eval-episodes", std::to_string(kEvalEpisodes), "--eval-seed", std::to_string(kEvalSeed),
            "--eval-image-size", std::to_string(kImageSize), "--threads", std::to_string(threads)};
  }

  // Checks that the sweep's stored episodes are exactly those of direct runs, one record each.
  void ExpectMatchesDirectRun(Http& http, int64_t sweep, int expected_episodes) {
    const json episodes = http.Get("/v1/sweeps/" + std::to_string(sweep) + "/episodes").Json()["episodes"];
    ASSERT_EQ(static_cast<int>(episodes.size()), expected_episodes);
    const json jobs = http.Get("/v1/sweeps/" + std::to_string(sweep) + "/jobs").Json()["jobs"];
    // One direct run per (K, seed), over all of that seed's episodes, with the job's planner config.
    std::map<std::pair<int, int64_t>, json> planner_of;
    std::map<std::pair<int, int64_t>, int> count_of;
    json any_job_spec;
    for (const auto& e : episodes) {
      const auto key = std::make_pair(e["K"].get<int>(), e["seed"].get<int64_t>());
      count_of[key] = std::max(count_of[key], e["episode"].get<int>() + 1);
    }
    std::set<std::tuple<int, int64_t, int>> seen;
    for (const auto& [key, count] : count_of) {
      EvalOptions o;
      o.task = "pusht";
      o.method = Method::kOracleMppi;
      ASSERT_TRUE(o.planner.ApplyJson(json{{"iterations", 2}, {"samples", key.first}}).ok());
      o.seed = key.second;
      o.first_episode = 0;
      o.episodes = count;
      o.threads = 1;
      o.progress = false;
      auto direct = RunEvaluation(o, *data_, ModelBundle{});
      ASSERT_TRUE(direct.ok()) << direct.status().ToString();
      for (const auto& e : episodes) {
        if (e["K"] != key.first || e["seed"] != key.second) continue;
        const int i = e["episode"];
        ASSERT_TRUE(seen.insert({key.first, key.second, i}).second) << "episode stored twice: " << e.dump();
        const EpisodeRecord& d = direct->records[i];
        const json& r = e["record"];
        EXPECT_EQ(r["episode"], d.episode);
        EXPECT_EQ(r["start_row"], d.start_row);
        EXPECT_EQ(r["goal_row"], d.goal_row);
        EXPECT_EQ(e["success"], d.success) << e.dump();
        EXPECT_EQ(e["steps"], d.steps);
        EXPECT_EQ(e["plan_calls"], d.plan_calls);
        EXPECT_EQ(e["final_distance"].get<double>(), d.final_distance);
      }
    }
  }

  static inline std::string skip_reason_, data_dir_;
  static inline std::unique_ptr<EpisodeDataset> data_;
  std::string dir_;
};

json Sweep(const std::string& name, json ks, json seeds, int episodes, int batch) {
  return {{"name", name},
          {"grid", {{"task", "pusht"}, {"method", "oracle_mppi"}, {"K", ks}, {"seed", seeds}}},
          {"episodes", episodes},
          {"batch", batch},
          {"planner", {{"iterations", 2}}}};
}

TEST_F(EndToEnd, TwoWorkersMatchADirectRun) {
  ServerProcess server(dir_, {"--lease-seconds", "10"});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http http(server.url());
  Response sub = http.Post("/v1/sweeps", Sweep("e2e", {8, 16}, {0, 1}, 4, 2));
  ASSERT_EQ(sub.status, 202) << sub.body;
  const int64_t id = sub.Json()["id"];
  EXPECT_EQ(sub.Json()["jobs"], 8);
  // Two workers for certain (started together, one could take every small job): the first (two episode
  // threads) runs one job and exits, the second (one thread) runs the rest.
  auto w1 = StartWorker(server.url(), dir_, "w1", [this] {
    auto f = WorkerFlags(2);
    f.push_back("--once");
    return f;
  }());
  EXPECT_EQ(w1->WaitFor(std::chrono::seconds(60)), 0) << w1->Log();
  auto w2 = StartWorker(server.url(), dir_, "w2", WorkerFlags(1));
  const json done = WaitForSweep(http, id, std::chrono::seconds(120));
  ASSERT_EQ(done.value("status", ""), "succeeded") << done.dump() << "\n" << w1->Log() << w2->Log();
  ExpectMatchesDirectRun(http, id, 16);
  const json results = http.Get("/v1/sweeps/" + std::to_string(id) + "/results?baseline=oracle_mppi").Json();
  ASSERT_EQ(results["cells"].size(), 2u);
  for (const auto& c : results["cells"]) {
    EXPECT_EQ(c["episodes"], 8);
    EXPECT_EQ(c["seeds"], 2);
    EXPECT_GE(c["mean"].get<double>(), 0.0);
    EXPECT_LE(c["mean"].get<double>(), 1.0);
    EXPECT_GT(c["median_ms_per_plan"].get<double>(), 0.0);
  }
  Response table = http.Get("/v1/sweeps/" + std::to_string(id) + "/results?format=text");
  EXPECT_EQ(table.status, 200);
  EXPECT_NE(table.body.find("oracle_mppi"), std::string::npos) << table.body;
  // Both workers took part (w1 one job, w2 the other seven), and w2 stops cleanly on SIGTERM.
  const json jobs = http.Get("/v1/sweeps/" + std::to_string(id) + "/jobs").Json()["jobs"];
  std::map<std::string, int> jobs_of;
  for (const auto& j : jobs) ++jobs_of[j["worker"].get<std::string>()];
  EXPECT_EQ(jobs_of, (std::map<std::string, int>{{"w1", 1}, {"w2", 7}}));
  w2->Signal(SIGTERM);
  EXPECT_EQ(w2->WaitFor(std::chrono::seconds(20)), 0) << w2->Log();
}

TEST_F(EndToEnd, KilledWorkersJobIsReleasedAndFinishedByAnother) {
  ServerProcess server(dir_, {"--lease-seconds", "1", "--backoff-seconds", "0.1"});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http http(server.url());
  const int64_t id = http.Post("/v1/sweeps", Sweep("kill-worker", 8, 5, 3, 3)).Json()["id"];
  // Worker A claims the job and stalls inside it (heartbeating), then dies by SIGKILL.
  auto a = StartWorker(server.url(), dir_, "A", [&] {
    auto f = WorkerFlags(1);
    f.insert(f.end(), {"--test-delay-ms", "600000"});
    return f;
  }());
  ASSERT_TRUE(WaitFor(
      [&] {
        const json jobs = http.Get("/v1/sweeps/" + std::to_string(id) + "/jobs").Json()["jobs"];
        return jobs.size() == 1 && jobs[0]["state"] == "running" && jobs[0]["worker"] == "A";
      },
      std::chrono::seconds(20)))
      << a->Log();
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));  // A keeps its lease by heartbeating
  EXPECT_EQ(http.Get("/v1/sweeps/" + std::to_string(id) + "/jobs").Json()["jobs"][0]["attempts"], 1);
  a->Signal(SIGKILL);
  a->Wait();
  auto b = StartWorker(server.url(), dir_, "B", WorkerFlags(2));
  const json done = WaitForSweep(http, id, std::chrono::seconds(60));
  ASSERT_EQ(done.value("status", ""), "succeeded") << done.dump() << b->Log();
  const json jobs = http.Get("/v1/sweeps/" + std::to_string(id) + "/jobs").Json()["jobs"];
  EXPECT_EQ(jobs[0]["attempts"], 2);
  EXPECT_EQ(jobs[0]["worker"], "B");
  EXPECT_NE(jobs[0]["errors"].dump().find("lease expired"), std::string::npos);
  ExpectMatchesDirectRun(http, id, 3);
}

TEST_F(EndToEnd, SigtermMidJobReleasesTheLease) {
  ServerProcess server(dir_, {"--lease-seconds", "30"});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http http(server.url());
  const int64_t id = http.Post("/v1/sweeps", Sweep("sigterm", 8, 3, 2, 2)).Json()["id"];
  const std::string jobs_path = std::string("/v1/sweeps/").append(std::to_string(id)).append("/jobs");
  auto a = StartWorker(server.url(), dir_, "A", [&] {
    auto f = WorkerFlags(1);
    f.insert(f.end(), {"--test-delay-ms", "600000"});
    return f;
  }());
  ASSERT_TRUE(WaitFor([&] { return http.Get(jobs_path).Json()["jobs"][0]["state"] == "running"; }, std::chrono::seconds(20)));
  a->Signal(SIGTERM);
  EXPECT_EQ(a->WaitFor(std::chrono::seconds(10)), 0) << a->Log();
  const json job = http.Get(jobs_path).Json()["jobs"][0];
  EXPECT_EQ(job["state"], "queued");  // straight back to the queue, long before the 30 s lease ends
  EXPECT_EQ(job["attempts"], 0);
  auto b = StartWorker(server.url(), dir_, "B", WorkerFlags(1));
  EXPECT_EQ(WaitForSweep(http, id, std::chrono::seconds(60)).value("status", ""), "succeeded") << b->Log();
  ExpectMatchesDirectRun(http, id, 2);
}

TEST_F(EndToEnd, ServerKilledMidSweepLosesNothing) {
  auto server = std::make_unique<ServerProcess>(dir_, std::vector<std::string>{"--lease-seconds", "3"});
  ASSERT_TRUE(server->ready()) << server->Log();
  const int port = server->port();
  const std::string url = server->url();
  int64_t id = 0;
  {
    Http http(url);
    id = http.Post("/v1/sweeps", Sweep("kill-server", 8, {0, 1, 2}, 2, 1)).Json()["id"];
  }
  auto w = StartWorker(url, dir_, "w", [&] {
    auto f = WorkerFlags(1);
    f.insert(f.end(), {"--test-delay-ms", "250"});
    return f;
  }());
  ASSERT_TRUE(WaitFor(
      [&] {
        Http http(url);
        const json s = http.Get("/v1/sweeps/" + std::to_string(id)).Json();
        return s.is_object() && s["jobs_by_state"]["succeeded"].get<int>() >= 2;
      },
      std::chrono::seconds(60)))
      << w->Log();
  server->process().Signal(SIGKILL);
  server->process().Wait();
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  server = std::make_unique<ServerProcess>(dir_, std::vector<std::string>{"--lease-seconds", "3"}, std::map<std::string, std::string>{}, port);
  ASSERT_TRUE(server->ready()) << server->Log();
  Http http(url);
  const json done = WaitForSweep(http, id, std::chrono::seconds(90));
  ASSERT_EQ(done.value("status", ""), "succeeded") << done.dump() << w->Log();
  ExpectMatchesDirectRun(http, id, 6);
  w->Signal(SIGTERM);
  EXPECT_EQ(w->WaitFor(std::chrono::seconds(20)), 0);
}

// Writes a tiny random pusht world model (an identity action scaler) as model set <root>/<name>; returns the set
// digest the workers should report.
std::string WriteModelSet(const std::string& root, const std::string& name, uint64_t seed) {
  WorldModel wm = MakeTinyModels(kImageSize, 3, seed).wm;
  wm.set_scaler(ActionScaler::Identity(2));
  std::filesystem::create_directories(root + "/" + name);
  EXPECT_TRUE(wm.Save(root + "/" + name + "/wm.safetensors").ok());
  auto d = contract::DigestModelSet(root + "/" + name);
  EXPECT_TRUE(d.ok());
  return d.ok() ? d->sha256 : "";
}

json ModelSweep(const std::string& name, const json& models, int episodes) {
  return {{"name", name},
          {"grid", {{"task", "pusht"}, {"method", "mppi"}, {"K", 8}, {"seed", 0}}},
          {"episodes", episodes},
          {"batch", 1},
          {"max_attempts", 1},
          {"planner", {{"iterations", 1}}},
          {"models", {{"pusht", models}}}};
}

// Sweeps name model sets; workers report the digests of the weights they ran, refuse a pin their files do not
// match, and a cell whose episodes ran on two different files is flagged.
TEST_F(EndToEnd, ModelSetsAreNamedDigestedPinnedAndMixingIsFlagged) {
  const std::string root_a = dir_ + "/models-a", root_b = dir_ + "/models-b";
  const std::string digest_a = WriteModelSet(root_a, "tiny", 1), digest_b = WriteModelSet(root_b, "tiny", 2);
  ASSERT_NE(digest_a, digest_b);
  ServerProcess server(dir_, {"--lease-seconds", "10"});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http http(server.url());
  auto flags = [&](const std::string& root, std::vector<std::string> more) {
    auto f = WorkerFlags(1);
    f.insert(f.end(), {"--models-dir", root});
    f.insert(f.end(), more.begin(), more.end());
    return f;
  };
  const std::string sweeps = "/v1/sweeps/";

  // Named, then pinned by the right digest: both run, and every job reports the digest.
  auto a = StartWorker(server.url(), dir_, "A", flags(root_a, {}));
  const int64_t named = http.Post("/v1/sweeps", ModelSweep("named", "tiny", 2)).Json()["id"];
  const int64_t pinned = http.Post("/v1/sweeps", ModelSweep("pinned", {{"name", "tiny"}, {"sha256", digest_a}}, 1)).Json()["id"];
  const int64_t wrong = http.Post("/v1/sweeps", ModelSweep("wrong-pin", {{"name", "tiny"}, {"sha256", digest_b}}, 1)).Json()["id"];
  const int64_t missing = http.Post("/v1/sweeps", ModelSweep("missing", "nothere", 1)).Json()["id"];
  for (int64_t id : {named, pinned})
    ASSERT_EQ(WaitForSweep(http, id, std::chrono::seconds(60)).value("status", ""), "succeeded") << a->Log();
  const json summary = http.Get(sweeps + std::to_string(named)).Json();
  ASSERT_EQ(summary["model_digests"].size(), 1u) << summary.dump();
  EXPECT_EQ(summary["model_digests"][0], json({{"task", "pusht"}, {"name", "tiny"}, {"sha256", digest_a}, {"jobs", 2}}));
  const json cell = http.Get(sweeps + std::to_string(named) + "/results").Json()["cells"][0];
  EXPECT_EQ(cell["models_sha256"], json::array({digest_a})) << cell.dump();
  EXPECT_EQ(cell["mixed_weights"], false);
  // Kept in a variable: a range-for over a member of the temporary Json() would read freed memory.
  const json named_episodes = http.Get(sweeps + std::to_string(named) + "/episodes").Json()["episodes"];
  ASSERT_EQ(named_episodes.size(), 2u);
  for (const auto& e : named_episodes) EXPECT_EQ(e["models_sha256"], digest_a);

  // A pin the worker's files do not match, and a set the worker does not have: the job fails, saying why.
  for (const auto& [id, why] : {std::pair{wrong, std::string("but the sweep pins " + digest_b)}, std::pair{missing, std::string("does not exist")}}) {
    ASSERT_EQ(WaitForSweep(http, id, std::chrono::seconds(60)).value("status", ""), "failed") << a->Log();
    const json job = http.Get(sweeps + std::to_string(id) + "/jobs").Json()["jobs"][0];
    EXPECT_EQ(job["state"], "dead");
    EXPECT_NE(job["last_error"].get<std::string>().find(why), std::string::npos) << job.dump();
  }
  a->Signal(SIGTERM);
  EXPECT_EQ(a->WaitFor(std::chrono::seconds(20)), 0) << a->Log();

  // One cell, two workers whose "tiny" differ: the first runs one job and exits, the second the other.
  const int64_t mixed = http.Post("/v1/sweeps", ModelSweep("mixed", "tiny", 2)).Json()["id"];
  auto first = StartWorker(server.url(), dir_, "A1", flags(root_a, {"--once"}));
  EXPECT_EQ(first->WaitFor(std::chrono::seconds(60)), 0) << first->Log();
  auto second = StartWorker(server.url(), dir_, "B", flags(root_b, {}));
  ASSERT_EQ(WaitForSweep(http, mixed, std::chrono::seconds(60)).value("status", ""), "succeeded") << second->Log();
  const json mixed_cell = http.Get(sweeps + std::to_string(mixed) + "/results").Json()["cells"][0];
  EXPECT_EQ(mixed_cell["mixed_weights"], true) << mixed_cell.dump();
  std::vector<std::string> both = {digest_a, digest_b};
  std::sort(both.begin(), both.end());
  EXPECT_EQ(mixed_cell["models_sha256"], json(both));
  EXPECT_NE(http.Get(sweeps + std::to_string(mixed) + "/results?format=text").body.find("different weights"), std::string::npos);
  EXPECT_EQ(http.Get(sweeps + std::to_string(mixed)).Json()["model_digests"].size(), 2u);
  second->Signal(SIGTERM);
  EXPECT_EQ(second->WaitFor(std::chrono::seconds(20)), 0) << second->Log();
}

// A copy of the evaluation set in `dst_dir` whose stored frames are inverted: no re-render gives these bytes, so
// only an episode that reads the stored frames sees them.
std::string WriteInvertedCopy(const std::string& src_dir, const std::string& dst_dir) {
  std::filesystem::create_directories(dst_dir);
  const std::string dst = dst_dir + "/pusht-eval.h5";
  std::filesystem::copy_file(src_dir + "/pusht-eval.h5", dst, std::filesystem::copy_options::overwrite_existing);
  const hid_t f = H5Fopen(dst.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  const hid_t d = H5Dopen2(f, "pixels", H5P_DEFAULT);
  const hid_t space = H5Dget_space(d);
  std::vector<uint8_t> px(static_cast<size_t>(H5Sget_simple_extent_npoints(space)));
  EXPECT_GE(H5Dread(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, px.data()), 0);
  for (auto& b : px) b = static_cast<uint8_t>(255 - b);
  EXPECT_GE(H5Dwrite(d, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, px.data()), 0);
  H5Sclose(space);
  H5Dclose(d);
  H5Fclose(f);
  return dst;
}

// The reference protocol's stored frames (goal and first observation read from the evaluation set, whose frames are
// the model's size) on two workers, one with two episode threads: the stored episodes are exactly a direct run's,
// and the frames they read are the set's (inverted here, so a re-render would give other episodes).
TEST_F(EndToEnd, StoredFramesOnTwoWorkersMatchADirectRun) {
  const std::string root = dir_ + "/models", inverted_dir = dir_ + "/inverted-data";
  WriteModelSet(root, "tiny", 3);
  auto inverted = EpisodeDataset::Open(WriteInvertedCopy(data_dir_, inverted_dir));
  ASSERT_TRUE(inverted.ok()) << inverted.status().ToString();
  ServerProcess server(dir_, {"--lease-seconds", "10"});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http http(server.url());
  auto flags = [&](int threads, std::vector<std::string> more) {
    auto f = WorkerFlags(threads);
    f[1] = inverted_dir;  // --data-dir
    f.insert(f.end(), {"--models-dir", root});
    f.insert(f.end(), more.begin(), more.end());
    return f;
  };
  json spec = ModelSweep("stored-frames", "tiny", 4);
  spec["grid"]["seed"] = {0, 1};
  spec["protocol"] = {{"stored_frames", true}};
  Response sub = http.Post("/v1/sweeps", spec);
  ASSERT_EQ(sub.status, 202) << sub.body;
  const int64_t id = sub.Json()["id"];
  // Two workers for certain: the first runs one job and exits, the second (two episode threads) the rest.
  auto w1 = StartWorker(server.url(), dir_, "w1", flags(1, {"--once"}));
  EXPECT_EQ(w1->WaitFor(std::chrono::seconds(60)), 0) << w1->Log();
  auto w2 = StartWorker(server.url(), dir_, "w2", flags(2, {}));
  ASSERT_EQ(WaitForSweep(http, id, std::chrono::seconds(120)).value("status", ""), "succeeded") << w1->Log() << w2->Log();
  const json episodes = http.Get("/v1/sweeps/" + std::to_string(id) + "/episodes").Json()["episodes"];
  ASSERT_EQ(episodes.size(), 8u);
  auto models = ModelBundle::LoadFor(root + "/tiny", Method::kMppi);
  ASSERT_TRUE(models.ok()) << models.status().ToString();
  int differ_from_rerendered = 0;
  for (int64_t seed : {0, 1}) {
    EvalOptions o;
    o.task = "pusht";
    o.method = Method::kMppi;
    ASSERT_TRUE(o.planner.ApplyJson(json{{"iterations", 1}, {"samples", 8}}).ok());
    o.protocol.stored_frames = true;
    o.seed = seed;
    o.episodes = 4;
    o.threads = 1;
    o.progress = false;
    auto direct = RunEvaluation(o, **inverted, *models);
    ASSERT_TRUE(direct.ok()) << direct.status().ToString();
    o.protocol.stored_frames = false;
    auto rerendered = RunEvaluation(o, **inverted, *models);
    ASSERT_TRUE(rerendered.ok()) << rerendered.status().ToString();
    for (const auto& e : episodes) {
      if (e["seed"] != seed) continue;
      const int i = e["episode"].get<int>();
      const EpisodeRecord& d = direct->records[i];
      EXPECT_EQ(e["success"], d.success) << e.dump();
      EXPECT_EQ(e["steps"], d.steps);
      EXPECT_EQ(e["plan_calls"], d.plan_calls);
      EXPECT_EQ(e["final_distance"].get<double>(), d.final_distance) << e.dump();
      differ_from_rerendered += e["final_distance"].get<double>() != rerendered->records[i].final_distance;
    }
  }
  EXPECT_GT(differ_from_rerendered, 0) << "the stored (inverted) frames changed no episode";
  const json jobs = http.Get("/v1/sweeps/" + std::to_string(id) + "/jobs").Json()["jobs"];
  std::map<std::string, int> jobs_of;
  for (const auto& j : jobs) ++jobs_of[j["worker"].get<std::string>()];
  EXPECT_EQ(jobs_of, (std::map<std::string, int>{{"w1", 1}, {"w2", 7}}));
  w2->Signal(SIGTERM);
  EXPECT_EQ(w2->WaitFor(std::chrono::seconds(20)), 0) << w2->Log();
}

// A payload that does not parse fails its job with the parser's message, and the worker lives on.
TEST_F(EndToEnd, AnUnparsablePayloadFailsItsJobAndTheWorkerGoesOn) {
  ServerProcess server(dir_, {"--lease-seconds", "10", "--backoff-seconds", "0"});
  ASSERT_TRUE(server.ready()) << server.Log();
  Http http(server.url());
  const int64_t id = http.Post("/v1/sweeps", Sweep("bad-payload", 8, 0, 1, 1)).Json()["id"];
  // Corrupt the stored payload the way a hand-edited database or an older server might.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open((dir_ + "/prism.db").c_str(), &db), SQLITE_OK);
    sqlite3_busy_timeout(db, 5000);
    const std::string sql = "UPDATE jobs SET payload = json_set(payload, '$.seed', 'seven') WHERE sweep_id = " + std::to_string(id);
    EXPECT_EQ(sqlite3_exec(db, sql.c_str(), nullptr, nullptr, nullptr), SQLITE_OK) << sqlite3_errmsg(db);
    sqlite3_close(db);
  }
  const int64_t good = http.Post("/v1/sweeps", Sweep("good-after-bad", 8, 0, 1, 1)).Json()["id"];
  auto w = StartWorker(server.url(), dir_, "w", WorkerFlags(1));
  ASSERT_EQ(WaitForSweep(http, id, std::chrono::seconds(60)).value("status", ""), "failed") << w->Log();
  const json job = http.Get("/v1/sweeps/" + std::to_string(id) + "/jobs").Json()["jobs"][0];
  EXPECT_NE(job["last_error"].get<std::string>().find("job.seed must be an integer"), std::string::npos) << job.dump();
  EXPECT_EQ(WaitForSweep(http, good, std::chrono::seconds(60)).value("status", ""), "succeeded") << w->Log();
  EXPECT_TRUE(w->Running());
  w->Signal(SIGTERM);
  EXPECT_EQ(w->WaitFor(std::chrono::seconds(20)), 0) << w->Log();
}

}  // namespace
}  // namespace prism::testing
