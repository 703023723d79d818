// MPPI and CEM against costs whose answers are known independently.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numeric>
#include <vector>

#include "common/planning/cem/cem_planner.h"
#include "common/planning/mppi/mppi_planner.h"
#include "common/planning/prior_fusion.h"

namespace prism {
namespace {

// cost = sum_i w_i (a_i - target_i)^2: convex, minimum 0 at target.
class QuadraticCost : public CostFunction {
 public:
  QuadraticCost(Eigen::VectorXf target, Eigen::VectorXf weights) : target_(std::move(target)), w_(std::move(weights)) {}
  void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& c, Eigen::Ref<Eigen::VectorXf> costs) override {
    for (Eigen::Index k = 0; k < c.cols(); ++k)
      costs[k] = ((c.col(k) - target_).array().square() * w_.array()).sum();
    if (record) {
      seen.push_back(c);
      seen_costs.push_back(costs);
    }
  }
  bool record = false;
  std::vector<Eigen::MatrixXf> seen;
  std::vector<Eigen::VectorXf> seen_costs;

 private:
  Eigen::VectorXf target_, w_;
};

PlannerConfig SmallConfig(int k, int iterations) {
  PlannerConfig c;
  c.samples = k;
  c.iterations = iterations;
  c.horizon = 2;
  c.action_block = 2;
  return c;  // plan size with A = 2: 8
}

DiagonalGaussian Default(int n, float sigma) { return {Eigen::VectorXf::Zero(n), Eigen::VectorXf::Constant(n, sigma)}; }

Eigen::VectorXf Target() {
  Eigen::VectorXf t(8);
  t << 0.5f, -0.3f, 0.8f, 0.1f, -0.6f, 0.2f, 0.0f, 0.4f;
  return t;
}

TEST(Mppi, ConvergesOnAConvexQuadratic) {
  PlannerConfig c = SmallConfig(256, 40);
  c.sigma_pi = 0.3f;
  QuadraticCost cost(Target(), Eigen::VectorXf::Constant(8, 10.0f));
  MppiPlanner p(c);
  PlanResult r;
  p.Plan(Default(8, c.sigma_pi), 1, cost, &r);
  EXPECT_LT((r.plan - Target()).cwiseAbs().maxCoeff(), 0.08f) << r.plan.transpose();
  EXPECT_EQ(r.evaluations, 256 * 40);
}

TEST(Cem, ConvergesOnAConvexQuadratic) {
  PlannerConfig c = SmallConfig(256, 30);
  QuadraticCost cost(Target(), Eigen::VectorXf::Constant(8, 10.0f));
  CemPlanner p(c);
  PlanResult r;
  p.Plan(Default(8, 1.0f), 1, cost, &r);
  EXPECT_LT((r.plan - Target()).cwiseAbs().maxCoeff(), 0.02f) << r.plan.transpose();
}

TEST(Mppi, KeepsSigmaWhileCemRefitsIt) {
  PlannerConfig c = SmallConfig(64, 5);
  QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
  DiagonalGaussian init = Default(8, 0.7f);
  init.stddev[3] = 0.2f;
  PlanResult mppi, cem;
  MppiPlanner(c).Plan(init, 3, cost, &mppi);
  CemPlanner(c).Plan(init, 3, cost, &cem);
  EXPECT_EQ(mppi.stddev, init.stddev);
  EXPECT_GT((cem.stddev - init.stddev).cwiseAbs().maxCoeff(), 0.05f);
  EXPECT_GE(cem.stddev.minCoeff(), c.sigma_floor);
}

TEST(Cem, WithoutTheStdFloorTheRefitStdFallsBelowIt) {
  // The reference protocol's vanilla CEM (cem_std_floor = false) refits the elite std with no floor;
  // on a convex quadratic the elites agree and the std collapses below 0.05. With the floor it cannot.
  PlannerConfig c = SmallConfig(256, 30);
  QuadraticCost cost(Target(), Eigen::VectorXf::Constant(8, 10.0f));
  PlanResult floored, free;
  CemPlanner(c).Plan(Default(8, 1.0f), 1, cost, &floored);
  EXPECT_GE(floored.stddev.minCoeff(), c.sigma_floor);
  c.cem_std_floor = false;
  CemPlanner(c).Plan(Default(8, 1.0f), 1, cost, &free);
  EXPECT_LT(free.stddev.maxCoeff(), c.sigma_floor) << free.stddev.transpose();
  EXPECT_GT(free.stddev.minCoeff(), 0.0f);
}

TEST(Planners, CandidateZeroIsTheCurrentMean) {
  PlannerConfig c = SmallConfig(16, 3);
  QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
  cost.record = true;
  DiagonalGaussian init = Default(8, 1.0f);
  init.mean.setConstant(0.25f);
  PlanResult r;
  MppiPlanner(c).Plan(init, 5, cost, &r);
  ASSERT_EQ(cost.seen.size(), 3u);
  EXPECT_EQ(Eigen::VectorXf(cost.seen[0].col(0)), init.mean);
  // Iteration 1 samples around the mean that iteration 0 produced, so its candidate 0
  // differs from the init and is not one of iteration 0's noisy candidates.
  EXPECT_NE(Eigen::VectorXf(cost.seen[1].col(0)), init.mean);
}

TEST(Mppi, OneIterationMatchesAHandComputedSoftmaxAverage) {
  for (int topk : {0, 5}) {
    PlannerConfig c = SmallConfig(20, 1);
    c.topk = topk;
    c.temperature = 0.7f;
    QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
    cost.record = true;
    PlanResult r;
    MppiPlanner(c).Plan(Default(8, 0.5f), 11, cost, &r);
    const Eigen::MatrixXf& a = cost.seen[0];
    const Eigen::VectorXf& costs = cost.seen_costs[0];
    std::vector<int> idx(20);
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](int x, int y) { return costs[x] < costs[y]; });
    const int n = topk == 0 ? 20 : topk;
    Eigen::VectorXd num = Eigen::VectorXd::Zero(8);
    double den = 0;
    for (int i = 0; i < n; ++i) {
      const double w = std::exp(-(double(costs[idx[i]]) - costs[idx[0]]) / 0.7);
      num += w * a.col(idx[i]).cast<double>();
      den += w;
    }
    const Eigen::VectorXf expected = (num / den).cast<float>();
    EXPECT_LT((r.plan - expected).cwiseAbs().maxCoeff(), 1e-5f) << "topk " << topk;
  }
}

TEST(Mppi, TopOneIsTheBestCandidate) {
  PlannerConfig c = SmallConfig(32, 1);
  c.topk = 1;
  QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
  cost.record = true;
  PlanResult r;
  MppiPlanner(c).Plan(Default(8, 1.0f), 2, cost, &r);
  Eigen::Index best;
  cost.seen_costs[0].minCoeff(&best);
  EXPECT_EQ(r.plan, Eigen::VectorXf(cost.seen[0].col(best)));
}

TEST(Cem, OneIterationMatchesHandComputedEliteStatistics) {
  PlannerConfig c = SmallConfig(40, 1);
  c.topk = 6;
  QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
  cost.record = true;
  PlanResult r;
  CemPlanner(c).Plan(Default(8, 1.0f), 9, cost, &r);
  const Eigen::MatrixXf& a = cost.seen[0];
  const Eigen::VectorXf& costs = cost.seen_costs[0];
  std::vector<int> idx(40);
  std::iota(idx.begin(), idx.end(), 0);
  std::sort(idx.begin(), idx.end(), [&](int x, int y) { return costs[x] < costs[y]; });
  for (int d = 0; d < 8; ++d) {
    double mean = 0, ss = 0;
    for (int i = 0; i < 6; ++i) mean += a(d, idx[i]);
    mean /= 6;
    for (int i = 0; i < 6; ++i) ss += (a(d, idx[i]) - mean) * (a(d, idx[i]) - mean);
    const double std = std::max(std::sqrt(ss / 5), 0.05);
    EXPECT_NEAR(r.plan[d], mean, 1e-5);
    EXPECT_NEAR(r.stddev[d], std, 1e-5);
  }
}

TEST(Planners, SameKeySamePlanBitForBitDifferentKeysDiffer) {
  PlannerConfig c = SmallConfig(48, 6);
  QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
  for (int which = 0; which < 2; ++which) {
    std::unique_ptr<Planner> p1, p2;
    if (which == 0) { p1 = std::make_unique<MppiPlanner>(c); p2 = std::make_unique<MppiPlanner>(c); }
    else { p1 = std::make_unique<CemPlanner>(c); p2 = std::make_unique<CemPlanner>(c); }
    PlanResult a, b, d;
    p1->Plan(Default(8, 1.0f), 1234, cost, &a);
    p2->Plan(Default(8, 1.0f), 1234, cost, &b);
    p1->Plan(Default(8, 1.0f), 1234, cost, &d);  // reuse of a planner does not change its result
    EXPECT_EQ(a.plan, b.plan);
    EXPECT_EQ(a.plan, d.plan);
    PlanResult e;
    p1->Plan(Default(8, 1.0f), 1235, cost, &e);
    EXPECT_NE(a.plan, e.plan);
  }
}

TEST(Planners, WarmStartDiffersFromVanillaOnlyInTheInitialMean) {
  PlannerConfig c = SmallConfig(32, 4);
  QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
  DiagonalGaussian prior{Eigen::VectorXf::Zero(8), Eigen::VectorXf::Constant(8, 0.1f)};
  DiagonalGaussian vanilla, warm;
  ASSERT_TRUE(InitialDistribution(InitMode::kNone, c, 8, nullptr, &vanilla).ok());
  ASSERT_TRUE(InitialDistribution(InitMode::kWarmStart, c, 8, &prior, &warm).ok());
  PlanResult a, b;
  MppiPlanner(c).Plan(vanilla, 77, cost, &a);
  MppiPlanner(c).Plan(warm, 77, cost, &b);
  EXPECT_EQ(a.plan, b.plan);  // a zero prior mean: identical runs, sigma_p is ignored
  prior.mean.setConstant(0.3f);
  ASSERT_TRUE(InitialDistribution(InitMode::kWarmStart, c, 8, &prior, &warm).ok());
  MppiPlanner(c).Plan(warm, 77, cost, &b);
  EXPECT_NE(a.plan, b.plan);
}

TEST(Planners, NanCostsNeverBecomeTheMean) {
  class NanCost : public CostFunction {
   public:
    void Evaluate(const Eigen::Ref<const Eigen::MatrixXf>& c, Eigen::Ref<Eigen::VectorXf> costs) override {
      for (Eigen::Index k = 0; k < c.cols(); ++k) costs[k] = c(0, k) > 0 ? NAN : c.col(k).squaredNorm();
    }
  } cost;
  PlannerConfig c = SmallConfig(64, 3);
  PlanResult r;
  MppiPlanner(c).Plan(Default(8, 1.0f), 4, cost, &r);
  EXPECT_TRUE(r.plan.allFinite());
  EXPECT_LE(r.plan[0], 0.0f);
  CemPlanner(c).Plan(Default(8, 1.0f), 4, cost, &r);
  EXPECT_TRUE(r.plan.allFinite());
}

TEST(Planners, SamplesFollowTheRequestedGaussian) {
  PlannerConfig c = SmallConfig(20001, 1);
  QuadraticCost cost(Target(), Eigen::VectorXf::Ones(8));
  cost.record = true;
  DiagonalGaussian init = Default(8, 1.0f);
  init.mean[2] = 1.5f;
  init.stddev[2] = 0.25f;
  PlanResult r;
  MppiPlanner(c).Plan(init, 8, cost, &r);
  const Eigen::MatrixXf s = cost.seen[0].rightCols(20000);
  const Eigen::VectorXf mean = s.rowwise().mean();
  const Eigen::VectorXf std = ((s.colwise() - mean).array().square().rowwise().sum() / 19999).sqrt();
  EXPECT_NEAR(mean[2], 1.5f, 0.01f);
  EXPECT_NEAR(std[2], 0.25f, 0.01f);
  EXPECT_NEAR(mean[0], 0.0f, 0.04f);
  EXPECT_NEAR(std[0], 1.0f, 0.03f);
}

TEST(Planners, BoundsClampEveryCandidateAndTheirMean) {
  // The target lies outside the box in coordinates 0 and 2; with the box the planners
  // must stop at the wall (where the box-constrained optimum is), never beyond it.
  PlannerConfig c = SmallConfig(128, 20);
  c.sigma_pi = 0.5f;
  const Eigen::VectorXf low = Eigen::VectorXf::Constant(8, -0.4f), high = Eigen::VectorXf::Constant(8, 0.45f);
  for (int which = 0; which < 2; ++which) {
    QuadraticCost cost(Target(), Eigen::VectorXf::Constant(8, 10.0f));
    cost.record = true;
    std::unique_ptr<Planner> p;
    if (which == 0) p = std::make_unique<MppiPlanner>(c);
    else p = std::make_unique<CemPlanner>(c);
    p->SetBounds(low, high);
    DiagonalGaussian init = Default(8, c.sigma_pi);
    init.mean[1] = -2.0f;  // an initial mean outside the box is clamped as candidate 0
    PlanResult r;
    p->Plan(init, 3, cost, &r);
    for (const Eigen::MatrixXf& cands : cost.seen) {
      EXPECT_GE(cands.minCoeff(), -0.4f);
      EXPECT_LE(cands.maxCoeff(), 0.45f);
    }
    EXPECT_FLOAT_EQ(cost.seen[0](1, 0), -0.4f);
    EXPECT_NEAR(r.plan[0], 0.45f, 0.05f) << which;   // target 0.5, wall 0.45
    EXPECT_NEAR(r.plan[2], 0.45f, 0.05f) << which;   // target 0.8
    EXPECT_NEAR(r.plan[4], -0.4f, 0.05f) << which;   // target -0.6
    EXPECT_NEAR(r.plan[1], -0.3f, 0.08f) << which;   // inside: the unconstrained answer
    // Empty bounds remove the box: the unconstrained optimum is reachable again.
    p->SetBounds(Eigen::VectorXf(), Eigen::VectorXf());
    cost.seen.clear();
    p->Plan(Default(8, c.sigma_pi), 3, cost, &r);
    EXPECT_GT(cost.seen.back().maxCoeff(), 0.45f);
  }
}

}  // namespace
}  // namespace prism
