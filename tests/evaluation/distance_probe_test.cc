#include "common/evaluation/distance_probe.h"

#include <cmath>

#include <gtest/gtest.h>

#include "common/util/random.h"

namespace prism {
namespace {

// Frames whose state is (agent x, agent y, object x, object y), uniform in the unit square and independent, in 20
// episodes; the embedding is a weighted copy of the state, so the weights say what the distance weighs.
struct Frames {
  Eigen::MatrixXd states;
  std::vector<int64_t> episodes;
};

Frames MakeFrames(int n, uint64_t seed) {
  std::vector<float> u(static_cast<size_t>(n) * 4);
  FillUniform(seed, u.data(), u.size());
  Frames f;
  f.states.resize(4, n);
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < 4; ++c) f.states(c, i) = u[static_cast<size_t>(4 * i + c)];
    f.episodes.push_back(i % 20);
  }
  return f;
}

Eigen::MatrixXf Embed(const Frames& f, double agent_weight, double object_weight) {
  Eigen::MatrixXf z(4, f.states.cols());
  z.topRows(2) = (agent_weight * f.states.topRows(2)).cast<float>();
  z.bottomRows(2) = (object_weight * f.states.bottomRows(2)).cast<float>();
  return z;
}

const std::vector<int> kAgent = {0, 1}, kObject = {2, 3};

TEST(DistanceProbe, AnObjectOnlyEmbeddingPutsObjectMatchesFirst) {
  const Frames f = MakeFrames(1500, 7);
  auto r = MeasureDistancePreference(Embed(f, 0.0, 1.0), f.states, f.episodes, kObject, kAgent, 100, 0.1);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_GT(r->goals_with_both, 80);
  EXPECT_DOUBLE_EQ(r->object_over_agent, 1.0);      // every object match is closer in cost than every agent match
  EXPECT_DOUBLE_EQ(r->nearest_object_match, 1.0);   // the nearest frame in cost is the nearest object
  EXPECT_LT(r->object_match_rate, 0.06);            // ~pi 0.1^2 of the square: what a blind cost would score
  EXPECT_GT(r->spearman_object, 0.99);
  EXPECT_LT(std::abs(r->spearman_agent), 0.1);
  EXPECT_LT(r->median_cost_object_match, r->median_cost_agent_match);
  // The cost is the object's squared distance: its profile rises bin by bin; against the agent's distance it is flat.
  ASSERT_EQ(r->object_profile.size(), 5u);
  ASSERT_EQ(r->agent_profile.size(), 5u);
  EXPECT_DOUBLE_EQ(r->object_profile[0].lo, 0.0);
  EXPECT_DOUBLE_EQ(r->object_profile[1].lo, 0.1);
  EXPECT_DOUBLE_EQ(r->object_profile[4].lo, 0.8);
  EXPECT_TRUE(std::isinf(r->object_profile[4].hi));
  for (size_t b = 1; b < 5; ++b) {
    if (r->object_profile[b].goals == 0) continue;
    EXPECT_GT(r->object_profile[b].median_cost, r->object_profile[b - 1].median_cost) << b;
  }
  for (size_t b = 0; b < 3; ++b) {  // bins every goal fills
    EXPECT_GT(r->agent_profile[b].goals, 90);
    EXPECT_NEAR(r->agent_profile[b].median_cost, r->agent_profile[0].median_cost, 0.5 * r->agent_profile[0].median_cost);
  }
}

TEST(DistanceProbe, AnAgentHeavyEmbeddingPutsAgentMatchesFirst) {
  const Frames f = MakeFrames(1500, 7);
  auto r = MeasureDistancePreference(Embed(f, 3.0, 1.0), f.states, f.episodes, kObject, kAgent, 100, 0.1);
  ASSERT_TRUE(r.ok()) << r.status().ToString();
  EXPECT_LT(r->object_over_agent, 0.2);
  EXPECT_LT(r->nearest_object_match, 0.5);  // the object-only embedding: 1.0
  EXPECT_GT(r->spearman_agent, r->spearman_object);
  EXPECT_GT(r->median_cost_object_match, r->median_cost_agent_match);
}

TEST(DistanceProbe, AnEvenEmbeddingSitsBetween) {
  const Frames f = MakeFrames(1500, 7);
  const double even = MeasureDistancePreference(Embed(f, 1.0, 1.0), f.states, f.episodes, kObject, kAgent, 100, 0.1)
                          ->object_over_agent;
  const double object = MeasureDistancePreference(Embed(f, 0.5, 1.0), f.states, f.episodes, kObject, kAgent, 100, 0.1)
                            ->object_over_agent;
  // Equal weights: an object match (object within r, agent anywhere) against an agent match (agent within r, object
  // beyond 2 r) is a fair fight the object match loses no more often than it wins.
  EXPECT_GT(even, 0.3);
  EXPECT_LT(even, 0.9);
  EXPECT_GT(object, even);  // monotone in the object's weight
}

TEST(DistanceProbe, CandidatesFromTheGoalsOwnEpisodeAreSkipped) {
  // Two frames per episode with identical embeddings and states: were a goal's own episode counted, its twin
  // would be the nearest candidate and an object match every time.
  Frames f = MakeFrames(400, 3);
  for (int i = 0; i < 400; i += 2) {
    f.states.col(i + 1) = f.states.col(i);
    f.episodes[static_cast<size_t>(i)] = f.episodes[static_cast<size_t>(i + 1)] = i / 2;
  }
  auto r = MeasureDistancePreference(Embed(f, 3.0, 1.0), f.states, f.episodes, kObject, kAgent, 50, 0.05);
  ASSERT_TRUE(r.ok());
  EXPECT_LT(r->nearest_object_match, 0.5);
}

TEST(DistanceProbe, BadInputIsNamed) {
  const Frames f = MakeFrames(50, 1);
  const Eigen::MatrixXf z = Embed(f, 1, 1);
  auto message = [&](const Eigen::MatrixXf& zz, const std::vector<int64_t>& ep, const std::vector<int>& agent, int goals,
                     double radius) {
    auto r = MeasureDistancePreference(zz, f.states, ep, kObject, agent, goals, radius);
    return r.ok() ? std::string("ok") : r.status().message();
  };
  EXPECT_NE(message(z.leftCols(10), f.episodes, kAgent, 5, 0.1).find("embeddings"), std::string::npos);
  EXPECT_NE(message(z, f.episodes, kAgent, 51, 0.1).find("goals"), std::string::npos);
  EXPECT_NE(message(z, f.episodes, kAgent, 5, 0).find("match_radius"), std::string::npos);
  EXPECT_NE(message(z, f.episodes, {}, 5, 0.1).find("no agent"), std::string::npos);
  EXPECT_NE(message(z, f.episodes, {0, 9}, 5, 0.1).find("column 9"), std::string::npos);
  EXPECT_NE(message(z, std::vector<int64_t>(50, 0), kAgent, 5, 0.1).find("one episode"), std::string::npos);
  EXPECT_EQ(message(z, f.episodes, kAgent, 5, 0.1), "ok");
}

}  // namespace
}  // namespace prism
