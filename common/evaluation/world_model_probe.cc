#include "common/evaluation/world_model_probe.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <deque>
#include <set>

#include "common/latent/latent_planner.h"
#include "common/planning/elites.h"
#include "common/policy/latent_policy.h"
#include "common/stats/stats.h"
#include "common/util/build_commit.h"
#include "common/util/progress.h"
#include "common/util/random.h"

namespace prism {
namespace {

// Executes `steps` env actions (A x steps, raw) from the current state; success is latched. With `recording`, the
// states before and after every step are appended to it as frames at `image_size` (AppendFrame), its
// expert_success the latched success.
StatusOr<bool> ExecuteOpenLoop(Task& task, const Eigen::MatrixXf& actions, const TaskState& goal, double* distance,
                               Episode* recording = nullptr, int image_size = 0) {
  bool success = false;
  Image frame;
  for (Eigen::Index t = 0; t < actions.cols(); ++t) {
    if (recording) PRISM_RETURN_IF_ERROR(AppendFrame(task, image_size, actions.col(t).data(), recording, &frame));
    task.Step(actions.col(t).data());
    success = success || task.IsSuccess(goal);
  }
  if (recording) {
    PRISM_RETURN_IF_ERROR(AppendFrame(task, image_size, nullptr, recording, &frame));
    recording->expert_success = success;
  }
  *distance = task.Distance(goal);
  return success;
}

// Per column, the median of the rows' values (rows of one width; empty when there are none or they are empty).
std::vector<double> ColumnMedians(const std::vector<const std::vector<double>*>& rows) {
  std::vector<double> out;
  if (rows.empty() || rows[0]->empty()) return out;
  for (size_t c = 0; c < rows[0]->size(); ++c) {
    std::vector<double> col;
    for (const auto* r : rows) col.push_back((*r)[c]);
    out.push_back(Median(col));
  }
  return out;
}

// {name: value} over a task's state columns.
nlohmann::json ByColumn(const std::vector<std::string>& names, const std::vector<double>& values) {
  nlohmann::json j = nlohmann::json::object();
  for (size_t c = 0; c < values.size(); ++c) j[c < names.size() ? names[c] : std::to_string(c)] = values[c];
  return j;
}

}  // namespace

nlohmann::json StateReadoutReport::ToJson() const {
  return {{"columns", columns},
          {"angle_columns", angle_columns},
          {"fit_frames", fit_frames},
          {"heldout_frames", heldout_frames},
          {"heldout", heldout.ToJson(columns)},
          {"goal_error_median", ByColumn(columns, goal_error_median)},
          {"expert_error_median", ByColumn(columns, expert_error_median)},
          {"plan_error_median", ByColumn(columns, plan_error_median)},
          {"expert_block_error_median", expert_block_error_median}};  // [block][column], columns in `columns` order
}

nlohmann::json ProbePair::ToJson() const {
  nlohmann::json j = {{"start_row", start_row},           {"goal_row", goal_row},         {"spearman", spearman},
          {"cost_start", cost_start},         {"cost_expert", cost_expert},   {"cost_plan", cost_plan},
          {"expert_success", expert_success}, {"plan_success", plan_success}, {"expert_distance", expert_distance},
          {"plan_distance", plan_distance}, {"start_distance", start_distance},
          {"cost_plan_reached", cost_plan_reached},
          {"expert_action_abs_mean", expert_action_abs_mean}, {"plan_action_abs_mean", plan_action_abs_mean},
          {"expert_at_bound", expert_at_bound},   {"plan_at_bound", plan_at_bound},
          {"expert_progress", expert_progress},   {"expert_off_axis", expert_off_axis},
          {"expert_block_error", expert_block_error},
          {"expert_block_cost", expert_block_cost},
          {"expert_block_cost_predicted", expert_block_cost_predicted},
          {"expert_block_object_distance", expert_block_object_distance},
          {"start_object_distance", start_object_distance},
          {"history_frames", history_frames}};
  if (!readout_goal_error.empty()) {
    j["readout_goal_error"] = readout_goal_error;
    j["readout_expert_error"] = readout_expert_error;
    j["readout_plan_error"] = readout_plan_error;
    j["readout_expert_block_error"] = readout_expert_block_error;
  }
  if (!candidates.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const CandidateCheck& x : candidates) c.push_back(x.ToJson());
    j["candidates"] = c;
  }
  if (second_cost_expert) {
    j["second_cost_expert"] = *second_cost_expert;
    j["second_cost_plan"] = *second_cost_plan;
    j["mean_cost_expert"] = *mean_cost_expert;
    j["mean_cost_plan"] = *mean_cost_plan;
  }
  return j;
}

nlohmann::json SecondOpinion::ToJson() const {
  return {{"exploited_pairs", exploited_pairs},
          {"second_not_fooled", second_not_fooled},
          {"mean_not_fooled", mean_not_fooled},
          {"second_plan_below_expert", second_plan_below_expert},
          {"mean_plan_below_expert", mean_plan_below_expert}};
}

nlohmann::json PrecisionAgreement::ToJson() const {
  return {{"precision", precision},
          {"rankings", rankings},
          {"spearman_median", spearman_median},
          {"spearman_p05", spearman_p05},
          {"spearman_min", spearman_min},
          {"elite_overlap_mean", elite_overlap_mean},
          {"elite_overlap_min", elite_overlap_min},
          {"same_best", same_best}};
}

nlohmann::json ProbeBin::ToJson() const {
  nlohmann::json j = {{"start_distance_lo", start_distance_lo},
          {"start_distance_hi", start_distance_hi},
          {"pairs", pairs},
          {"plan_success_rate", plan_success_rate},
          {"expert_success_rate", expert_success_rate},
          {"exploited", exploited},
          {"search_missed", search_missed},
          {"plan_cost_ratio_median", plan_cost_ratio_median},
          {"expert_cost_ratio_median", expert_cost_ratio_median},
          {"plan_reached_cost_ratio_median", plan_reached_cost_ratio_median},
          {"expert_progress_median", expert_progress_median},
          {"expert_off_axis_share_median", expert_off_axis_share_median}};
  if (!readout_goal_error_median.empty()) {  // per column, in ObservationStateNames() order
    j["readout_goal_error_median"] = readout_goal_error_median;
    j["readout_expert_error_median"] = readout_expert_error_median;
    j["readout_plan_error_median"] = readout_plan_error_median;
  }
  return j;
}

namespace {
// The two failure classes of a pair where the plan fails and the expert's actions succeed: the model ranks
// the plan better than the expert's actions (exploited) or not (the search missed them). One definition for
// the overall rates and the per-tercile ones.
bool FailsWhereExpertSucceeds(const ProbePair& p) { return !p.plan_success && p.expert_success; }
bool Exploited(const ProbePair& p) { return FailsWhereExpertSucceeds(p) && p.cost_plan < p.cost_expert; }
bool SearchMissed(const ProbePair& p) { return FailsWhereExpertSucceeds(p) && p.cost_plan >= p.cost_expert; }
}  // namespace

PredictionErrorSplit SplitPredictionError(const Eigen::Ref<const Eigen::VectorXf>& z_start,
                                          const Eigen::Ref<const Eigen::VectorXf>& z_pred,
                                          const Eigen::Ref<const Eigen::VectorXf>& z_goal) {
  const Eigen::VectorXd u = (z_goal - z_start).cast<double>(), v = (z_pred - z_start).cast<double>();
  PredictionErrorSplit s;
  const double uu = u.squaredNorm();
  if (uu > 0) s.progress = v.dot(u) / uu;
  s.off_axis = (v - s.progress * u).squaredNorm();
  return s;
}

namespace {

double OffAxisShare(const ProbePair& p) { return p.cost_expert > 0 ? p.expert_off_axis / p.cost_expert : 0; }

}  // namespace

std::vector<ProbeBin> BinByStartDistance(const std::vector<ProbePair>& pairs, int bins) {
  std::vector<const ProbePair*> sorted;
  for (const auto& p : pairs) sorted.push_back(&p);
  std::stable_sort(sorted.begin(), sorted.end(),
                   [](const ProbePair* a, const ProbePair* b) { return a->start_distance < b->start_distance; });
  std::vector<ProbeBin> out;
  const size_t n = sorted.size();
  if (bins < 1 || n == 0) return out;
  for (int b = 0; b < bins; ++b) {
    const size_t lo = n * static_cast<size_t>(b) / static_cast<size_t>(bins);
    const size_t hi = n * static_cast<size_t>(b + 1) / static_cast<size_t>(bins);
    if (hi <= lo) continue;
    ProbeBin g;
    g.start_distance_lo = sorted[lo]->start_distance;
    g.start_distance_hi = sorted[hi - 1]->start_distance;
    g.pairs = static_cast<int>(hi - lo);
    std::vector<double> plan_r, expert_r, reached_r, progress, off_share;
    std::vector<const std::vector<double>*> goal_e, expert_e, plan_e;
    for (size_t i = lo; i < hi; ++i) {
      const ProbePair& p = *sorted[i];
      goal_e.push_back(&p.readout_goal_error);
      expert_e.push_back(&p.readout_expert_error);
      plan_e.push_back(&p.readout_plan_error);
      progress.push_back(p.expert_progress);
      off_share.push_back(OffAxisShare(p));
      g.plan_success_rate += p.plan_success;
      g.expert_success_rate += p.expert_success;
      g.exploited += Exploited(p);
      g.search_missed += SearchMissed(p);
      if (p.cost_start > 0) {
        plan_r.push_back(p.cost_plan / p.cost_start);
        expert_r.push_back(p.cost_expert / p.cost_start);
        reached_r.push_back(p.cost_plan_reached / p.cost_start);
      }
    }
    const double m = g.pairs;
    g.plan_success_rate /= m;
    g.expert_success_rate /= m;
    g.exploited /= m;
    g.search_missed /= m;
    g.plan_cost_ratio_median = Median(plan_r);
    g.expert_cost_ratio_median = Median(expert_r);
    g.plan_reached_cost_ratio_median = Median(reached_r);
    g.expert_progress_median = Median(progress);
    g.expert_off_axis_share_median = Median(off_share);
    g.readout_goal_error_median = ColumnMedians(goal_e);
    g.readout_expert_error_median = ColumnMedians(expert_e);
    g.readout_plan_error_median = ColumnMedians(plan_e);
    out.push_back(g);
  }
  return out;
}

namespace {
nlohmann::json OptionalJson(const std::optional<double>& v) { return v ? nlohmann::json(*v) : nlohmann::json(nullptr); }
}  // namespace

nlohmann::json CandidateCheck::ToJson() const {
  nlohmann::json j = {{"iteration", iteration},
          {"candidates", candidates},
          {"rho_model_real", OptionalJson(rho_model_real)},
          {"rho_model_task", OptionalJson(rho_model_task)},
          {"rho_real_task", OptionalJson(rho_real_task)},
          {"task_of_model_best", task_of_model_best},
          {"task_of_real_best", task_of_real_best},
          {"task_min", task_min},
          {"task_median", task_median}};
  if (task_of_mean_best) {
    j["rho_second_task"] = OptionalJson(rho_second_task);
    j["rho_mean_task"] = OptionalJson(rho_mean_task);
    j["rho_mean_real"] = OptionalJson(rho_mean_real);
    j["task_of_second_best"] = *task_of_second_best;
    j["task_of_mean_best"] = *task_of_mean_best;
  }
  return j;
}

nlohmann::json CandidateSummary::ToJson() const {
  nlohmann::json j = {{"iteration", iteration},
          {"pairs", pairs},
          {"rho_model_real_median", rho_model_real_median},
          {"rho_model_real_defined", rho_model_real_defined},
          {"rho_model_task_median", rho_model_task_median},
          {"rho_model_task_defined", rho_model_task_defined},
          {"rho_real_task_median", rho_real_task_median},
          {"rho_real_task_defined", rho_real_task_defined},
          {"task_of_model_best_ratio_median", task_of_model_best_ratio_median},
          {"task_of_real_best_ratio_median", task_of_real_best_ratio_median},
          {"task_min_ratio_median", task_min_ratio_median}};
  if (task_of_mean_best_ratio_median) {
    j["rho_second_task_median"] = OptionalJson(rho_second_task_median);
    j["rho_mean_task_median"] = OptionalJson(rho_mean_task_median);
    j["rho_mean_real_median"] = OptionalJson(rho_mean_real_median);
    j["task_of_second_best_ratio_median"] = *task_of_second_best_ratio_median;
    j["task_of_mean_best_ratio_median"] = *task_of_mean_best_ratio_median;
  }
  return j;
}

nlohmann::json ProbeResult::ToJson() const {
  nlohmann::json p = nlohmann::json::array();
  for (const auto& x : pairs) p.push_back(x.ToJson());
  nlohmann::json j = {{"spearman_mean", spearman_mean},
          {"success_auc", success_auc},
          {"success_frames", success_frames},
          {"frames", frames},
          {"expert_cost_ratio_median", expert_cost_ratio_median},
          {"plan_below_expert", plan_below_expert},
          {"expert_success_rate", expert_success_rate},
          {"plan_success_rate", plan_success_rate},
          {"exploited", exploited},
          {"search_missed", search_missed},
          {"plan_reached_cost_ratio_median", plan_reached_cost_ratio_median},
          {"plan_farther_than_start", plan_farther_than_start},
          {"expert_progress_median", expert_progress_median},
          {"expert_off_axis_share_median", expert_off_axis_share_median},
          {"expert_block_error_ratio_median", expert_block_error_ratio_median},
          {"expert_block_cost_ratio_median", expert_block_cost_ratio_median},
          {"expert_block_cost_predicted_ratio_median", expert_block_cost_predicted_ratio_median},
          {"expert_block_object_distance_ratio_median", expert_block_object_distance_ratio_median},
          {"seconds", seconds},
          {"pairs", p}};
  nlohmann::json bins = nlohmann::json::array();
  for (const auto& b : by_start_distance) bins.push_back(b.ToJson());
  j["by_start_distance"] = bins;
  if (bf16) j["bf16"] = bf16->ToJson();
  if (second_opinion) j["second_opinion"] = second_opinion->ToJson();
  if (readout) j["readout"] = readout->ToJson();
  if (!candidates.empty()) {
    nlohmann::json c = nlohmann::json::array();
    for (const CandidateSummary& x : candidates) c.push_back(x.ToJson());
    j["candidates"] = c;
  }
  return j;
}

namespace {

// The task's ObservationState() (the read-out's target) as a column.
Eigen::VectorXd ObservationVector(const Task& task) {
  const std::vector<float> v = task.ObservationState();
  return Eigen::Map<const Eigen::VectorXf>(v.data(), static_cast<Eigen::Index>(v.size())).cast<double>();
}

// The probe's state read-out (ProbeOptions::readout_frames): rows drawn from the data set by the seed, each
// rendered from its simulator state and encoded as the probe's own frames are; rows of even-numbered episodes fit
// it, rows of odd-numbered ones measure it. Fills *report's fit fields.
template <typename EncodeState>
StatusOr<StateReadout> FitProbeReadout(const ProbeOptions& o, const EpisodeDataset& data, Task& task,
                                       EncodeState& encode_state, std::optional<StateReadoutReport>* report) {
  const int64_t rows = data.frames();
  if (rows < 1) return InvalidArgument("probe: the data set has no frames for the state read-out");
  std::vector<float> u(static_cast<size_t>(o.readout_frames));
  FillUniform(DeriveKey({o.seed, 0x5EAD0u}), u.data(), u.size());
  std::vector<Eigen::VectorXf> fit_z, held_z;
  std::vector<Eigen::VectorXd> fit_s, held_s;
  Eigen::VectorXf z;
  ProgressBar bar("probe state read-out frames", o.readout_frames, o.progress);
  for (int i = 0; i < o.readout_frames; ++i) {
    const int64_t row = std::min<int64_t>(rows - 1, static_cast<int64_t>(u[static_cast<size_t>(i)] * rows));
    const int64_t episode = data.EpisodeOfRow(row);
    PRISM_RETURN_IF_ERROR(encode_state(data.SimState(row), &z).WithContext("read-out row " + std::to_string(row)));
    const Eigen::VectorXd s = ObservationVector(task);
    (episode % 2 == 0 ? fit_z : held_z).push_back(z);
    (episode % 2 == 0 ? fit_s : held_s).push_back(s);
    bar.Update(i + 1);
  }
  bar.Finish();
  auto stack = [](const auto& cols, auto* out) {
    if (cols.empty()) return;
    out->resize(cols[0].size(), static_cast<Eigen::Index>(cols.size()));
    for (size_t i = 0; i < cols.size(); ++i) out->col(static_cast<Eigen::Index>(i)) = cols[i];
  };
  if (fit_z.empty() || held_z.empty())
    return InvalidArgument("probe: none of the " + std::to_string(o.readout_frames) + " read-out frames came from an " +
                           (fit_z.empty() ? "even" : "odd") + "-numbered episode (they fit and measure the read-out); "
                           "draw more, or use a set with more episodes");
  Eigen::MatrixXf fz, hz;
  Eigen::MatrixXd fs, hs;
  stack(fit_z, &fz);
  stack(fit_s, &fs);
  stack(held_z, &hz);
  stack(held_s, &hs);
  const std::vector<int> angles = task.ObservationAngleColumns();
  PRISM_ASSIGN_OR_RETURN(StateReadout readout, StateReadout::Fit(fz, fs, angles));
  StateReadoutReport rep;
  rep.columns = task.ObservationStateNames();
  rep.angle_columns = angles;
  rep.fit_frames = static_cast<int>(fit_z.size());
  rep.heldout_frames = static_cast<int>(held_z.size());
  rep.heldout = MeasureReadout(readout, hz, hs);
  *report = rep;
  return readout;
}

}  // namespace

StatusOr<ProbeResult> ProbeWorldModel(const ProbeOptions& o, const EpisodeDataset& data, const ModelBundle& models) {
  PRISM_RETURN_IF_ERROR(o.planner.Validate());
  if (o.pairs < 1) return InvalidArgument("probe: pairs must be >= 1");
  if (!o.candidates_out.empty() && o.candidate_sample < 1)
    return InvalidArgument("probe: candidates_out needs candidate_sample >= 1 (the candidates it writes)");
  if (o.candidate_sample < 0 || o.candidate_sample > o.planner.samples)
    return InvalidArgument("probe: candidate_sample " + std::to_string(o.candidate_sample) + " must lie in [0, K = " +
                           std::to_string(o.planner.samples) + "]");
  if (MethodIsOracle(o.method) || MethodUsesDiffusionPolicy(o.method))
    return InvalidArgument("probe: " + std::string(MethodName(o.method)) + " makes no plan call over a world model to probe");
  if (!models.world_model) return FailedPrecondition("probe: needs a world model (--models DIR)");
  if (MethodUsesPrior(o.method) && !models.prior)
    return FailedPrecondition("probe: method '" + std::string(MethodName(o.method)) + "' needs prior.safetensors");
  if (!data.task().empty() && data.task() != o.task)
    return InvalidArgument("evaluation set '" + data.path() + "' was collected for task '" + data.task() + "', not '" + o.task + "'");
  const WorldModel& wm = *models.world_model;
  const WorldModelConfig& c = wm.config();
  if (c.action_block != o.planner.action_block)
    return InvalidArgument("probe: planner action_block " + std::to_string(o.planner.action_block) +
                           " differs from the world model's " + std::to_string(c.action_block));
  const int steps = o.planner.horizon * o.planner.action_block;
  if (steps != o.protocol.goal_offset)
    return InvalidArgument("probe: the plan covers " + std::to_string(steps) + " env steps but the goal is " +
                           std::to_string(o.protocol.goal_offset) + " steps ahead; the expert comparison needs them equal");
  const PriorHead* prior = MethodUsesPrior(o.method) ? models.prior.get() : nullptr;
  const std::optional<ActionScaler> scaler = PlannerActionScaler(wm, prior);
  if (!scaler) return InvalidArgument("probe: the world-model file has no 'scaler' metadata and no prior was given");

  const WorldModel* second = o.second_opinion.get();
  std::optional<ActionScaler> second_scaler;
  if (second) {
    const WorldModelConfig& c2 = second->config();
    if (c2.embed_dim != c.embed_dim || c2.history != c.history || c2.action_dim != c.action_dim ||
        c2.action_block != c.action_block)
      return InvalidArgument("probe: the second-opinion model's embed_dim / history / action_dim / action_block differ "
                             "from the world model's");
    second_scaler = PlannerActionScaler(*second, nullptr);
    if (!second_scaler) return InvalidArgument("probe: the second-opinion model's file has no 'scaler' metadata");
  }

  PRISM_ASSIGN_OR_RETURN(std::vector<StartGoal> sgs, ChooseStartGoals(data, o.protocol, o.seed, o.pairs));
  PRISM_ASSIGN_OR_RETURN(std::unique_ptr<Task> task, MakeTask(o.task, o.task_options));
  if (task->action_dim() != c.action_dim)
    return InvalidArgument("world model has action_dim " + std::to_string(c.action_dim) + ", task '" + o.task + "' has " +
                           std::to_string(task->action_dim()));
  const std::vector<int> object_columns = task->ObjectPositionColumns();
  PRISM_ASSIGN_OR_RETURN(auto planner, LatentPlanner::Create(o.method, o.planner, &wm, prior));
  PRISM_RETURN_IF_ERROR(ApplyTaskActionBox(*task, *scaler, planner.get()));
  const int a = c.action_dim, d = c.embed_dim, hist = c.history;
  EncoderWorkspace enc;
  RolloutWorkspace roll;
  Eigen::VectorXf z_goal, z, z_start, history(static_cast<Eigen::Index>(hist) * d), plan;
  Eigen::MatrixXf expert(a, steps), final_z, second_z;
  SecondOpinion opinion;
  const Eigen::VectorXf box_low = task->action_low(), box_high = task->action_high();
  // Mean |a| and the fraction of coordinates within 1 % of the box's width of either bound.
  auto action_stats = [&](const Eigen::MatrixXf& actions, double* abs_mean, double* at_bound) {
    *abs_mean = actions.cwiseAbs().mean();
    int near = 0;
    for (Eigen::Index t = 0; t < actions.cols(); ++t)
      for (Eigen::Index i = 0; i < actions.rows(); ++i) {
        const float tol = 0.01f * (box_high(i) - box_low(i));
        near += actions(i, t) <= box_low(i) + tol || actions(i, t) >= box_high(i) - tol;
      }
    *at_bound = static_cast<double>(near) / static_cast<double>(actions.size());
  };
  int second_below = 0, mean_below = 0, second_ok = 0, mean_ok = 0;
  // The second model's and the mean's costs of raw (unnormalised) actions, given the first model's final embedding.
  auto second_costs = [&](const Eigen::MatrixXf& raw_actions, const Eigen::VectorXf& first_final, double* cost2,
                          double* cost_mean) {
    Eigen::VectorXf n2 = Eigen::Map<const Eigen::VectorXf>(raw_actions.data(), raw_actions.size());
    second_scaler->Transform(n2.data(), steps);
    second->Rollout(history, n2, &roll, &second_z);
    *cost2 = (second_z.col(0) - z_goal).squaredNorm();
    *cost_mean = (0.5f * (first_final + second_z.col(0)) - z_goal).squaredNorm();
  };
  Image img;
  auto encode_state = [&](const TaskState& s, Eigen::VectorXf* out) -> Status {
    PRISM_RETURN_IF_ERROR(task->SetState(s));
    PRISM_RETURN_IF_ERROR(task->Render(c.image_size, &img));
    return wm.Encode(img, &enc, out);
  };

  std::unique_ptr<EpisodeWriter> candidate_writer;
  int64_t candidate_successes = 0;
  if (!o.candidates_out.empty()) {
    task->Reset(0);
    PRISM_ASSIGN_OR_RETURN(candidate_writer,
                           EpisodeWriter::Create(o.candidates_out, data.image_size(), task->action_dim(),
                                                 static_cast<int>(task->ObservationState().size()),
                                                 static_cast<int>(task->GetState().size())));
  }
  // ProbeOptions::candidate_sample: the sampled candidates of up to four of the plan call's iterations, each executed
  // open loop from the start state and scored three ways (world_model_probe.h).
  auto check_candidates = [&](const PlanTrace& trace, const StartGoal& sg, const TaskState& goal,
                              std::vector<CandidateCheck>* out) -> Status {
    const int iters = static_cast<int>(trace.candidates.size());
    std::vector<int> probed;
    for (int q = 0; q < 4 && iters > 0; ++q) {
      const int it = (q * (iters - 1)) / 3;
      if (probed.empty() || probed.back() != it) probed.push_back(it);
    }
    Eigen::MatrixXf raw_c(a, steps);
    Episode rec;
    for (int it : probed) {
      const Eigen::VectorXf& costs = trace.costs[static_cast<size_t>(it)];
      const Eigen::MatrixXf& cands = trace.candidates[static_cast<size_t>(it)];
      const int k = static_cast<int>(costs.size()), n = o.candidate_sample;
      std::vector<int> order(static_cast<size_t>(k));
      for (int j = 0; j < k; ++j) order[static_cast<size_t>(j)] = j;
      std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return costs(x) < costs(y); });
      std::vector<double> model, real, dist, model2, mean2;
      for (int q = 0; q < n; ++q) {
        const int j = order[static_cast<size_t>(n == 1 ? 0 : (static_cast<int64_t>(q) * (k - 1)) / (n - 1))];
        raw_c = Eigen::Map<const Eigen::MatrixXf>(cands.col(j).data(), a, steps);
        scaler->Inverse(raw_c.data(), steps);
        PRISM_RETURN_IF_ERROR(task->SetState(data.SimState(sg.start_row)));
        double distance = 0;
        rec = Episode();
        rec.image_size = data.image_size();
        PRISM_ASSIGN_OR_RETURN(const bool success, ExecuteOpenLoop(*task, raw_c, goal, &distance,
                                                                   candidate_writer ? &rec : nullptr, rec.image_size));
        if (candidate_writer) {
          PRISM_RETURN_IF_ERROR(candidate_writer->Append(rec));
          candidate_successes += success;
        }
        PRISM_RETURN_IF_ERROR(task->Render(c.image_size, &img));
        PRISM_RETURN_IF_ERROR(wm.Encode(img, &enc, &z));
        model.push_back(costs(j));
        real.push_back((z - z_goal).squaredNorm());
        dist.push_back(distance);
        if (second) {  // the first model's final embedding of this candidate, then the second's and the mean's costs
          wm.Rollout(history, cands.col(j), &roll, &final_z);
          const Eigen::VectorXf first_final = final_z.col(0);
          double c2 = 0, cm = 0;
          second_costs(raw_c, first_final, &c2, &cm);
          model2.push_back(c2);
          mean2.push_back(cm);
        }
      }
      CandidateCheck cc;
      cc.iteration = it;
      cc.candidates = n;
      cc.rho_model_real = SpearmanCorrelation(model, real);
      cc.rho_model_task = SpearmanCorrelation(model, dist);
      cc.rho_real_task = SpearmanCorrelation(real, dist);
      const auto argmin = [](const std::vector<double>& v) {
        return static_cast<size_t>(std::min_element(v.begin(), v.end()) - v.begin());
      };
      cc.task_of_model_best = dist[argmin(model)];
      cc.task_of_real_best = dist[argmin(real)];
      cc.task_min = *std::min_element(dist.begin(), dist.end());
      cc.task_median = Median(dist);
      if (second) {
        cc.rho_second_task = SpearmanCorrelation(model2, dist);
        cc.rho_mean_task = SpearmanCorrelation(mean2, dist);
        cc.rho_mean_real = SpearmanCorrelation(mean2, real);
        cc.task_of_second_best = dist[argmin(model2)];
        cc.task_of_mean_best = dist[argmin(mean2)];
      }
      out->push_back(cc);
    }
    return Status::Ok();
  };

  ProbeResult r;
  std::optional<StateReadout> readout;
  if (o.readout_frames > 0) {
    PRISM_ASSIGN_OR_RETURN(readout, FitProbeReadout(o, data, *task, encode_state, &r.readout));
  }
  std::vector<double> pooled_score, ratios, reached_ratios;
  std::vector<bool> pooled_success;
  double spearman_sum = 0;
  int spearman_n = 0, below = 0, exploited = 0, missed = 0, expert_ok = 0, plan_ok = 0, farther = 0;
  std::vector<double> rank_rho, elite_overlap;  // compare_bf16: per (pair, iteration)
  int same_best = 0;
  const auto t0 = std::chrono::steady_clock::now();
  ProgressBar bar("probe " + o.task + " " + std::string(MethodName(o.method)), o.pairs, o.progress);
  for (int i = 0; i < o.pairs; ++i) {
    const StartGoal& sg = sgs[i];
    ProbePair p;
    p.start_row = sg.start_row;
    p.goal_row = sg.goal_row;
    task->Reset(DeriveKey({o.seed, static_cast<uint64_t>(i), 0x7E5E7}));
    const TaskState goal = data.SimState(sg.goal_row);
    PRISM_RETURN_IF_ERROR(encode_state(goal, &z_goal).WithContext("goal row " + std::to_string(sg.goal_row)));
    const Eigen::VectorXd goal_obs = ObservationVector(*task);
    auto readout_error = [&](const Eigen::VectorXf& z_of, const Eigen::VectorXd& truth) {
      const Eigen::VectorXd e = readout->ColumnErrors(z_of, truth);
      return std::vector<double>(e.data(), e.data() + e.size());
    };
    if (readout) p.readout_goal_error = readout_error(z_goal, goal_obs);

    // Cost ranking along the expert's own frames start..goal (the block boundaries' embeddings kept).
    std::vector<double> emb, truth;
    std::vector<Eigen::VectorXf> block_z;
    for (int64_t row = sg.start_row; row <= sg.goal_row; ++row) {
      PRISM_RETURN_IF_ERROR(encode_state(data.SimState(row), &z).WithContext("row " + std::to_string(row)));
      const double cost = (z - z_goal).squaredNorm();
      if (row > sg.start_row && (row - sg.start_row) % c.action_block == 0) block_z.push_back(z);
      if (row == sg.start_row) {
        p.cost_start = cost;
        z_start = z;
      }
      emb.push_back(cost);
      truth.push_back(task->Distance(goal));
      pooled_score.push_back(-cost);  // a lower cost should mean success
      pooled_success.push_back(task->IsSuccess(goal));
    }
    // The predictor's history: the start's embedding and, with --real-history, the real frames every action block
    // before it (the protocol's history, 1 = only z_t, caps them as it does LatentPolicy's; so does the episode's
    // first frame); AssembleHistory pads the other slots with the oldest kept, as at an episode's start.
    std::deque<Eigen::VectorXf> seen{z_start};
    if (o.real_history) {
      const int64_t first = data.ep_offset()[static_cast<size_t>(sg.episode)];
      const int kept = o.protocol.history > 0 ? std::min(o.protocol.history, hist) : hist;
      for (int back = 1; back < kept; ++back) {
        const int64_t row = sg.start_row - static_cast<int64_t>(back) * c.action_block;
        if (row < first) break;
        PRISM_RETURN_IF_ERROR(encode_state(data.SimState(row), &z).WithContext("history row " + std::to_string(row)));
        seen.push_front(z);
        ++p.history_frames;
      }
    }
    AssembleHistory(seen, hist, &history);
    if (auto rho = SpearmanCorrelation(emb, truth)) {
      p.spearman = *rho;
      spearman_sum += *rho;
      ++spearman_n;
    }

    // The object's distance at a row of the data set to the goal frame's (the stored states).
    auto object_distance = [&](int64_t row) {
      double sq = 0;
      for (int col : object_columns) {
        const double diff = data.states()(row, col) - data.states()(sg.goal_row, col);
        sq += diff * diff;
      }
      return std::sqrt(sq);
    };
    p.start_object_distance = object_distance(sg.start_row);

    // The expert's 25 actions: their model cost, then executed open loop.
    for (int t = 0; t < steps; ++t) expert.col(t) = data.actions().row(sg.start_row + t).transpose();
    Eigen::VectorXf normalised = Eigen::Map<const Eigen::VectorXf>(expert.data(), expert.size());
    scaler->Transform(normalised.data(), steps);
    wm.Rollout(history, normalised, &roll, &final_z);
    p.cost_expert = (final_z.col(0) - z_goal).squaredNorm();
    if (readout) p.readout_expert_error = readout_error(final_z.col(0), goal_obs);
    for (size_t b = 0; b < block_z.size(); ++b) {
      const auto pred = roll.trajectory.block((hist + static_cast<Eigen::Index>(b)) * d, 0, d, 1);
      p.expert_block_error.push_back((pred - block_z[b]).squaredNorm());
      p.expert_block_cost.push_back((block_z[b] - z_goal).squaredNorm());
      p.expert_block_cost_predicted.push_back((pred - z_goal).squaredNorm());
      p.expert_block_object_distance.push_back(
          object_distance(sg.start_row + static_cast<int64_t>(b + 1) * c.action_block));
      if (readout) {
        const int64_t row = sg.start_row + static_cast<int64_t>(b + 1) * c.action_block;
        p.readout_expert_block_error.push_back(
            readout_error(pred, data.states().row(row).transpose().cast<double>()));
      }
    }
    const PredictionErrorSplit split = SplitPredictionError(z_start, final_z.col(0), z_goal);
    p.expert_progress = split.progress;
    p.expert_off_axis = split.off_axis;
    if (second) {
      double c2 = 0, cm = 0;
      second_costs(expert, final_z.col(0), &c2, &cm);
      p.second_cost_expert = c2;
      p.mean_cost_expert = cm;
    }
    PRISM_RETURN_IF_ERROR(task->SetState(data.SimState(sg.start_row)));
    PRISM_ASSIGN_OR_RETURN(p.expert_success, ExecuteOpenLoop(*task, expert, goal, &p.expert_distance));
    action_stats(expert, &p.expert_action_abs_mean, &p.expert_at_bound);

    // One plan call, executed open loop.
    PlanCallStats ps;
    PlanTrace trace;
    PRISM_RETURN_IF_ERROR(planner->Plan(history, z_goal, DeriveKey({o.seed, static_cast<uint64_t>(i)}), &plan, &ps,
                                        nullptr, o.compare_bf16 || o.candidate_sample > 0 ? &trace : nullptr));
    if (o.candidate_sample > 0)
      PRISM_RETURN_IF_ERROR(check_candidates(trace, sg, goal, &p.candidates).WithContext("candidates of pair " +
                                                                                         std::to_string(i)));
    for (size_t j = 0; o.compare_bf16 && j < trace.candidates.size(); ++j) {
      wm.Rollout(history, trace.candidates[j], &roll, &final_z, Precision::kBf16);
      const Eigen::VectorXf low = (final_z.colwise() - z_goal).colwise().squaredNorm().transpose();
      const Eigen::VectorXf& ref = trace.costs[j];
      std::vector<double> a32(ref.data(), ref.data() + ref.size()), a16(low.data(), low.data() + low.size());
      rank_rho.push_back(SpearmanCorrelation(a32, a16).value_or(0.0));
      std::vector<int> e32, e16;
      SelectLowest(ref, o.planner.topk, &e32);
      SelectLowest(low, o.planner.topk, &e16);
      const std::set<int> s32(e32.begin(), e32.end());
      int shared = 0;
      for (int c : e16) shared += s32.count(c);
      elite_overlap.push_back(static_cast<double>(shared) / static_cast<double>(e32.size()));
      same_best += e32[0] == e16[0];
    }
    wm.Rollout(history, plan, &roll, &final_z);  // the returned mean's cost (best_cost may be another candidate's)
    p.cost_plan = (final_z.col(0) - z_goal).squaredNorm();
    const Eigen::VectorXf plan_final = final_z.col(0);
    Eigen::MatrixXf raw = Eigen::Map<const Eigen::MatrixXf>(plan.data(), a, steps);
    scaler->Inverse(raw.data(), steps);
    if (second) {
      double c2 = 0, cm = 0;
      second_costs(raw, final_z.col(0), &c2, &cm);
      p.second_cost_plan = c2;
      p.mean_cost_plan = cm;
    }
    PRISM_RETURN_IF_ERROR(task->SetState(data.SimState(sg.start_row)));
    p.start_distance = task->Distance(goal);
    PRISM_ASSIGN_OR_RETURN(p.plan_success, ExecuteOpenLoop(*task, raw, goal, &p.plan_distance));
    if (readout) p.readout_plan_error = readout_error(plan_final, ObservationVector(*task));
    action_stats(raw, &p.plan_action_abs_mean, &p.plan_at_bound);
    PRISM_RETURN_IF_ERROR(task->Render(c.image_size, &img));
    PRISM_RETURN_IF_ERROR(wm.Encode(img, &enc, &z));
    p.cost_plan_reached = (z - z_goal).squaredNorm();

    below += p.cost_plan < p.cost_expert;
    exploited += Exploited(p);
    missed += SearchMissed(p);
    if (second) {
      second_below += *p.second_cost_plan < *p.second_cost_expert;
      mean_below += *p.mean_cost_plan < *p.mean_cost_expert;
      if (Exploited(p)) {
        ++opinion.exploited_pairs;
        second_ok += *p.second_cost_plan >= *p.second_cost_expert;
        mean_ok += *p.mean_cost_plan >= *p.mean_cost_expert;
      }
    }
    expert_ok += p.expert_success;
    plan_ok += p.plan_success;
    farther += p.plan_distance > p.start_distance;
    if (p.cost_start > 0) {
      ratios.push_back(p.cost_expert / p.cost_start);
      reached_ratios.push_back(p.cost_plan_reached / p.cost_start);
    }
    r.pairs.push_back(p);
    bar.Update(i + 1, "plan success " + std::to_string(plan_ok) + "/" + std::to_string(i + 1));
  }
  bar.Finish();
  const double n = o.pairs;
  r.spearman_mean = spearman_n ? spearman_sum / spearman_n : 0;
  r.frames = static_cast<int>(pooled_score.size());
  for (bool s : pooled_success) r.success_frames += s;
  r.success_auc = RocAuc(pooled_score, pooled_success).value_or(0.5);
  r.expert_cost_ratio_median = Median(ratios);
  r.plan_below_expert = below / n;
  r.exploited = exploited / n;
  r.search_missed = missed / n;
  r.by_start_distance = BinByStartDistance(r.pairs, 3);
  if (second) {
    if (opinion.exploited_pairs > 0) {
      opinion.second_not_fooled = static_cast<double>(second_ok) / opinion.exploited_pairs;
      opinion.mean_not_fooled = static_cast<double>(mean_ok) / opinion.exploited_pairs;
    }
    opinion.second_plan_below_expert = second_below / n;
    opinion.mean_plan_below_expert = mean_below / n;
    r.second_opinion = opinion;
  }
  r.plan_reached_cost_ratio_median = Median(reached_ratios);
  {
    std::vector<double> progress, off_share;
    for (const ProbePair& p : r.pairs) {
      progress.push_back(p.expert_progress);
      off_share.push_back(OffAxisShare(p));
    }
    r.expert_progress_median = Median(progress);
    r.expert_off_axis_share_median = Median(off_share);
  }
  if (r.readout) {
    std::vector<const std::vector<double>*> goal_e, expert_e, plan_e;
    for (const ProbePair& p : r.pairs) {
      goal_e.push_back(&p.readout_goal_error);
      expert_e.push_back(&p.readout_expert_error);
      plan_e.push_back(&p.readout_plan_error);
    }
    r.readout->goal_error_median = ColumnMedians(goal_e);
    r.readout->expert_error_median = ColumnMedians(expert_e);
    r.readout->plan_error_median = ColumnMedians(plan_e);
    for (int b = 0; b < o.planner.horizon; ++b) {
      std::vector<const std::vector<double>*> rows;
      for (const ProbePair& p : r.pairs) rows.push_back(&p.readout_expert_block_error[static_cast<size_t>(b)]);
      r.readout->expert_block_error_median.push_back(ColumnMedians(rows));
    }
  }
  for (int b = 0; b < o.planner.horizon; ++b) {
    std::vector<double> ratio;
    for (const ProbePair& p : r.pairs)
      if (p.cost_start > 0) ratio.push_back(p.expert_block_error[static_cast<size_t>(b)] / p.cost_start);
    r.expert_block_error_ratio_median.push_back(Median(ratio));
    std::vector<double> real, predicted, object;
    for (const ProbePair& p : r.pairs) {
      const size_t bi = static_cast<size_t>(b);
      if (p.cost_start > 0) {
        real.push_back(p.expert_block_cost[bi] / p.cost_start);
        predicted.push_back(p.expert_block_cost_predicted[bi] / p.cost_start);
      }
      if (p.start_object_distance > 0) object.push_back(p.expert_block_object_distance[bi] / p.start_object_distance);
    }
    r.expert_block_cost_ratio_median.push_back(real.empty() ? 0.0 : Median(real));
    r.expert_block_cost_predicted_ratio_median.push_back(predicted.empty() ? 0.0 : Median(predicted));
    r.expert_block_object_distance_ratio_median.push_back(object.empty() ? 0.0 : Median(object));
  }
  if (o.candidate_sample > 0 && !r.pairs.empty()) {
    for (size_t q = 0; q < r.pairs[0].candidates.size(); ++q) {
      CandidateSummary cs;
      cs.iteration = r.pairs[0].candidates[q].iteration;
      std::vector<double> mr, mt, rt, mb, rb, mn, st, et, er, sb, eb;
      for (const ProbePair& p : r.pairs) {
        if (q >= p.candidates.size()) continue;
        const CandidateCheck& cc = p.candidates[q];
        ++cs.pairs;
        if (cc.rho_model_real) mr.push_back(*cc.rho_model_real);
        if (cc.rho_model_task) mt.push_back(*cc.rho_model_task);
        if (cc.rho_real_task) rt.push_back(*cc.rho_real_task);
        if (p.start_distance > 0) {
          mb.push_back(cc.task_of_model_best / p.start_distance);
          rb.push_back(cc.task_of_real_best / p.start_distance);
          mn.push_back(cc.task_min / p.start_distance);
          if (cc.task_of_mean_best) {
            sb.push_back(*cc.task_of_second_best / p.start_distance);
            eb.push_back(*cc.task_of_mean_best / p.start_distance);
          }
        }
        if (cc.rho_second_task) st.push_back(*cc.rho_second_task);
        if (cc.rho_mean_task) et.push_back(*cc.rho_mean_task);
        if (cc.rho_mean_real) er.push_back(*cc.rho_mean_real);
      }
      cs.rho_model_real_defined = static_cast<int>(mr.size());
      cs.rho_model_task_defined = static_cast<int>(mt.size());
      cs.rho_real_task_defined = static_cast<int>(rt.size());
      cs.rho_model_real_median = Median(mr);  // Median is 0 for an empty list
      cs.rho_model_task_median = Median(mt);
      cs.rho_real_task_median = Median(rt);
      cs.task_of_model_best_ratio_median = Median(mb);
      cs.task_of_real_best_ratio_median = Median(rb);
      cs.task_min_ratio_median = Median(mn);
      if (second) {
        cs.rho_second_task_median = Median(st);
        cs.rho_mean_task_median = Median(et);
        cs.rho_mean_real_median = Median(er);
        cs.task_of_second_best_ratio_median = Median(sb);
        cs.task_of_mean_best_ratio_median = Median(eb);
      }
      r.candidates.push_back(cs);
    }
  }
  if (candidate_writer) {
    const int64_t written = candidate_writer->episodes();
    nlohmann::json attrs = {{"task", o.task},
                            {"seed", static_cast<int64_t>(o.seed)},
                            {"kind", "candidates"},
                            {"source", data.path()},
                            {"source_seed", data.attributes().value("seed", nlohmann::json(nullptr))},
                            {"method", std::string(MethodName(o.method))},
                            {"K", o.planner.samples},
                            {"planner", o.planner.ToJson()},
                            {"protocol", o.protocol.ToJson()},
                            {"pairs", o.pairs},
                            {"candidate_sample", o.candidate_sample},
                            {"expert_success_rate", written ? static_cast<double>(candidate_successes) / written : 0.0},
                            {"action_dim", task->action_dim()},
                            {"task_options", task->options()},
                            {"render_style", task->render_style()},
                            {"git_commit", prism::BuildCommit()}};
    PRISM_RETURN_IF_ERROR(candidate_writer->Finish(attrs));
  }
  r.plan_farther_than_start = farther / n;
  r.expert_success_rate = expert_ok / n;
  r.plan_success_rate = plan_ok / n;
  if (o.compare_bf16) {
    PrecisionAgreement g;
    g.precision = PrecisionName(wm.RolloutPrecision(Precision::kBf16));
    g.rankings = static_cast<int>(rank_rho.size());
    if (!rank_rho.empty()) {
      std::vector<double> sorted = rank_rho;
      std::sort(sorted.begin(), sorted.end());
      g.spearman_median = Median(rank_rho);
      g.spearman_p05 = sorted[static_cast<size_t>(0.05 * static_cast<double>(sorted.size() - 1))];
      g.spearman_min = sorted.front();
      double sum = 0;
      for (double v : elite_overlap) sum += v;
      g.elite_overlap_mean = sum / static_cast<double>(elite_overlap.size());
      g.elite_overlap_min = *std::min_element(elite_overlap.begin(), elite_overlap.end());
      g.same_best = static_cast<double>(same_best) / static_cast<double>(rank_rho.size());
    }
    r.bf16 = g;
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return r;
}

}  // namespace prism
