#include "common/latent/latent_planner.h"

#include <gtest/gtest.h>

#include "common/planning/mppi/mppi_planner.h"
#include "common/planning/prior_fusion.h"
#include "common/util/random.h"
#include "tests/testing/tiny_models.h"

namespace prism {
namespace {

using Models = TinyModels;

Models Make() { return MakeTinyModels(16, 2); }

PlannerConfig Small() {
  PlannerConfig c;
  c.samples = 16;
  c.iterations = 3;
  return c;
}

TEST(LatentPlanner, RejectsMissingOrMismatchedModels) {
  Models m = Make();
  EXPECT_FALSE(LatentPlanner::Create(Method::kPrismMppi, Small(), &m.wm, nullptr).ok());
  EXPECT_FALSE(LatentPlanner::Create(Method::kBc, Small(), &m.wm, nullptr).ok());
  EXPECT_TRUE(LatentPlanner::Create(Method::kMppi, Small(), &m.wm, nullptr).ok());
  EXPECT_FALSE(LatentPlanner::Create(Method::kOracleMppi, Small(), &m.wm, nullptr).ok());
  PlannerConfig h4 = Small();
  h4.horizon = 4;  // the prior predicts H = 5
  auto r = LatentPlanner::Create(Method::kPrismMppi, h4, &m.wm, &m.prior);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("H=5"), std::string::npos) << r.status().message();
  PlannerConfig bad = Small();
  bad.samples = 0;
  EXPECT_FALSE(LatentPlanner::Create(Method::kMppi, bad, &m.wm, nullptr).ok());
}

TEST(LatentPlanner, BcExecutesThePriorMean) {
  Models m = Make();
  auto p = std::move(LatentPlanner::Create(Method::kBc, Small(), &m.wm, &m.prior).value());
  Eigen::VectorXf hist = Eigen::VectorXf::LinSpaced(16, -1, 1), goal = Eigen::VectorXf::Ones(8), plan;
  ASSERT_TRUE(p->Plan(hist, goal, 1, &plan).ok());
  PriorWorkspace ws;
  DiagonalGaussian g;
  m.prior.Forward(hist.tail(8), goal, &ws, &g);
  EXPECT_EQ(plan, g.mean);
}

TEST(LatentPlanner, PrismMppiIsMppiFromTheFusedInitialisation) {
  Models m = Make();
  const PlannerConfig c = Small();
  auto p = std::move(LatentPlanner::Create(Method::kPrismMppi, c, &m.wm, &m.prior).value());
  Eigen::VectorXf hist = Eigen::VectorXf::LinSpaced(16, -1, 1), goal = Eigen::VectorXf::Ones(8), plan;
  ASSERT_TRUE(p->Plan(hist, goal, 42, &plan).ok());
  // The same pipeline by hand: prior -> PoG -> MPPI over the world-model cost.
  PriorWorkspace ws;
  DiagonalGaussian prior, init;
  m.prior.Forward(hist.tail(8), goal, &ws, &prior);
  ASSERT_TRUE(InitialDistribution(InitMode::kPog, c, 50, &prior, &init).ok());
  WorldModelCost cost(&m.wm);
  cost.Bind(hist, goal);
  PlanResult r;
  MppiPlanner(c).Plan(init, 42, cost, &r);
  EXPECT_EQ(plan, r.plan);
  // Deterministic per key, different across keys.
  Eigen::VectorXf again, other;
  ASSERT_TRUE(p->Plan(hist, goal, 42, &again).ok());
  ASSERT_TRUE(p->Plan(hist, goal, 43, &other).ok());
  EXPECT_EQ(plan, again);
  EXPECT_NE(plan, other);
}

TEST(LatentPlanner, PlanningLowersTheWorldModelCost) {
  Models m = Make();
  PlannerConfig c = Small();
  c.samples = 64;
  c.iterations = 10;
  auto p = std::move(LatentPlanner::Create(Method::kMppi, c, &m.wm, nullptr).value());
  Eigen::VectorXf hist = Eigen::VectorXf::LinSpaced(16, -1, 1), goal(8), plan;
  FillUniform(3, goal.data(), 8);
  ASSERT_TRUE(p->Plan(hist, goal, 1, &plan).ok());
  WorldModelCost cost(&m.wm);
  cost.Bind(hist, goal);
  Eigen::MatrixXf two(50, 2);
  two.col(0).setZero();  // the initial mean
  two.col(1) = plan;
  Eigen::VectorXf costs(2);
  cost.Evaluate(two, costs);
  EXPECT_LT(costs[1], costs[0]);
}

TEST(LatentPlanner, WrongInputSizesAreErrors) {
  Models m = Make();
  auto p = std::move(LatentPlanner::Create(Method::kMppi, Small(), &m.wm, nullptr).value());
  Eigen::VectorXf plan;
  EXPECT_FALSE(p->Plan(Eigen::VectorXf::Zero(8), Eigen::VectorXf::Zero(8), 1, &plan).ok());  // history 2 x 8
  EXPECT_FALSE(p->Plan(Eigen::VectorXf::Zero(16), Eigen::VectorXf::Zero(7), 1, &plan).ok());
}

TEST(LatentPlanner, ActionBoxAppliesOnlyWithClipActions) {
  Models m = Make();
  Eigen::VectorXf hist = Eigen::VectorXf::LinSpaced(16, -1, 1), goal(8), plan, free_plan;
  FillUniform(3, goal.data(), 8);
  const Eigen::VectorXf low = Eigen::VectorXf::Constant(2, -0.1f), high = Eigen::VectorXf::Constant(2, 0.2f);
  PlannerConfig c = Small();
  c.sigma_pi = 2.0f;  // wide enough that unbounded samples leave the box
  auto unclipped = std::move(LatentPlanner::Create(Method::kMppi, c, &m.wm, nullptr).value());
  ASSERT_TRUE(unclipped->SetActionBox(low, high).ok());  // accepted, but ignored without clip_actions
  ASSERT_TRUE(unclipped->Plan(hist, goal, 5, &free_plan).ok());
  EXPECT_TRUE((free_plan.array() > 0.2f).any() || (free_plan.array() < -0.1f).any());
  c.clip_actions = true;
  auto clipped = std::move(LatentPlanner::Create(Method::kMppi, c, &m.wm, nullptr).value());
  ASSERT_TRUE(clipped->SetActionBox(low, high).ok());
  ASSERT_TRUE(clipped->Plan(hist, goal, 5, &plan).ok());
  EXPECT_GE(plan.minCoeff(), -0.1f);
  EXPECT_LE(plan.maxCoeff(), 0.2f);
  // Wrong sizes and empty boxes are errors that say so.
  Status s = clipped->SetActionBox(Eigen::VectorXf::Zero(3), Eigen::VectorXf::Ones(3));
  EXPECT_FALSE(s.ok());
  EXPECT_NE(s.message().find("2 values"), std::string::npos) << s.message();
  EXPECT_FALSE(clipped->SetActionBox(high, low).ok());
}

}  // namespace
}  // namespace prism
