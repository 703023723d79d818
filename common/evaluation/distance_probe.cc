#include "common/evaluation/distance_probe.h"

#include <algorithm>
#include <cmath>

#include "common/stats/stats.h"
#include "common/tasks/task.h"
#include "common/util/progress.h"
#include "common/util/random.h"

namespace prism {
namespace {

double ColumnDistance(const Eigen::MatrixXd& states, const std::vector<int>& cols, Eigen::Index a, Eigen::Index b) {
  double sq = 0;
  for (int c : cols) sq += (states(c, a) - states(c, b)) * (states(c, a) - states(c, b));
  return std::sqrt(sq);
}

double MedianOr0(std::vector<double> v) { return v.empty() ? 0.0 : Median(std::move(v)); }

// The profile's bin edges in units of the match radius.
constexpr double kBinEdges[] = {0, 1, 2, 4, 8, INFINITY};
constexpr int kBins = 5;

int BinOf(double distance, double radius) {
  int b = 0;
  while (b + 1 < kBins && distance >= kBinEdges[b + 1] * radius) ++b;
  return b;
}

nlohmann::json ProfileJson(const std::vector<DistanceBin>& bins) {
  nlohmann::json j = nlohmann::json::array();
  for (const DistanceBin& b : bins)
    j.push_back({{"lo", b.lo}, {"hi", std::isinf(b.hi) ? nlohmann::json(nullptr) : nlohmann::json(b.hi)},
                 {"goals", b.goals}, {"median_cost", b.median_cost}});
  return j;
}

}  // namespace

nlohmann::json DistancePreference::ToJson() const {
  return {{"frames", frames},
          {"goals", goals},
          {"match_radius", match_radius},
          {"goals_with_both", goals_with_both},
          {"goals_with_object", goals_with_object},
          {"object_over_agent", object_over_agent},
          {"nearest_object_match", nearest_object_match},
          {"object_match_rate", object_match_rate},
          {"spearman_object", spearman_object},
          {"spearman_agent", spearman_agent},
          {"median_cost_object_match", median_cost_object_match},
          {"median_cost_agent_match", median_cost_agent_match},
          {"median_cost_all", median_cost_all},
          {"object_profile", ProfileJson(object_profile)},
          {"agent_profile", ProfileJson(agent_profile)}};
}

StatusOr<DistancePreference> MeasureDistancePreference(const Eigen::MatrixXf& embeddings, const Eigen::MatrixXd& states,
                                                       const std::vector<int64_t>& episodes,
                                                       const std::vector<int>& object_columns,
                                                       const std::vector<int>& agent_columns, int goals,
                                                       double match_radius) {
  const Eigen::Index n = embeddings.cols();
  if (states.cols() != n || static_cast<Eigen::Index>(episodes.size()) != n)
    return InvalidArgument("distance probe: " + std::to_string(n) + " embeddings but " + std::to_string(states.cols()) +
                           " states and " + std::to_string(episodes.size()) + " episode ids");
  if (goals < 1 || goals > n)
    return InvalidArgument("distance probe: goals must be in [1, " + std::to_string(n) + "] (the frames), got " +
                           std::to_string(goals));
  if (!(match_radius > 0)) return InvalidArgument("distance probe: match_radius must be > 0");
  if (object_columns.empty() || agent_columns.empty())
    return InvalidArgument("distance probe: the task names no object or no agent columns");
  for (const auto* cols : {&object_columns, &agent_columns})
    for (int c : *cols)
      if (c < 0 || c >= states.rows())
        return InvalidArgument("distance probe: column " + std::to_string(c) + " outside the state's " +
                               std::to_string(states.rows()) + " columns");
  if (!embeddings.allFinite() || !states.allFinite()) return InvalidArgument("distance probe: non-finite values");

  DistancePreference r;
  r.frames = static_cast<int>(n);
  r.goals = goals;
  r.match_radius = match_radius;
  double auc_sum = 0, so_sum = 0, sa_sum = 0, rate_sum = 0;
  int nearest_hits = 0, so_n = 0, sa_n = 0, rate_n = 0;
  std::vector<double> med_obj, med_agent, med_all;
  std::vector<double> cost, d_o, d_a, pair_cost, obj_cost, agent_cost;
  std::vector<bool> positive;
  // [bin]: per goal, the goal's median cost in the bin (object and agent profiles); [bin] within a goal: its costs.
  std::vector<std::vector<double>> obj_bin_medians(kBins), agent_bin_medians(kBins), obj_bin(kBins), agent_bin(kBins);
  for (Eigen::Index g = 0; g < goals; ++g) {
    for (int b = 0; b < kBins; ++b) obj_bin[b].clear(), agent_bin[b].clear();
    cost.clear();
    d_o.clear();
    d_a.clear();
    pair_cost.clear();
    positive.clear();
    obj_cost.clear();
    agent_cost.clear();
    double best = INFINITY;
    bool best_is_object = false;
    for (Eigen::Index j = 0; j < n; ++j) {
      if (episodes[static_cast<size_t>(j)] == episodes[static_cast<size_t>(g)]) continue;
      const double c = (embeddings.col(j) - embeddings.col(g)).squaredNorm();
      const double o = ColumnDistance(states, object_columns, j, g), a = ColumnDistance(states, agent_columns, j, g);
      cost.push_back(c);
      d_o.push_back(o);
      d_a.push_back(a);
      obj_bin[BinOf(o, match_radius)].push_back(c);
      agent_bin[BinOf(a, match_radius)].push_back(c);
      const bool object_match = o <= match_radius, agent_match = a <= match_radius && o > 2 * match_radius;
      if (object_match || agent_match) {
        pair_cost.push_back(-c);  // RocAuc: a higher score ranks first, so the lower cost scores higher
        positive.push_back(object_match);
        (object_match ? obj_cost : agent_cost).push_back(c);
      }
      if (c < best) {
        best = c;
        best_is_object = object_match;
      }
    }
    if (cost.empty()) continue;
    nearest_hits += best_is_object;
    rate_sum += static_cast<double>(std::count_if(d_o.begin(), d_o.end(), [&](double o) { return o <= match_radius; })) /
                static_cast<double>(d_o.size());
    ++rate_n;
    if (!obj_cost.empty()) ++r.goals_with_object;
    if (const auto auc = RocAuc(pair_cost, positive)) {
      auc_sum += *auc;
      ++r.goals_with_both;
    }
    if (const auto s = SpearmanCorrelation(cost, d_o)) so_sum += *s, ++so_n;
    if (const auto s = SpearmanCorrelation(cost, d_a)) sa_sum += *s, ++sa_n;
    if (!obj_cost.empty()) med_obj.push_back(Median(obj_cost));
    if (!agent_cost.empty()) med_agent.push_back(Median(agent_cost));
    med_all.push_back(Median(cost));
    for (int b = 0; b < kBins; ++b) {
      if (!obj_bin[b].empty()) obj_bin_medians[b].push_back(Median(obj_bin[b]));
      if (!agent_bin[b].empty()) agent_bin_medians[b].push_back(Median(agent_bin[b]));
    }
  }
  if (rate_n == 0) return InvalidArgument("distance probe: every frame comes from one episode; no goal has a candidate");
  r.object_over_agent = r.goals_with_both > 0 ? auc_sum / r.goals_with_both : 0;
  r.nearest_object_match = static_cast<double>(nearest_hits) / rate_n;
  r.object_match_rate = rate_sum / rate_n;
  r.spearman_object = so_n > 0 ? so_sum / so_n : 0;
  r.spearman_agent = sa_n > 0 ? sa_sum / sa_n : 0;
  r.median_cost_object_match = MedianOr0(med_obj);
  r.median_cost_agent_match = MedianOr0(med_agent);
  r.median_cost_all = MedianOr0(med_all);
  for (int b = 0; b < kBins; ++b) {
    const double lo = kBinEdges[b] * match_radius, hi = kBinEdges[b + 1] * match_radius;
    r.object_profile.push_back({lo, hi, static_cast<int>(obj_bin_medians[b].size()), MedianOr0(obj_bin_medians[b])});
    r.agent_profile.push_back({lo, hi, static_cast<int>(agent_bin_medians[b].size()), MedianOr0(agent_bin_medians[b])});
  }
  return r;
}

StatusOr<DistancePreference> ProbeEmbeddingDistance(const DistanceProbeOptions& o, const EpisodeDataset& data,
                                                    const WorldModel& wm) {
  if (!data.task().empty() && data.task() != o.task)
    return InvalidArgument("distance probe: '" + data.path() + "' was collected for task '" + data.task() + "', not '" +
                           o.task + "'");
  if (data.image_size() != wm.config().image_size)
    return InvalidArgument("distance probe: '" + data.path() + "' holds " + std::to_string(data.image_size()) +
                           " px frames, the world model encodes " + std::to_string(wm.config().image_size) + " px");
  if (o.frames < 2) return InvalidArgument("distance probe: frames must be >= 2");
  if (data.frames() < 1) return InvalidArgument("distance probe: '" + data.path() + "' has no frames");
  PRISM_ASSIGN_OR_RETURN(std::unique_ptr<Task> task, MakeTask(o.task, nlohmann::json::object()));
  const int s = static_cast<int>(data.states().cols());
  if (s != static_cast<int>(task->ObservationStateNames().size()))
    return InvalidArgument("distance probe: '" + data.path() + "' stores " + std::to_string(s) +
                           " state columns, task '" + o.task + "' has " +
                           std::to_string(task->ObservationStateNames().size()));
  std::vector<float> u(static_cast<size_t>(o.frames));
  FillUniform(DeriveKey({o.seed, 0xD157u}), u.data(), u.size());
  const int64_t rows = data.frames();
  Eigen::MatrixXf z_all(wm.embed_dim(), o.frames);
  Eigen::MatrixXd states(s, o.frames);
  std::vector<int64_t> episodes(static_cast<size_t>(o.frames));
  EncoderWorkspace ws;
  Image img;
  Eigen::VectorXf z;
  std::vector<int64_t> row_of(static_cast<size_t>(o.frames));
  for (size_t i = 0; i < row_of.size(); ++i) row_of[i] = std::min<int64_t>(rows - 1, static_cast<int64_t>(u[i] * rows));
  // Read in row order (the pixels are chunked and compressed along rows), fill in draw order.
  std::vector<int> order(static_cast<size_t>(o.frames));
  for (int i = 0; i < o.frames; ++i) order[static_cast<size_t>(i)] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return row_of[static_cast<size_t>(x)] < row_of[static_cast<size_t>(y)]; });
  ProgressBar bar("distance probe: encoding frames", o.frames, o.progress);
  for (int k = 0; k < o.frames; ++k) {
    const int i = order[static_cast<size_t>(k)];
    const int64_t row = row_of[static_cast<size_t>(i)];
    PRISM_RETURN_IF_ERROR(data.ReadImage(row, &img).WithContext("row " + std::to_string(row)));
    PRISM_RETURN_IF_ERROR(wm.Encode(img, &ws, &z));
    z_all.col(i) = z;
    states.col(i) = data.states().row(row).transpose().cast<double>();
    episodes[static_cast<size_t>(i)] = data.EpisodeOfRow(row);
    bar.Update(k + 1);
  }
  bar.Finish();
  return MeasureDistancePreference(z_all, states, episodes, task->ObjectPositionColumns(),
                                   task->AgentPositionColumns(), std::min(o.goals, o.frames), o.match_radius);
}

}  // namespace prism
