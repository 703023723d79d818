#include "common/evaluation/world_model_probe.h"

#include <gtest/gtest.h>

namespace prism {
namespace {

ProbePair Pair(double start_distance, bool plan_success, bool expert_success, double cost_plan, double cost_expert) {
  ProbePair p;
  p.start_distance = start_distance;
  p.plan_success = plan_success;
  p.expert_success = expert_success;
  p.cost_start = 1;
  p.cost_plan = cost_plan;
  p.cost_expert = cost_expert;
  p.cost_plan_reached = 2 * cost_plan;
  return p;
}

TEST(BinByStartDistance, SplitsThePairsByStartDistanceAndSeparatesExploitedFromMissed) {
  // Given out of order: the near pairs succeed, the middle ones are exploited (the plan is cheaper in the model
  // and fails), the far ones missed by the search (the expert is cheaper in the model, the plan fails).
  const std::vector<ProbePair> pairs = {Pair(0.9, false, true, 0.5, 0.1), Pair(0.1, true, true, 0.1, 0.2),
                                        Pair(0.5, false, true, 0.05, 0.2), Pair(0.2, true, true, 0.3, 0.2),
                                        Pair(0.8, false, true, 0.7, 0.1), Pair(0.6, false, true, 0.01, 0.2)};
  const std::vector<ProbeBin> bins = BinByStartDistance(pairs, 3);
  ASSERT_EQ(bins.size(), 3u);
  EXPECT_DOUBLE_EQ(bins[0].start_distance_lo, 0.1);
  EXPECT_DOUBLE_EQ(bins[0].start_distance_hi, 0.2);
  EXPECT_DOUBLE_EQ(bins[2].start_distance_lo, 0.8);
  EXPECT_DOUBLE_EQ(bins[2].start_distance_hi, 0.9);
  for (const ProbeBin& b : bins) EXPECT_EQ(b.pairs, 2);
  EXPECT_DOUBLE_EQ(bins[0].plan_success_rate, 1);
  EXPECT_DOUBLE_EQ(bins[0].exploited + bins[0].search_missed, 0);
  EXPECT_DOUBLE_EQ(bins[1].exploited, 1);
  EXPECT_DOUBLE_EQ(bins[1].search_missed, 0);
  EXPECT_DOUBLE_EQ(bins[2].exploited, 0);
  EXPECT_DOUBLE_EQ(bins[2].search_missed, 1);
  EXPECT_DOUBLE_EQ(bins[2].plan_cost_ratio_median, 0.6);
  EXPECT_DOUBLE_EQ(bins[2].expert_cost_ratio_median, 0.1);
  EXPECT_DOUBLE_EQ(bins[2].plan_reached_cost_ratio_median, 1.2);
}

TEST(SplitPredictionError, SplitsTheErrorAlongAndAcrossTheTrueDisplacement) {
  Eigen::VectorXf start(3), goal(3), pred(3);
  start << 1, 1, 0;
  goal << 5, 1, 0;   // u = (4, 0, 0)
  pred << 3, 2, -1;  // v = (2, 1, -1): half of u, plus (0, 1, -1) across it
  const PredictionErrorSplit s = SplitPredictionError(start, pred, goal);
  EXPECT_DOUBLE_EQ(s.progress, 0.5);
  EXPECT_DOUBLE_EQ(s.off_axis, 2.0);
  // The identity the probe's fields rely on: ||pred - goal||^2 = (1 - progress)^2 ||u||^2 + off_axis.
  EXPECT_DOUBLE_EQ((pred - goal).squaredNorm(), (1 - s.progress) * (1 - s.progress) * 16 + s.off_axis);
  pred << 7, 1, 0;  // overshoot along u
  EXPECT_DOUBLE_EQ(SplitPredictionError(start, pred, goal).progress, 1.5);
  // No displacement: progress 1, the whole prediction error off axis.
  const PredictionErrorSplit z = SplitPredictionError(start, pred, start);
  EXPECT_DOUBLE_EQ(z.progress, 1);
  EXPECT_DOUBLE_EQ(z.off_axis, 36);
}

TEST(BinByStartDistance, MediansOfTheExpertErrorSplit) {
  std::vector<ProbePair> pairs;
  for (int i = 0; i < 4; ++i) {
    ProbePair p = Pair(i, true, true, 0.1, 0.5);
    p.expert_progress = 0.5 + 0.1 * i;
    p.expert_off_axis = 0.1 * i;  // shares 0, 0.2, 0.4, 0.6 of cost_expert
    pairs.push_back(p);
  }
  pairs[0].cost_expert = 0;  // a zero error counts as share 0
  const std::vector<ProbeBin> bins = BinByStartDistance(pairs, 2);
  ASSERT_EQ(bins.size(), 2u);
  EXPECT_DOUBLE_EQ(bins[0].expert_progress_median, 0.55);
  EXPECT_DOUBLE_EQ(bins[1].expert_progress_median, 0.75);
  EXPECT_DOUBLE_EQ(bins[0].expert_off_axis_share_median, 0.1);
  EXPECT_DOUBLE_EQ(bins[1].expert_off_axis_share_median, 0.5);
}

TEST(BinByStartDistance, UnevenCountsAndEmptyInput) {
  EXPECT_TRUE(BinByStartDistance({}, 3).empty());
  const std::vector<ProbePair> two = {Pair(0.3, true, true, 0, 0), Pair(0.1, true, true, 0, 0)};
  const std::vector<ProbeBin> bins = BinByStartDistance(two, 3);  // fewer pairs than bins: no empty bins
  int total = 0;
  for (const ProbeBin& b : bins) {
    EXPECT_GT(b.pairs, 0);
    total += b.pairs;
  }
  EXPECT_EQ(total, 2);
}

}  // namespace
}  // namespace prism
