// Datasets (HDF5 round trip), the protocol's start/goal choice and the episode
// runner, on a fake point task (no physics engine needed).
#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <set>

#include "common/dataset/collect.h"
#include "common/dataset/episode_dataset.h"
#include "common/evaluation/evaluation.h"
#include "common/evaluation/protocol.h"
#include "tests/evaluation/fake_task.h"
#include "tests/testing/tiny_models.h"

namespace prism {
namespace {

using testing::PointExpert;
using testing::PointTask;

std::string TempPath(const std::string& name) { return (std::filesystem::temp_directory_path() / name).string(); }

// Writes `episodes` expert episodes of the point task with 10 x 10 images.
std::string WritePointDataset(const std::string& name, int episodes, uint64_t seed) {
  const std::string path = TempPath(name);
  auto w = EpisodeWriter::Create(path, 10, 2, 2, 2);
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  PointTask task;
  PointExpert expert;
  for (int e = 0; e < episodes; ++e) {
    Episode ep;
    EXPECT_TRUE(CollectEpisode(task, expert, seed, e, 10, 200, &ep).ok());
    EXPECT_TRUE((*w)->Append(ep).ok());
  }
  EXPECT_TRUE((*w)->Finish({{"task", "point"}, {"seed", static_cast<int64_t>(seed)}, {"note", "test"}}).ok());
  return path;
}

TEST(Collect, NoisyEpisodesAreASeededShare) {
  int noisy = 0;
  for (int e = 0; e < 400; ++e) {
    EXPECT_FALSE(IsNoisyEpisode(0, e, 0.0));
    EXPECT_TRUE(IsNoisyEpisode(0, e, 1.0));
    EXPECT_EQ(IsNoisyEpisode(3, e, 0.5), IsNoisyEpisode(3, e, 0.5));
    noisy += IsNoisyEpisode(3, e, 0.5);
  }
  EXPECT_GT(noisy, 150);  // ~Binomial(400, 0.5): 200 +- 10
  EXPECT_LT(noisy, 250);
  // A larger fraction keeps every episode a smaller one made noisy (the same uniform draw).
  for (int e = 0; e < 400; ++e)
    if (IsNoisyEpisode(3, e, 0.2)) {
      EXPECT_TRUE(IsNoisyEpisode(3, e, 0.6));
    }
  CollectOptions o;
  o.task = "pusht";
  o.out = TempPath("prism_noisy_bad.h5");
  o.noisy_fraction = 0.5;  // without --noisy-noise
  auto s = Collect(o);
  ASSERT_FALSE(s.ok());
  EXPECT_NE(s.status().message().find("--noisy-noise"), std::string::npos) << s.status().message();
}

TEST(Dataset, Hdf5RoundTrip) {
  PointTask task;
  PointExpert expert;
  Episode ep;
  ASSERT_TRUE(CollectEpisode(task, expert, 7, 0, 10, 200, &ep).ok());
  ASSERT_GT(ep.frames, 5);
  const std::string path = TempPath("prism_point_rt.h5");
  {
    auto w = EpisodeWriter::Create(path, 10, 2, 2, 2);
    ASSERT_TRUE(w.ok());
    ASSERT_TRUE((*w)->Append(ep).ok());
    ASSERT_TRUE((*w)->Append(ep).ok());
    EXPECT_FALSE(std::filesystem::exists(path));  // only the .tmp exists until Finish
    ASSERT_TRUE((*w)->Finish({{"task", "point"}, {"seed", 7}, {"expert_success_rate", 1.0}}).ok());
  }
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok()) << ds.status().ToString();
  EXPECT_EQ((*ds)->episodes(), 2);
  EXPECT_EQ((*ds)->frames(), 2 * ep.frames);
  EXPECT_EQ((*ds)->ep_offset()[1], ep.frames);
  EXPECT_EQ((*ds)->ep_len()[0], ep.frames);
  EXPECT_EQ((*ds)->EpisodeOfRow(0), 0);
  EXPECT_EQ((*ds)->EpisodeOfRow(ep.frames - 1), 0);
  EXPECT_EQ((*ds)->EpisodeOfRow(ep.frames), 1);
  EXPECT_EQ((*ds)->EpisodeOfRow(2 * ep.frames - 1), 1);
  EXPECT_EQ((*ds)->image_size(), 10);
  EXPECT_EQ((*ds)->task(), "point");
  EXPECT_EQ((*ds)->attributes()["seed"], 7);
  EXPECT_DOUBLE_EQ((*ds)->attributes()["expert_success_rate"].get<double>(), 1.0);
  // Every array comes back exactly; the last action of an episode is NaN.
  for (int t = 0; t < ep.frames; ++t) {
    const int64_t row = ep.frames + t;
    EXPECT_EQ((*ds)->SimState(row), TaskState(ep.sim_states.begin() + 2 * t, ep.sim_states.begin() + 2 * t + 2));
    EXPECT_EQ((*ds)->states()(row, 1), ep.states[2 * t + 1]);
    if (t + 1 < ep.frames) {
      EXPECT_EQ((*ds)->actions()(row, 0), ep.actions[2 * t]);
    }
  }
  EXPECT_TRUE(std::isnan((*ds)->actions()(ep.frames - 1, 0)));
  Image img;
  ASSERT_TRUE((*ds)->ReadImage(ep.frames + 3, &img).ok());
  EXPECT_TRUE(std::equal(img.rgb.begin(), img.rgb.end(), ep.pixels.begin() + 3 * 300));
  EXPECT_FALSE((*ds)->ReadPixels((*ds)->frames(), 1, img.rgb.data()).ok());
  std::filesystem::remove(path);
}

TEST(Dataset, AbandonedWriterLeavesNoFile) {
  const std::string path = TempPath("prism_point_abandoned.h5");
  {
    auto w = EpisodeWriter::Create(path, 10, 2, 2, 2);
    ASSERT_TRUE(w.ok());
    PointTask task;
    PointExpert expert;
    Episode ep;
    ASSERT_TRUE(CollectEpisode(task, expert, 1, 0, 10, 200, &ep).ok());
    ASSERT_TRUE((*w)->Append(ep).ok());
  }  // destroyed without Finish: an interrupted collection
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
}

TEST(Dataset, OpenRejectsMissingAndForeignFiles) {
  EXPECT_EQ(EpisodeDataset::Open("/nonexistent/x.h5").status().code(), StatusCode::kNotFound);
  const std::string path = TempPath("prism_not_hdf5.h5");
  { std::ofstream(path) << "not hdf5"; }
  auto ds = EpisodeDataset::Open(path);
  EXPECT_FALSE(ds.ok());
  std::filesystem::remove(path);
}

TEST(Protocol, StartGoalChoiceIsSeededAndValid) {
  const std::string path = WritePointDataset("prism_point_protocol.h5", 30, 3);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalProtocol p;
  p.goal_offset = 5;
  auto a = ChooseStartGoals(**ds, p, 0, 20), b = ChooseStartGoals(**ds, p, 0, 20), c = ChooseStartGoals(**ds, p, 1, 20);
  ASSERT_TRUE(a.ok() && b.ok() && c.ok()) << a.status().ToString();
  int same = 0;
  std::set<int64_t> rows;
  for (int i = 0; i < 20; ++i) {
    EXPECT_EQ((*a)[i].start_row, (*b)[i].start_row);
    same += (*a)[i].start_row == (*c)[i].start_row;
    const StartGoal& sg = (*a)[i];
    const int64_t off = (*ds)->ep_offset()[sg.episode], len = (*ds)->ep_len()[sg.episode];
    EXPECT_EQ(sg.goal_row, sg.start_row + 5);
    EXPECT_GE(sg.start_row, off);
    EXPECT_LE(sg.start_row - off, len - 5 - 1);  // the goal stays inside the episode
    rows.insert(sg.start_row);
  }
  EXPECT_EQ(rows.size(), 20u);  // without replacement
  EXPECT_LT(same, 5);           // another seed, other starts
  // N episodes are a prefix of N + k.
  auto longer = ChooseStartGoals(**ds, p, 0, 25);
  for (int i = 0; i < 20; ++i) EXPECT_EQ((*longer)[i].start_row, (*a)[i].start_row);
  EXPECT_FALSE(ChooseStartGoals(**ds, p, 0, 100000).ok());
  std::filesystem::remove(path);
}

TEST(Evaluation, OracleSolvesThePointTaskAndRecordsAreThreadIndependent) {
  const std::string path = WritePointDataset("prism_point_eval.h5", 20, 11);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalOptions o;
  o.task = "point";
  o.method = Method::kOracleMppi;
  o.planner.samples = 64;
  o.planner.iterations = 10;
  o.protocol.goal_offset = 5;
  o.protocol.budget = 30;
  o.episodes = 8;
  o.seed = 2;
  o.make_task = []() -> StatusOr<std::unique_ptr<Task>> { return std::unique_ptr<Task>(new PointTask()); };
  auto one = RunEvaluation(o, **ds, ModelBundle{});
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  EXPECT_GE(one->success_rate, 0.75) << one->ToJson().dump();
  for (const auto& r : one->records) {
    EXPECT_GE(r.plan_calls, 1);
    // The distance trace: one entry before each plan call and one at the end, which is final_distance; the first is
    // the start's distance, which a 5-step-ahead goal makes positive.
    ASSERT_EQ(r.distance_at_plan.size(), static_cast<size_t>(r.plan_calls + 1));
    EXPECT_EQ(r.distance_at_plan.back(), r.final_distance);
    EXPECT_GT(r.distance_at_plan.front(), 0.0);
    EXPECT_FALSE(r.ToJson().contains("distance_at_plan"));  // a diagnostic, not the wire form
    if (r.success) {
      EXPECT_EQ(r.steps, r.steps_to_success);  // latched: the episode ends at the first success
      EXPECT_LT(r.final_distance, 0.05);
    }
  }
  o.threads = 3;
  auto three = RunEvaluation(o, **ds, ModelBundle{});
  ASSERT_TRUE(three.ok());
  for (int i = 0; i < o.episodes; ++i) {
    EXPECT_EQ(one->records[i].success, three->records[i].success);
    EXPECT_EQ(one->records[i].steps, three->records[i].steps);
    EXPECT_EQ(one->records[i].final_distance, three->records[i].final_distance);
    EXPECT_EQ(one->records[i].distance_at_plan, three->records[i].distance_at_plan);
  }
  // A batch [4, 8) of the same seed gives the same records as episodes 4..7 of the full run.
  o.first_episode = 4;
  o.episodes = 4;
  auto batch = RunEvaluation(o, **ds, ModelBundle{});
  ASSERT_TRUE(batch.ok());
  for (int i = 0; i < 4; ++i) EXPECT_EQ(batch->records[i].final_distance, one->records[4 + i].final_distance);
  std::filesystem::remove(path);
}

TEST(Evaluation, OneCallMakesEachThreadsTaskOnceAndAnInterruptStopsTheNextEpisodes) {
  const std::string path = WritePointDataset("prism_point_interrupt.h5", 20, 11);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalOptions o;
  o.task = "point";
  o.method = Method::kOracleMppi;
  o.planner.samples = 16;
  o.planner.iterations = 2;
  o.protocol.goal_offset = 5;
  o.protocol.budget = 10;
  o.episodes = 6;
  std::atomic<int> made{0}, asked{0};
  o.make_task = [&]() -> StatusOr<std::unique_ptr<Task>> {
    ++made;
    return std::unique_ptr<Task>(new PointTask());
  };
  // A worker runs a whole job in one call: one task per thread, not one per episode.
  auto all = RunEvaluation(o, **ds, ModelBundle{});
  ASSERT_TRUE(all.ok()) << all.status().ToString();
  EXPECT_EQ(made.load(), 1);
  o.interrupt = [&] { return ++asked > 3; };  // three episodes start, then the stop flag is up
  auto stopped = RunEvaluation(o, **ds, ModelBundle{});
  EXPECT_EQ(stopped.status().code(), StatusCode::kUnavailable);
  EXPECT_NE(stopped.status().message().find("interrupted"), std::string::npos) << stopped.status().ToString();
  EXPECT_EQ(asked.load(), 4);  // asked before episodes 0..3; episode 3 and later never start
  o.interrupt = [] { return false; };
  o.threads = 2;
  made = 0;
  auto two = RunEvaluation(o, **ds, ModelBundle{});
  ASSERT_TRUE(two.ok());
  EXPECT_EQ(made.load(), 2);  // one per thread, not one per episode
  for (int i = 0; i < o.episodes; ++i) EXPECT_EQ(two->records[i].final_distance, all->records[i].final_distance);
  std::filesystem::remove(path);
}

TEST(Evaluation, OracleCemSolvesThePointTaskWithTheCemPlanner) {
  const std::string path = WritePointDataset("prism_point_eval_cem.h5", 20, 11);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalOptions o;
  o.task = "point";
  o.planner.samples = 64;
  o.planner.iterations = 10;
  o.protocol.goal_offset = 5;
  o.protocol.budget = 30;
  o.episodes = 8;
  o.seed = 2;
  o.make_task = []() -> StatusOr<std::unique_ptr<Task>> { return std::unique_ptr<Task>(new PointTask()); };
  o.method = Method::kOracleCem;
  auto cem = RunEvaluation(o, **ds, ModelBundle{});
  ASSERT_TRUE(cem.ok()) << cem.status().ToString();
  EXPECT_GE(cem->success_rate, 0.75) << cem->ToJson().dump();
  o.method = Method::kOracleMppi;
  auto mppi = RunEvaluation(o, **ds, ModelBundle{});
  ASSERT_TRUE(mppi.ok());
  // Same pairs, same noise keys, another update rule: the trajectories differ.
  bool differ = false;
  for (int i = 0; i < o.episodes; ++i) differ |= cem->records[i].final_distance != mppi->records[i].final_distance;
  EXPECT_TRUE(differ);
  std::filesystem::remove(path);
}

TEST(Evaluation, OracleEmbeddingCostIsTheEncodersDistanceOfTheTrueFinalFrame) {
  const WorldModel wm = MakeTinyModels(16, 1, 7).wm;  // 2-D actions, 16 px frames: the point task's
  PointTask task;
  task.Reset(3);
  const TaskState start = task.GetState();
  const float push[2] = {1, -1};
  for (int i = 0; i < 6; ++i) task.Step(push);
  const TaskState goal = task.GetState();
  Image goal_image, frame;
  ASSERT_TRUE(task.Render(16, &goal_image).ok());
  EncoderWorkspace ws;
  Eigen::VectorXf goal_z, z;
  ASSERT_TRUE(wm.Encode(goal_image, &ws, &goal_z).ok());

  const int steps = 4;
  Eigen::MatrixXf candidates = Eigen::MatrixXf::Random(2 * steps, 5);
  Eigen::VectorXf embedding_costs(5), state_costs(5);
  OracleCost embedding(task.Clone(), ActionScaler::Identity(2), &wm);
  embedding.Bind(start, goal, goal_z);
  embedding.Evaluate(candidates, embedding_costs);
  OracleCost state(task.Clone(), ActionScaler::Identity(2));
  state.Bind(start, goal);
  state.Evaluate(candidates, state_costs);
  for (int k = 0; k < 5; ++k) {
    PointTask sim;
    ASSERT_TRUE(sim.SetState(start).ok());
    for (int t = 0; t < steps; ++t) sim.Step(candidates.col(k).data() + 2 * t);
    ASSERT_TRUE(sim.Render(16, &frame).ok());
    ASSERT_TRUE(wm.Encode(frame, &ws, &z).ok());
    EXPECT_NEAR(embedding_costs[k], (z - goal_z).squaredNorm(), 1e-5f * (1 + embedding_costs[k])) << k;
    EXPECT_NEAR(state_costs[k], sim.Distance(goal), 1e-6) << k;
  }
  EXPECT_FALSE(embedding_costs.isApprox(state_costs));
}

TEST(Evaluation, OracleEmbeddingCostRunsEpisodesAndNamesItsErrors) {
  EXPECT_EQ(*ParseOracleCost("state"), OracleCostKind::kState);
  EXPECT_EQ(*ParseOracleCost("embedding"), OracleCostKind::kEmbedding);
  auto bad = ParseOracleCost("latent");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("state, embedding"), std::string::npos) << bad.status().message();

  auto wm = std::make_shared<const WorldModel>(MakeTinyModels(16, 1, 8).wm);
  PointTask task;
  PlannerConfig config;
  config.samples = 16;
  config.iterations = 2;
  auto none = OraclePolicy::Create(Method::kOracleCem, config, task, ActionScaler::Identity(2), OracleCostKind::kEmbedding);
  ASSERT_FALSE(none.ok());
  EXPECT_NE(none.status().message().find("needs a world model"), std::string::npos) << none.status().message();
  WorldModelConfig wide = wm->config();
  wide.action_dim = 3;
  const WorldModel wm3 = *WorldModel::Random(wide, 8);
  auto mismatch = OraclePolicy::Create(Method::kOracleCem, config, task, ActionScaler::Identity(2),
                                       OracleCostKind::kEmbedding, &wm3);
  ASSERT_FALSE(mismatch.ok());
  EXPECT_NE(mismatch.status().message().find("action_dim 3"), std::string::npos) << mismatch.status().message();
  auto p = OraclePolicy::Create(Method::kOracleCem, config, task, ActionScaler::Identity(2), OracleCostKind::kEmbedding,
                                wm.get());
  ASSERT_TRUE(p.ok()) << p.status().ToString();
  EXPECT_EQ((*p)->image_size(), 16);  // the runner renders the goal frame at the encoder's size
  auto q = OraclePolicy::Create(Method::kOracleCem, config, task, ActionScaler::Identity(2), OracleCostKind::kState,
                                wm.get());
  ASSERT_TRUE(q.ok());
  EXPECT_EQ((*q)->image_size(), 0);  // the state cost renders nothing
  ModelBundle models;
  models.world_model = wm;
  auto cem = MakePolicy(Method::kCem, config, models, task, ActionScaler::Identity(2), OracleCostKind::kEmbedding);
  ASSERT_FALSE(cem.ok());
  EXPECT_NE(cem.status().message().find("oracle's option"), std::string::npos) << cem.status().message();

  const std::string path = WritePointDataset("prism_point_eval_embedding.h5", 10, 12);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalOptions o;
  o.task = "point";
  o.method = Method::kOracleCem;
  o.oracle_cost = OracleCostKind::kEmbedding;
  o.planner = config;
  o.protocol.goal_offset = 5;
  o.protocol.budget = 12;
  o.episodes = 4;
  o.seed = 3;
  o.make_task = []() -> StatusOr<std::unique_ptr<Task>> { return std::unique_ptr<Task>(new PointTask()); };
  EXPECT_FALSE(RunEvaluation(o, **ds, ModelBundle{}).ok());  // no world model: named, not a crash
  auto one = RunEvaluation(o, **ds, models);
  ASSERT_TRUE(one.ok()) << one.status().ToString();
  o.threads = 2;
  auto two = RunEvaluation(o, **ds, models);
  ASSERT_TRUE(two.ok());
  o.oracle_cost = OracleCostKind::kState;
  auto by_state = RunEvaluation(o, **ds, models);
  ASSERT_TRUE(by_state.ok());
  bool differ = false;
  for (int i = 0; i < o.episodes; ++i) {
    EXPECT_EQ(one->records[i].final_distance, two->records[i].final_distance) << i;
    differ |= one->records[i].final_distance != by_state->records[i].final_distance;
  }
  EXPECT_TRUE(differ);  // the cost is what the planner ranks by
  std::filesystem::remove(path);
}

TEST(Evaluation, WorldModelMethodsNeedModels) {
  const std::string path = WritePointDataset("prism_point_nomodels.h5", 5, 1);
  auto ds = EpisodeDataset::Open(path);
  EvalOptions o;
  o.task = "point";
  o.method = Method::kPrismMppi;
  o.episodes = 1;
  o.protocol.goal_offset = 3;
  o.make_task = []() -> StatusOr<std::unique_ptr<Task>> { return std::unique_ptr<Task>(new PointTask()); };
  auto r = RunEvaluation(o, **ds, ModelBundle{});
  EXPECT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("needs models"), std::string::npos);
  o.task = "pusht";  // the dataset says "point"
  EXPECT_FALSE(RunEvaluation(o, **ds, ModelBundle{}).ok());
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace prism
