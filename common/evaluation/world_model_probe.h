// WorldModelProbe: is a world model good enough to plan with, and when it is not,
// is the fault in the cost (the embedding), the predictor, or the search?
//
// For the evaluation protocol's start/goal pairs (protocol.h: the goal is the
// frame 25 env steps after the start in the same expert episode) it measures
//   * cost ranking: over the expert frames start..goal, the Spearman correlation
//     between the embedding distance ||h(frame) - z_g||^2 and the task's true
//     Distance to the goal (1 = the cost orders states as the task does), and the
//     pooled ROC AUC of the embedding distance for "this frame passes the success
//     test" (1 = every success frame costs less than every other frame);
//   * the predictor: the cost of the expert's own 25 actions rolled through f
//     (its open-loop prediction error, since the goal is where they lead), as a
//     ratio of the start's cost ||z_0 - z_g||^2, and that error split along the
//     start-to-goal displacement (SplitPredictionError: does the model predict too
//     little motion, or motion in the wrong direction?);
//   * the search: one plan call of the planner (by default CEM, K = 300, the
//     LeWM setting), its best model cost against the expert's, and the plan's
//     25 actions executed open loop in the simulator (success, Distance), and the
//     cost of the frame it really reaches, ||h(reached) - z_g||^2: far above the
//     model's cost_plan means the predictor promised a state the plan never reaches.
// "Exploited" pairs are those where the plan's model cost is below the expert's
// but the plan fails while the expert's actions succeed: the model, not the
// search, is wrong there. "Search missed" pairs are the converse: the plan costs
// more than the expert's actions in the model and fails where they succeed, so the
// model ranked the expert's solution better and the planner did not find one as
// good. Both are also reported per tercile of the start's true distance to the
// goal (by_start_distance), since near and far pairs fail for different reasons.
// With a state read-out (ProbeOptions::readout_frames, state_readout.h), the same errors
// in the task's own units: a linear map from embeddings to the task's state, fitted on
// frames of the data set, decodes the goal frame's embedding (the read-out's floor), the
// expert rollout's predicted final embedding (against the goal's state) and the plan's
// (against the state the plan really reaches), column by column.
// With ProbeOptions::candidate_sample, the plan call's own candidates off the expert's path: at its first, last and
// two evenly spaced middle iterations, N of the iteration's K candidates (evenly spaced in its cost order, the
// cheapest first) are executed open loop from the start state, and their three scores compared per pair and
// iteration by Spearman's rho: the model's cost (what the planner ranks by), the real final frame's cost
// ||h(reached) - z_g||^2 (what `oracle_cem --oracle-cost embedding` ranks by) and the task's Distance (what success
// is judged by). rho(model, real) is the predictor's accuracy where the planner searches; rho(model, task) against
// rho(real, task) says which of the two landscapes guides the search better toward the goal.
// One plan call per pair (the evaluation makes two).
#pragma once

#include <memory>
#include <optional>

#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "common/dataset/episode_dataset.h"
#include "common/evaluation/evaluation.h"
#include "common/evaluation/protocol.h"
#include "common/evaluation/state_readout.h"
#include "common/planning/method.h"
#include "common/planning/planner_config.h"

namespace prism {

struct ProbeOptions {
  std::string task;
  nlohmann::json task_options = nlohmann::json::object();  // simulator options (MakeTask)
  Method method = Method::kCem;  // the planner whose plan is probed
  PlannerConfig planner;         // defaults: K = 300 (set by the caller), J = 30, H = 5
  EvalProtocol protocol;
  uint64_t seed = 0;  // picks the pairs (the same as prism eval's seed) and the planner's noise
  int pairs = 50;
  bool progress = false;
  // Also rescore every iteration's candidates of each pair's plan call with bf16 rollouts and compare
  // their ranking with the plan call's own costs (ProbeResult::bf16): the evidence for the bf16
  // precision option (small_gemm.h). Needs a CPU with AVX512-BF16 (else the result says fp32 ran).
  bool compare_bf16 = false;
  // Also score the expert's actions and the returned plan with a second world model over the same encoder
  // (the caller checks EncoderDigest; each model normalises actions with its own scaler), and with the mean of
  // the two models' predicted final embeddings: would a second model, or the two averaged, have been fooled by
  // the plans that exploit the first (ProbeResult::second_opinion)? Null: not run.
  std::shared_ptr<const WorldModel> second_opinion;
  // Fit a state read-out on this many frames of the data set (rows drawn from `seed`, rendered from their
  // simulator states like the probe's own frames; even-numbered episodes fit it, odd-numbered ones measure it)
  // and report every pair's errors through it (ProbeResult::readout). 0: not run.
  int readout_frames = 0;
  // Give the predictor the start's real history (the frames B, 2B, ... env steps before it in its episode, as a
  // later plan call of an episode sees them; at most protocol.history frames when that is > 0; padded with the
  // oldest of them where the episode is shorter or the protocol keeps fewer) instead of
  // the start frame in every slot, as an episode's first plan call sees it (the default). The plan call and both
  // rollouts use it: how much of the error is what one frame cannot show (the agent's velocity, say)?
  bool real_history = false;
  // Execute this many of the plan call's candidates at each of up to four iterations (above; ProbePair::candidates,
  // ProbeResult::candidates). 0: not run. Each costs one open-loop execution, render and encode.
  int candidate_sample = 0;
  // With candidate_sample: also write every executed candidate as an episode of 1 + H*B frames (the start frame, then
  // each step's action and frame, rendered at the data set's image size) to this prism-episodes-v1 file, "kind"
  // "candidates", an episode's expert_success the candidate's latched success: the sequences a plan call searches,
  // as training data for a predictor (each holds exactly one stage-2 window, from the start with a padded history, as
  // the plan call saw it). Written as <path>.tmp and renamed when complete. Empty: not written.
  std::string candidates_out;
};

// One iteration's sampled candidates of one pair's plan call (ProbeOptions::candidate_sample). A rho is absent
// where a score is constant over the sample (e.g. a Distance no candidate changes).
struct CandidateCheck {
  int iteration = 0, candidates = 0;
  std::optional<double> rho_model_real, rho_model_task, rho_real_task;
  // The task's Distance after the sampled candidate the model ranks first, after the one the real frame's cost
  // ranks first, and the sample's lowest and median Distance.
  double task_of_model_best = 0, task_of_real_best = 0, task_min = 0, task_median = 0;
  // With ProbeOptions::second_opinion: the same sample scored by the second model and by the mean of the two models'
  // predicted final embeddings (a two-member ensemble's cost), against the task's Distance, and the Distance after
  // the candidate each ranks first. Would an ensemble order the search's own candidates better than one model?
  std::optional<double> rho_second_task, rho_mean_task, rho_mean_real;
  std::optional<double> task_of_second_best, task_of_mean_best;
  nlohmann::json ToJson() const;
};

// Per probed iteration over all pairs: the medians of the defined rhos (and how many were defined), and the mean of
// each "best" Distance over the start's.
struct CandidateSummary {
  int iteration = 0, pairs = 0;
  int rho_model_real_defined = 0, rho_model_task_defined = 0, rho_real_task_defined = 0;
  double rho_model_real_median = 0, rho_model_task_median = 0, rho_real_task_median = 0;
  double task_of_model_best_ratio_median = 0, task_of_real_best_ratio_median = 0, task_min_ratio_median = 0;
  // With ProbeOptions::second_opinion (CandidateCheck's second-model fields), the same medians; absent without it.
  std::optional<double> rho_second_task_median, rho_mean_task_median, rho_mean_real_median;
  std::optional<double> task_of_second_best_ratio_median, task_of_mean_best_ratio_median;
  nlohmann::json ToJson() const;
};

// How bf16 rollouts rank the plan call's candidates against the planner's own precision, over every
// (pair, iteration): the Spearman correlation of the two cost vectors, the share of the top-k elites
// (planner.topk) both select, and how often both pick the same best candidate.
struct PrecisionAgreement {
  std::string precision;       // what the comparison rollouts ran at: "bf16", or "fp32" where the CPU lacks it
  int rankings = 0;            // (pair, iteration) cost vectors compared
  double spearman_median = 0, spearman_p05 = 0, spearman_min = 0;
  double elite_overlap_mean = 0, elite_overlap_min = 0;
  double same_best = 0;        // fraction of rankings with the same lowest-cost candidate
  nlohmann::json ToJson() const;
};

struct ProbePair {
  int64_t start_row = 0, goal_row = 0;
  double spearman = 0;       // embedding vs true distance over the frames start..goal (0 if undefined)
  double cost_start = 0;     // ||h(start) - z_g||^2
  double cost_expert = 0;    // ||f(expert actions) - z_g||^2
  // cost_expert split along the true displacement u = z_g - z_0 (SplitPredictionError): expert_progress, the share
  // of u the predicted displacement covers (1: all of it; below 1, the model predicts too little motion), and
  // expert_off_axis, the squared part of the error orthogonal to u; cost_expert = (1 - progress)^2 cost_start + off_axis.
  double expert_progress = 0, expert_off_axis = 0;
  // The expert rollout block by block: ||f_b(expert actions) - h(frame start + b B)||^2 for b = 1..H (B env steps per
  // block): does its error arise in the first block or build up over the horizon?
  std::vector<double> expert_block_error;
  // The cost along the expert's path, block by block (b = 1..H): the real frame's, ||h(frame start + b B) - z_g||^2,
  // the expert rollout's prediction of it, ||f_b(expert actions) - z_g||^2, and the object's distance to the goal
  // frame's there (Task::ObjectPositionColumns of the stored states). Where the real cost stays flat until the object
  // is near and the predicted one falls early, the predictor's landscape is wider than the encoder's.
  std::vector<double> expert_block_cost, expert_block_cost_predicted, expert_block_object_distance;
  double start_object_distance = 0;  // the object's distance at the start frame to the goal frame's
  int history_frames = 1;    // distinct real frames in the predictor's history (1: the start frame, padded)
  double cost_plan = 0;      // the model cost of the returned plan (its predicted final embedding)
  double cost_plan_reached = 0;  // ||h(frame the plan really reaches) - z_g||^2
  bool expert_success = false, plan_success = false;  // open loop, 25 steps, success latched
  double expert_distance = 0, plan_distance = 0;      // Task::Distance after the 25 steps
  double start_distance = 0;                          // Task::Distance at the start
  // The executed actions (task units): mean |a| and the fraction of coordinates within 1 % of the task's action
  // box, for the expert's actions and the plan (do the plans a model is fooled by live where the data is thin?).
  double expert_action_abs_mean = 0, plan_action_abs_mean = 0;
  double expert_at_bound = 0, plan_at_bound = 0;
  // With ProbeOptions::second_opinion: the second model's costs of the expert's actions and of the plan, and those
  // of the mean of the two models' final embeddings.
  std::optional<double> second_cost_expert, second_cost_plan, mean_cost_expert, mean_cost_plan;
  // With ProbeOptions::readout_frames, per state column (StateReadout::ColumnErrors): the read-out of the goal
  // frame's embedding against the goal state (the floor), of the expert rollout's predicted final embedding against
  // the goal state, and of the plan's predicted final embedding against the state the plan really reaches.
  std::vector<double> readout_goal_error, readout_expert_error, readout_plan_error;
  // Per block b = 1..H, the read-out of the expert rollout's prediction against the data set's stored state of frame
  // start + b B (the ObservationState recorded at collection, which SetState of its simulator state reproduces).
  std::vector<std::vector<double>> readout_expert_block_error;
  std::vector<CandidateCheck> candidates;  // with ProbeOptions::candidate_sample, one per probed iteration
  nlohmann::json ToJson() const;
};

// The probe's summary over a subset of the pairs: a run of them sorted by start_distance, from lo to hi (pairs at
// the same distance may fall in neighbouring bins, so neighbouring ranges can touch).
struct ProbeBin {
  double start_distance_lo = 0, start_distance_hi = 0;
  int pairs = 0;
  double plan_success_rate = 0, expert_success_rate = 0;
  double exploited = 0, search_missed = 0;  // fractions of the bin's pairs (see above)
  double plan_cost_ratio_median = 0;        // cost_plan / cost_start: what the model promised
  double expert_cost_ratio_median = 0;      // cost_expert / cost_start
  double plan_reached_cost_ratio_median = 0;  // cost_plan_reached / cost_start: what the plan got
  double expert_progress_median = 0;          // median expert_progress
  double expert_off_axis_share_median = 0;    // median expert_off_axis / cost_expert (0 when cost_expert is 0)
  // With the state read-out: per column, the medians of the pairs' readout_*_error (empty otherwise).
  std::vector<double> readout_goal_error_median, readout_expert_error_median, readout_plan_error_median;
  nlohmann::json ToJson() const;
};

// The second model's view of the first model's failures (ProbeOptions::second_opinion). Of the pairs the first
// model's plan exploits (plan cheaper than the expert's actions, plan fails, expert succeeds): the fraction where
// the second model ranks the plan no better than the expert's actions (it would not have been fooled by that
// plan), and the same for the mean of the two models' final embeddings (what a two-member ensemble's cost would
// say). Over all pairs: how often the second model also ranks the plan below the expert's actions.
struct SecondOpinion {
  int exploited_pairs = 0;
  double second_not_fooled = 0, mean_not_fooled = 0;  // fractions of exploited_pairs (0 when there are none)
  double second_plan_below_expert = 0;                // fraction of all pairs
  double mean_plan_below_expert = 0;                  // fraction of all pairs
  nlohmann::json ToJson() const;
};

// The prediction error split along the true displacement: with u = z_goal - z_start and v = z_pred - z_start,
// progress = <v, u> / ||u||^2 and off_axis = ||v - progress u||^2, so that ||z_pred - z_goal||^2 =
// (1 - progress)^2 ||u||^2 + off_axis. For ||u|| = 0 progress is 1 and off_axis = ||v||^2.
struct PredictionErrorSplit {
  double progress = 1, off_axis = 0;
};
PredictionErrorSplit SplitPredictionError(const Eigen::Ref<const Eigen::VectorXf>& z_start,
                                          const Eigen::Ref<const Eigen::VectorXf>& z_pred,
                                          const Eigen::Ref<const Eigen::VectorXf>& z_goal);

// Summaries of the pairs in `bins` groups of (nearly) equal size by start_distance, nearest first.
std::vector<ProbeBin> BinByStartDistance(const std::vector<ProbePair>& pairs, int bins);

// The state read-out's fit and its view of all pairs (ProbeOptions::readout_frames).
struct StateReadoutReport {
  std::vector<std::string> columns;  // Task::ObservationStateNames()
  std::vector<int> angle_columns;    // compared modulo 2 pi, in radians
  int fit_frames = 0, heldout_frames = 0;
  ReadoutQuality heldout;            // on the held-out frames (odd-numbered episodes)
  // Per column, the medians over all pairs of ProbePair's readout_*_error.
  std::vector<double> goal_error_median, expert_error_median, plan_error_median;
  // [b][column]: the medians over all pairs of readout_expert_block_error (blocks 1..H).
  std::vector<std::vector<double>> expert_block_error_median;
  nlohmann::json ToJson() const;
};

struct ProbeResult {
  std::vector<ProbePair> pairs;
  double spearman_mean = 0;            // mean over pairs with a defined correlation
  double success_auc = 0;              // pooled over all frames; 0.5 = chance
  int success_frames = 0, frames = 0;  // frames that pass the success test / all frames scored
  double expert_cost_ratio_median = 0; // median of cost_expert / cost_start
  double plan_below_expert = 0;        // fraction of pairs with cost_plan < cost_expert
  double expert_success_rate = 0, plan_success_rate = 0;
  double exploited = 0;                // fraction: plan cheaper than the expert, plan fails, expert succeeds
  double search_missed = 0;            // fraction: plan dearer than the expert, plan fails, expert succeeds
  std::vector<ProbeBin> by_start_distance;  // terciles of start_distance (BinByStartDistance(pairs, 3))
  double plan_reached_cost_ratio_median = 0;  // median of cost_plan_reached / cost_start (cf. the expert's ratio)
  double expert_progress_median = 0, expert_off_axis_share_median = 0;  // as ProbeBin's, over all pairs
  // Per block b = 1..H, the median over pairs of expert_block_error / cost_start (the last is expert_cost_ratio_median
  // but for the goal frame's own embedding: the same frame, so the same value).
  std::vector<double> expert_block_error_ratio_median;
  // Per block b = 1..H, the medians over pairs of expert_block_cost / cost_start, expert_block_cost_predicted /
  // cost_start and expert_block_object_distance / start_object_distance (1 at the start, 0 at the goal).
  std::vector<double> expert_block_cost_ratio_median, expert_block_cost_predicted_ratio_median,
      expert_block_object_distance_ratio_median;
  double plan_farther_than_start = 0;  // fraction of pairs where the plan ends farther from the goal than it started
  std::optional<PrecisionAgreement> bf16;  // with ProbeOptions::compare_bf16
  std::optional<SecondOpinion> second_opinion;  // with ProbeOptions::second_opinion
  std::optional<StateReadoutReport> readout;    // with ProbeOptions::readout_frames
  // With ProbeOptions::candidate_sample, one per probed iteration; the Distance ratios are over start_distance.
  std::vector<CandidateSummary> candidates;
  double seconds = 0;
  nlohmann::json ToJson() const;
};

StatusOr<ProbeResult> ProbeWorldModel(const ProbeOptions& options, const EpisodeDataset& data, const ModelBundle& models);

}  // namespace prism
