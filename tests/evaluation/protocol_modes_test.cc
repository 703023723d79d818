// The evaluation protocol's switches (common/contract/eval_protocol.h), each on its own: stored
// frames, the substep after setting a state, the planner settings a protocol implies, the history
// the predictor sees, the shifted warm start, and which set the pairs come from.
#include <gtest/gtest.h>

#include <filesystem>

#include "common/dataset/collect.h"
#include "common/dataset/episode_dataset.h"
#include "common/evaluation/evaluation.h"
#include "common/evaluation/protocol.h"
#include "common/planning/prior_fusion.h"
#include "common/policy/latent_policy.h"
#include "tests/evaluation/fake_task.h"
#include "tests/testing/tiny_models.h"

namespace prism {
namespace {

using testing::PointExpert;
using testing::PointTask;

// Point-task episodes whose stored pixels are a marker pattern no render produces, so a stored
// frame and a re-rendered one can be told apart.
std::string WriteMarkedDataset(const std::string& name, int episodes) {
  const std::string path = (std::filesystem::temp_directory_path() / name).string();
  auto w = EpisodeWriter::Create(path, 10, 2, 2, 2);
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  PointTask task;
  PointExpert expert;
  int64_t row = 0;
  for (int e = 0; e < episodes; ++e) {
    Episode ep;
    EXPECT_TRUE(CollectEpisode(task, expert, 5, e, 10, 200, &ep).ok());
    const size_t frame_bytes = 10 * 10 * 3;
    for (int f = 0; f < ep.frames; ++f, ++row)
      for (size_t b = 0; b < frame_bytes; ++b) ep.pixels[f * frame_bytes + b] = static_cast<uint8_t>((row * 7 + b) % 251);
    EXPECT_TRUE((*w)->Append(ep).ok());
  }
  EXPECT_TRUE((*w)->Finish({{"task", "point"}, {"seed", 5}}).ok());
  return path;
}

// Keeps what the runner gives it: the goal image and the observations.
class RecordingPolicy final : public Policy {
 public:
  int image_size() const override { return 10; }
  Status Begin(const EpisodeGoal& goal, uint64_t) override {
    goal_ = goal.image;
    return Status::Ok();
  }
  Status Observe(const Image& o) override {
    seen.push_back(o);
    return Status::Ok();
  }
  Status Act(const Task&, int, Eigen::MatrixXf* actions, ActStats*) override {
    *actions = Eigen::MatrixXf::Zero(2, 1);
    return Status::Ok();
  }
  Image goal_;
  std::vector<Image> seen;
};

// Records the order of Observe and Act calls: "O" and "A".
class EventPolicy final : public Policy {
 public:
  EventPolicy(int every, int read, int chunk) : every_(every), read_(read), chunk_(chunk) {}
  int image_size() const override { return 10; }
  int observe_every() const override { return every_; }
  int observations_read() const override { return read_; }
  Status Begin(const EpisodeGoal&, uint64_t) override { return Status::Ok(); }
  Status Observe(const Image&) override {
    events += "O";
    return Status::Ok();
  }
  Status Act(const Task&, int, Eigen::MatrixXf* actions, ActStats*) override {
    events += "A";
    *actions = Eigen::MatrixXf::Zero(2, chunk_);
    return Status::Ok();
  }
  std::string events;

 private:
  int every_, read_, chunk_;
};

TEST(EpisodeRunner, RendersOnlyTheObservationsTheNextActReads) {
  const std::string path = WriteMarkedDataset("prism_observe_window.h5", 4);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalProtocol p;  // budget 50; zero actions never reach the goal, so every episode runs all 50 steps
  p.goal_offset = 3;  // the point task's expert episodes are short
  auto pairs = ChooseStartGoals(**ds, p, 0, 1);
  ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
  struct Case {
    int every, read, chunk;
    std::string want;
  };
  // every 5, chunks of 25: Acts at 0 and 25. Reading 3: the observations at 15, 20, 25 before the second Act, none
  // after it (the next Act, at 50, is past the budget). Reading all: every 5 steps up to the last Act.
  for (const Case& c : {Case{5, 3, 25, "OAOOOA"}, Case{5, 1, 25, "OAOA"},
                        Case{5, std::numeric_limits<int>::max(), 25, "OAOOOOOA"}, Case{8, 1, 8, "OAOAOAOAOAOAOA"},
                        Case{5, 3, 5, "OAOAOAOAOAOAOAOAOAOA"}}) {
    PointTask task;
    EventPolicy policy(c.every, c.read, c.chunk);
    EpisodeRecord r;
    ASSERT_TRUE(RunEpisode(task, policy, **ds, (*pairs)[0], p, 9, &r).ok());
    ASSERT_EQ(r.steps, 50);
    EXPECT_EQ(policy.events, c.want) << "every " << c.every << " read " << c.read << " chunk " << c.chunk;
  }
  std::filesystem::remove(path);
}

// A world-model policy whose observations_read() is left at "every observation": the episodes it runs must be the
// ones the policy runs with the runner skipping what it does not read.
class ReadsEverything final : public Policy {
 public:
  explicit ReadsEverything(Policy* p) : p_(p) {}
  int image_size() const override { return p_->image_size(); }
  int observe_every() const override { return p_->observe_every(); }
  Status Begin(const EpisodeGoal& g, uint64_t k) override { return p_->Begin(g, k); }
  Status Observe(const Image& o) override { return p_->Observe(o); }
  Status Act(const Task& t, int i, Eigen::MatrixXf* a, ActStats* s) override { return p_->Act(t, i, a, s); }

 private:
  Policy* p_;
};

TEST(ProtocolSwitches, StoredFramesGiveTheDatasetsBytesAndHeldoutReRenders) {
  const std::string path = WriteMarkedDataset("prism_protocol_frames.h5", 4);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok()) << ds.status().ToString();
  EvalProtocol p;
  p.goal_offset = 3;
  p.budget = 3;
  auto pairs = ChooseStartGoals(**ds, p, 0, 2);
  ASSERT_TRUE(pairs.ok());
  for (bool stored : {true, false}) {
    p.stored_frames = stored;
    PointTask task;
    RecordingPolicy policy;
    EpisodeRecord r;
    const StartGoal& sg = (*pairs)[1];
    ASSERT_TRUE(RunEpisode(task, policy, **ds, sg, p, 9, &r).ok());
    Image goal_stored, start_stored, goal_rendered;
    ASSERT_TRUE((*ds)->ReadImage(sg.goal_row, &goal_stored).ok());
    ASSERT_TRUE((*ds)->ReadImage(sg.start_row, &start_stored).ok());
    ASSERT_TRUE(task.SetState((*ds)->SimState(sg.goal_row)).ok());
    ASSERT_TRUE(task.Render(10, &goal_rendered).ok());
    ASSERT_EQ(policy.seen.size(), 3u);
    if (stored) {
      EXPECT_EQ(policy.goal_.rgb, goal_stored.rgb);
      EXPECT_EQ(policy.seen[0].rgb, start_stored.rgb);  // the first observation is the stored frame
      EXPECT_NE(policy.seen[1].rgb, policy.seen[0].rgb);  // later ones are rendered
    } else {
      EXPECT_EQ(policy.goal_.rgb, goal_rendered.rgb);
      EXPECT_NE(policy.goal_.rgb, goal_stored.rgb);
      EXPECT_NE(policy.seen[0].rgb, start_stored.rgb);
    }
  }
  // Stored frames at another size than the model's are refused by name.
  class BigPolicy final : public Policy {
   public:
    int image_size() const override { return 16; }
    Status Begin(const EpisodeGoal&, uint64_t) override { return Status::Ok(); }
    Status Act(const Task&, int, Eigen::MatrixXf* a, ActStats*) override {
      *a = Eigen::MatrixXf::Zero(2, 1);
      return Status::Ok();
    }
  } big;
  PointTask task;
  EpisodeRecord r;
  p.stored_frames = true;
  const Status st = RunEpisode(task, big, **ds, (*pairs)[0], p, 9, &r);
  EXPECT_EQ(st.code(), StatusCode::kFailedPrecondition);
  EXPECT_NE(st.message().find("stored_frames"), std::string::npos) << st.message();
  std::filesystem::remove(path);
}

TEST(ProtocolSwitches, TheSubstepRunsOnceAfterSettingTheStartStateOnlyWhenAsked) {
  const std::string path = WriteMarkedDataset("prism_protocol_substep.h5", 3);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalProtocol p;
  p.goal_offset = 3;
  p.budget = 2;
  auto pairs = ChooseStartGoals(**ds, p, 0, 1);
  ASSERT_TRUE(pairs.ok());
  for (bool substep : {false, true}) {
    p.set_state_substep = substep;
    PointTask task;
    RecordingPolicy policy;
    EpisodeRecord r;
    ASSERT_TRUE(RunEpisode(task, policy, **ds, (*pairs)[0], p, 1, &r).ok());
    EXPECT_EQ(task.settles, substep ? 1 : 0);
  }
  std::filesystem::remove(path);
}

TEST(ProtocolSwitches, ProtocolPlannerTurnsOffOnlyVanillaCemsFloor) {
  const EvalProtocol ref = EvalProtocol::Reference(), heldout;
  EXPECT_FALSE(ProtocolPlanner(ref, Method::kCem, {}).cem_std_floor);
  EXPECT_TRUE(ProtocolPlanner(ref, Method::kPrismCem, {}).cem_std_floor);  // PRISM's floor stays
  EXPECT_TRUE(ProtocolPlanner(heldout, Method::kCem, {}).cem_std_floor);
  EXPECT_EQ(ProtocolPlanner(ref, Method::kMppi, {}).observed_history, 1);
  EXPECT_EQ(ProtocolPlanner(heldout, Method::kMppi, {}).observed_history, 0);
  EXPECT_TRUE(ProtocolPlanner(ref, Method::kPrismMppi, {}).shift_warm_start);
  EXPECT_FALSE(ProtocolPlanner(heldout, Method::kPrismMppi, {}).shift_warm_start);
}

TEST(ProtocolSwitches, PairsComeFromTheTrainingSetOnlyUnderReference) {
  EXPECT_EQ(PairSetFile("pusht", EvalProtocol::Heldout()), "pusht-eval.h5");
  EXPECT_EQ(PairSetFile("cube", EvalProtocol::Reference()), "cube-train.h5");
  EvalProtocol only_pairs;
  ASSERT_TRUE(only_pairs.ApplyJson({{"pairs", "train"}}).ok());
  EXPECT_EQ(PairSetFile("pusht", only_pairs), "pusht-train.h5");
  EvalProtocol heldout_but_frames;
  ASSERT_TRUE(heldout_but_frames.ApplyJson({{"mode", "reference"}, {"pairs", "eval"}}).ok());
  EXPECT_EQ(PairSetFile("pusht", heldout_but_frames), "pusht-eval.h5");
}

using Models = TinyModels;

Models MakeModels() {
  Models m = MakeTinyModels(10, 3);
  m.wm.set_scaler(ActionScaler(Eigen::VectorXf::Zero(2), Eigen::VectorXf::Ones(2)));
  return m;
}

Image Noise(uint64_t key) {
  Image im(10, 10);
  for (size_t i = 0; i < im.rgb.size(); ++i) im.rgb[i] = static_cast<uint8_t>(CounterBits(key, i) & 0xFF);
  return im;
}

TEST(ProtocolSwitches, HistoryOneFeedsOnlyTheCurrentEmbedding) {
  Models m = MakeModels();
  PointTask task;
  EncoderWorkspace ws;
  std::vector<Eigen::VectorXf> z(4);
  for (int i = 0; i < 4; ++i) ASSERT_TRUE(m.wm.Encode(Noise(i), &ws, &z[i]).ok());
  for (int observed : {0, 1, 2}) {
    PlannerConfig c;
    c.samples = 4;
    c.iterations = 1;
    c.observed_history = observed;
    auto policy = LatentPolicy::Create(Method::kMppi, c, &m.wm, nullptr, &task);
    ASSERT_TRUE(policy.ok()) << policy.status().ToString();
    ASSERT_TRUE((*policy)->Begin(EpisodeGoal{{}, Noise(99)}, 1).ok());
    for (int i = 0; i < 4; ++i) ASSERT_TRUE((*policy)->Observe(Noise(i)).ok());
    Eigen::MatrixXf actions;
    ASSERT_TRUE((*policy)->Act(task, 0, &actions, nullptr).ok());
    const Eigen::VectorXf& h = (*policy)->last_history();
    ASSERT_EQ(h.size(), 24);
    // Slots oldest first: full history z1 z2 z3; history 1: z3 z3 z3; history 2: z2 z2 z3.
    const std::vector<int> want = observed == 0 ? std::vector<int>{1, 2, 3}
                                  : observed == 1 ? std::vector<int>{3, 3, 3}
                                                  : std::vector<int>{2, 2, 3};
    for (int s = 0; s < 3; ++s) EXPECT_EQ(h.segment(s * 8, 8), z[want[s]]) << "observed " << observed << " slot " << s;
  }
}

TEST(ProtocolSwitches, ShiftPlanMovesTheUnexecutedTailToTheFront) {
  Eigen::VectorXf plan(10), out;
  plan << 1, 2, 3, 4, 5, 6, 7, 8, 9, 10;
  ShiftPlan(plan, 4, &out);
  Eigen::VectorXf want(10);
  want << 5, 6, 7, 8, 9, 10, 0, 0, 0, 0;
  EXPECT_EQ(out, want);
  ShiftPlan(plan, 10, &out);  // everything executed (receding_horizon = H): nothing to carry over
  EXPECT_EQ(out, Eigen::VectorXf::Zero(10));
}

TEST(ProtocolSwitches, AssembleHistoryPutsTheOldestFirstAndPadsWithIt) {
  // The one history builder of LatentPolicy and `prism probe --real-history`: D = 2, history 4.
  auto vec = [](float a, float b) { return (Eigen::VectorXf(2) << a, b).finished(); };
  Eigen::VectorXf out;
  AssembleHistory({vec(7, 8)}, 4, &out);  // only z_t: every slot holds it
  EXPECT_EQ(out, (Eigen::VectorXf(8) << 7, 8, 7, 8, 7, 8, 7, 8).finished());
  AssembleHistory({vec(1, 2), vec(3, 4)}, 4, &out);  // z_{t-1}, z_t: the two slots before repeat z_{t-1}
  EXPECT_EQ(out, (Eigen::VectorXf(8) << 1, 2, 1, 2, 1, 2, 3, 4).finished());
  AssembleHistory({vec(1, 2), vec(3, 4), vec(5, 6), vec(7, 8)}, 4, &out);  // full: oldest first, z_t last
  EXPECT_EQ(out, (Eigen::VectorXf(8) << 1, 2, 3, 4, 5, 6, 7, 8).finished());
}

TEST(ProtocolSwitches, ShiftWarmStartFusesThePreviousTailWithTheNextPrior) {
  // K = 1, J = 1: the plan is the initial mean (candidate 0), so the second call's plan shows
  // the default mean it started from: fuse(shift(plan 1), prior of call 2).
  Models m = MakeModels();
  PointTask task;
  for (bool shift : {false, true}) {
    PlannerConfig c;
    c.samples = 1;
    c.iterations = 1;
    c.receding_horizon = 2;  // 2 of 5 blocks executed: 3 blocks carry over
    c.shift_warm_start = shift;
    auto policy = LatentPolicy::Create(Method::kPrismMppi, c, &m.wm, &m.prior, &task);
    ASSERT_TRUE(policy.ok()) << policy.status().ToString();
    ASSERT_TRUE((*policy)->Begin(EpisodeGoal{{}, Noise(99)}, 1).ok());
    ASSERT_TRUE((*policy)->Observe(Noise(1)).ok());
    Eigen::MatrixXf actions;
    ASSERT_TRUE((*policy)->Act(task, 0, &actions, nullptr).ok());
    const Eigen::VectorXf first = (*policy)->last_plan();
    ASSERT_TRUE((*policy)->Observe(Noise(2)).ok());
    ASSERT_TRUE((*policy)->Act(task, 1, &actions, nullptr).ok());
    const Eigen::VectorXf second = (*policy)->last_plan();
    // By hand: the prior on (z_t, z_g) of call 2, fused with the default (shifted or zero).
    PriorWorkspace pws;
    DiagonalGaussian prior, want;
    EncoderWorkspace ews;
    Eigen::VectorXf zt, zg;
    ASSERT_TRUE(m.wm.Encode(Noise(2), &ews, &zt).ok());
    ASSERT_TRUE(m.wm.Encode(Noise(99), &ews, &zg).ok());
    m.prior.Forward(zt, zg, &pws, &prior);
    Eigen::VectorXf mu_pi = Eigen::VectorXf::Zero(first.size());
    if (shift) ShiftPlan(first, 2 * 5 * 2, &mu_pi);
    ASSERT_TRUE(InitialDistribution(InitMode::kPog, c, static_cast<int>(first.size()), &prior, &want, &mu_pi).ok());
    EXPECT_TRUE(second.isApprox(want.mean, 1e-5f)) << "shift " << shift;
    // A new episode forgets the last plan: its first call is the first call of a fresh policy.
    ASSERT_TRUE((*policy)->Begin(EpisodeGoal{{}, Noise(99)}, 1).ok());
    ASSERT_TRUE((*policy)->Observe(Noise(1)).ok());
    ASSERT_TRUE((*policy)->Act(task, 0, &actions, nullptr).ok());
    EXPECT_EQ((*policy)->last_plan(), first) << "shift " << shift;
  }
}

TEST(EpisodeRunner, SkippingUnreadObservationsLeavesWorldModelEpisodesUnchanged) {
  Models m = MakeModels();
  const std::string path = WriteMarkedDataset("prism_observe_same.h5", 6);
  auto ds = EpisodeDataset::Open(path);
  ASSERT_TRUE(ds.ok());
  EvalProtocol p;
  p.goal_offset = 3;
  auto pairs = ChooseStartGoals(**ds, p, 3, 4);
  ASSERT_TRUE(pairs.ok()) << pairs.status().ToString();
  int plan_calls = 0;
  for (int observed : {0, 1}) {
    PlannerConfig c;
    c.samples = 8;
    c.iterations = 2;
    c.receding_horizon = 2;  // chunks of 10 steps: Acts at 0, 10, 20, ...
    c.observed_history = observed;
    PointTask task;
    auto skipping = LatentPolicy::Create(Method::kMppi, c, &m.wm, nullptr, &task);
    auto all = LatentPolicy::Create(Method::kMppi, c, &m.wm, nullptr, &task);
    ASSERT_TRUE(skipping.ok() && all.ok());
    ReadsEverything reads_all(all->get());
    for (size_t e = 0; e < pairs->size(); ++e) {
      EpisodeRecord a, b;
      PointTask t1, t2;
      ASSERT_TRUE(RunEpisode(t1, **skipping, **ds, (*pairs)[e], p, 40 + e, &a).ok());
      ASSERT_TRUE(RunEpisode(t2, reads_all, **ds, (*pairs)[e], p, 40 + e, &b).ok());
      EXPECT_EQ(a.steps, b.steps);
      EXPECT_EQ(a.plan_calls, b.plan_calls);
      plan_calls += a.plan_calls;
      EXPECT_EQ(a.success, b.success);
      EXPECT_EQ(a.final_distance, b.final_distance) << "observed " << observed << " episode " << e;
      EXPECT_EQ((*skipping)->last_history(), (*all)->last_history());
      EXPECT_EQ((*skipping)->last_plan(), (*all)->last_plan());
    }
  }
  EXPECT_GT(plan_calls, 2 * 2 * 4);  // some episodes replan more than once, so some observations were skipped
  std::filesystem::remove(path);
}

}  // namespace
}  // namespace prism
