// Distance probe: which part of a task's state the encoder's embedding distance weighs.
//
// The planners' cost is the squared distance of a predicted final embedding to the goal's
// embedding, C = ||z - z_goal||^2 (world_model_cost.h). Planning over the true simulator with
// that cost (prism eval --oracle-cost embedding) separates the encoder's distance from the
// predictor; this probe looks inside the distance itself, with no planner and no simulator:
// on real frames of a data set it asks whether C ranks frames by the task's object (what
// success is about) or by the agent (what moves most in the image).
//
// Frames i = 1..N (rows drawn from the set by the seed): embeddings z_i = h(pixels_i), the
// stored ObservationState() s_i and episode e_i. Each of the first `goals` frames g is a goal;
// every frame j of another episode (e_j != e_g) is a candidate, with
//   object distance  d_o(j) = || s_j[O] - s_g[O] ||    O = Task::ObjectPositionColumns()
//   agent distance   d_a(j) = || s_j[A] - s_g[A] ||    A = Task::AgentPositionColumns()
//   cost             c(j)   = || z_j - z_g ||^2.
// An object match has d_o <= r (r = match_radius, the task's success radius by default); an
// agent match has d_a <= r and d_o > 2 r: the agent where the goal's is, the object not.
// Reported, each averaged over the goals where it is defined:
//   object_over_agent   P(c(object match) < c(agent match)) over the goal's pairs of one of each
//                       (a ROC AUC): 1 the cost puts the object in place first, 0 the agent,
//                       0.5 neither. This is the embedding oracle's choice in miniature: a
//                       planner that minimises C reaches the agent match where this is below 0.5.
//   nearest_object_match  the fraction of goals whose lowest-cost candidate is an object match,
//                       beside object_match_rate (the fraction of candidates that are: what a
//                       cost blind to the object would score);
//   spearman_object, spearman_agent   Spearman's correlation of c with d_o and with d_a over the
//                       goal's candidates;
//   object_profile, agent_profile   the cost against distance: candidates binned by d_o (d_a) at
//                       [0, 1), [1, 2), [2, 4), [4, 8), [8, inf) x r, per bin the median over goals of
//                       the goal's median cost there. A profile that keeps rising says the distance
//                       still tells a far object's position; one that is flat from some bin on says the
//                       cost has no slope there for a planner to descend.
// Limits: the frames are the data set's (the expert's distribution), so arm and object poses are
// as correlated as the expert makes them; candidates from other episodes break the within-episode
// correlation but not the expert's habits (e.g. the gripper closed while carrying).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/nn/world_model.h"
#include "common/util/status.h"

namespace prism {

// One bin of a cost-against-distance profile.
struct DistanceBin {
  double lo = 0, hi = 0;  // distance range [lo, hi) in the state's units (hi = inf for the last)
  int goals = 0;          // goals with a candidate in the bin
  double median_cost = 0; // the median over those goals of the goal's median cost in the bin
};

struct DistancePreference {
  int frames = 0;            // frames encoded
  int goals = 0;             // goals asked for (the first `goals` frames)
  double match_radius = 0;   // r, in the object's and the agent's units
  int goals_with_both = 0;   // goals with at least one object match and one agent match (object_over_agent's)
  int goals_with_object = 0; // goals with at least one object match
  double object_over_agent = 0;
  double nearest_object_match = 0;  // over all goals
  double object_match_rate = 0;     // over all goals' candidates
  double spearman_object = 0, spearman_agent = 0;
  // Medians over goals of the goal's median cost of its object matches / agent matches / all candidates.
  double median_cost_object_match = 0, median_cost_agent_match = 0, median_cost_all = 0;
  std::vector<DistanceBin> object_profile, agent_profile;

  nlohmann::json ToJson() const;
};

// The measurement on given frames: `embeddings` D x N, `states` S x N (ObservationState() columns), `episodes`
// N values; the first `goals` frames are the goals (1 <= goals <= N). Object and agent columns index the S rows and
// must be non-empty; match_radius > 0. Errors name the bad input.
StatusOr<DistancePreference> MeasureDistancePreference(const Eigen::MatrixXf& embeddings, const Eigen::MatrixXd& states,
                                                       const std::vector<int64_t>& episodes,
                                                       const std::vector<int>& object_columns,
                                                       const std::vector<int>& agent_columns, int goals,
                                                       double match_radius);

struct DistanceProbeOptions {
  std::string task;          // pusht or cube: the columns (Task::ObjectPositionColumns, AgentPositionColumns)
  int frames = 4000;         // rows drawn uniformly (with the seed) from the set and encoded
  int goals = 500;           // the first `goals` of them are goals (at most `frames`: more are clamped to it)
  double match_radius = 0;   // > 0
  uint64_t seed = 0;         // picks the rows
  bool progress = true;      // a progress bar on stderr while frames are encoded
};

// Draws the rows, encodes their stored pixels with `wm` and measures. The set must have been collected for
// o.task at the world model's image size.
StatusOr<DistancePreference> ProbeEmbeddingDistance(const DistanceProbeOptions& o, const EpisodeDataset& data,
                                                    const WorldModel& wm);

}  // namespace prism
