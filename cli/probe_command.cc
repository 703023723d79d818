// prism probe: why a world model does or does not plan (see common/evaluation/world_model_probe.h).
#include <algorithm>
#include <iostream>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "common/evaluation/world_model_probe.h"

namespace prism::cli {
namespace {

struct ProbeArgs {
  std::string task, method = "cem", models, data, planner_json, protocol_json, task_options_json, second_opinion,
      candidates_out;
  int k = 300, pairs = 50, readout_frames = 0, candidates = 0;
  uint64_t seed = 0;
  bool json = false, quiet = false, compare_bf16 = false, real_history = false;
};

int Fail(const std::string& msg, int code = 2) {
  std::cerr << "prism probe: " << msg << "\n";
  return code;
}

int RunProbe(const ProbeArgs& a) {
  ProbeOptions o;
  o.task = a.task;
  if (Status st = ParseMethodAndPlanner(a.method, a.planner_json, &o.method, &o.planner); !st.ok()) return Fail(st.message());
  auto task_options = ParseJsonArg("--task-options", a.task_options_json);
  if (!task_options.ok()) return Fail(task_options.status().message());
  o.task_options = *task_options;
  if (Status st = ApplyProtocolFlag(a.protocol_json, &o.protocol); !st.ok()) return Fail(st.message());
  o.planner.samples = a.k;
  o.seed = a.seed;
  o.pairs = a.pairs;
  o.progress = !a.quiet;
  o.compare_bf16 = a.compare_bf16;
  o.readout_frames = a.readout_frames;
  o.real_history = a.real_history;
  o.candidate_sample = a.candidates;
  o.candidates_out = a.candidates_out;
  const std::string data_path = a.data.empty() ? "data/" + PairSetFile(a.task, o.protocol) : a.data;
  auto data = EpisodeDataset::Open(data_path);
  if (!data.ok()) return Fail(data.status().message(), 1);
  const std::string dir = a.models.empty() ? "models/" + a.task : a.models;
  auto models = ModelBundle::Load(dir, MethodUsesPrior(o.method));  // the probe never runs dp (ProbeWorldModel refuses it)
  if (!models.ok()) return Fail(models.status().ToString(), 1);
  if (!a.second_opinion.empty()) {
    // The two models must share the encoder: the probe feeds the second the first one's embeddings.
    auto d1 = EncoderDigest(dir + "/wm.safetensors");
    if (!d1.ok()) return Fail(d1.status().ToString(), 1);
    auto d2 = EncoderDigest(a.second_opinion);
    if (!d2.ok()) return Fail(d2.status().ToString(), 1);
    if (*d1 != *d2)
      return Fail("--second-opinion " + a.second_opinion + " has another encoder than " + dir +
                  "/wm.safetensors (encoder digests " + d2->substr(0, 12) + " vs " + d1->substr(0, 12) +
                  "); the second opinion must be a predictor over the same frozen encoder", 1);
    auto second = WorldModel::Load(a.second_opinion);
    if (!second.ok()) return Fail(second.status().ToString(), 1);
    o.second_opinion = std::make_shared<const WorldModel>(std::move(*second));
  }
  auto r = ProbeWorldModel(o, **data, *models);
  if (!r.ok()) return Fail(r.status().ToString(), 1);
  nlohmann::json j = r->ToJson();
  j["task"] = a.task;
  j["method"] = a.method;
  j["K"] = o.planner.samples;
  j["seed"] = o.seed;
  j["models"] = dir;
  j["data"] = data_path;
  j["planner"] = o.planner.ToJson();
  j["protocol"] = o.protocol.ToJson();
  j["real_history"] = o.real_history;
  j["candidate_sample"] = o.candidate_sample;
  if (!o.candidates_out.empty()) j["candidates_out"] = o.candidates_out;
  if (!a.second_opinion.empty()) j["second_opinion_model"] = a.second_opinion;
  if (a.json) {
    std::cout << j.dump(2) << "\n";
    return 0;
  }
  std::printf("%s, %d start/goal pairs (seed %llu) from %s, protocol %s, models %s\n", a.task.c_str(), o.pairs,
              static_cast<unsigned long long>(o.seed), data_path.c_str(), o.protocol.Mode().c_str(), dir.c_str());
  std::printf("  cost ranking   Spearman(embedding distance, true distance) along the expert frames: %.3f (1 = same order)\n",
              r->spearman_mean);
  std::printf("                 ROC AUC of the embedding distance for success frames: %.3f (%d of %d frames succeed; 0.5 = chance)\n",
              r->success_auc, r->success_frames, r->frames);
  std::printf("  predictor      expert actions' model cost / start cost, median: %.3f (0 = perfect prediction, 1 = no better than not moving)\n",
              r->expert_cost_ratio_median);
  std::printf("  search         %s K=%d plan cheaper than the expert's actions: %.0f%% of pairs\n", a.method.c_str(),
              o.planner.samples, 100 * r->plan_below_expert);
  std::printf("  open loop      expert actions succeed %.0f%%, the plan succeeds %.0f%%; exploited (plan cheaper, fails, expert succeeds) %.0f%%\n",
              100 * r->expert_success_rate, 100 * r->plan_success_rate, 100 * r->exploited);
  std::printf("                 search missed (plan dearer than the expert's actions, fails, expert succeeds) %.0f%%\n",
              100 * r->search_missed);
  std::printf("  reality        the frame the plan really reaches: cost / start cost, median %.3f (the model promised the plan's cost);\n"
              "                 the plan ends farther from the goal than it started in %.0f%% of pairs\n",
              r->plan_reached_cost_ratio_median, 100 * r->plan_farther_than_start);
  std::printf("  by start distance (terciles): pairs, plan succeeds, exploited, search missed, plan / expert / reached cost ratio\n");
  for (const ProbeBin& b : r->by_start_distance)
    std::printf("    %8.3f - %-8.3f %3d  %3.0f%%  %3.0f%%  %3.0f%%   %.3f / %.3f / %.3f\n", b.start_distance_lo, b.start_distance_hi,
                b.pairs, 100 * b.plan_success_rate, 100 * b.exploited, 100 * b.search_missed, b.plan_cost_ratio_median,
                b.expert_cost_ratio_median, b.plan_reached_cost_ratio_median);
  if (r->bf16) {
    const PrecisionAgreement& g = *r->bf16;
    std::printf("  precision      %s rollouts rank the plan call's candidates (%d rankings): Spearman median %.4f, p05 %.4f, min %.4f;\n"
                "                 top-%d elites shared %.1f%% (min %.1f%%), same best candidate %.1f%%\n",
                g.precision.c_str(), g.rankings, g.spearman_median, g.spearman_p05, g.spearman_min, o.planner.topk,
                100 * g.elite_overlap_mean, 100 * g.elite_overlap_min, 100 * g.same_best);
  }
  if (r->second_opinion) {
    const SecondOpinion& so = *r->second_opinion;
    std::printf("  second opinion %s: of the %d exploited pairs, it ranks the plan no better than the expert's actions on %.0f%%,\n"
                "                 the mean of the two models' final embeddings on %.0f%%; plan cheaper than the expert's actions "
                "(all pairs): second %.0f%%, mean %.0f%%\n",
                a.second_opinion.c_str(), so.exploited_pairs, 100 * so.second_not_fooled, 100 * so.mean_not_fooled,
                100 * so.second_plan_below_expert, 100 * so.mean_plan_below_expert);
  }
  if (r->readout) {
    const StateReadoutReport& ro = *r->readout;
    std::printf("  state read-out linear, fitted on %d frames, measured on %d held-out frames; per column: held-out R^2,\n"
                "                 median |error| of the goal frame's embedding (the floor), the expert rollout's prediction,\n"
                "                 the plan's prediction against the state it reaches (angles in degrees)\n",
                ro.fit_frames, ro.heldout_frames);
    for (size_t c = 0; c < ro.columns.size(); ++c) {
      const bool angle = std::find(ro.angle_columns.begin(), ro.angle_columns.end(), static_cast<int>(c)) !=
                         ro.angle_columns.end();
      const double unit = angle ? 180.0 / 3.14159265358979323846 : 1.0;
      std::printf("    %-12s R^2 %6.3f   goal %9.3f   expert %9.3f   plan %9.3f\n", ro.columns[c].c_str(), ro.heldout.r2[c],
                  unit * ro.goal_error_median[c], unit * ro.expert_error_median[c], unit * ro.plan_error_median[c]);
    }
  }
  if (!r->candidates.empty()) {
    std::printf("  candidates     %d of the plan call's candidates per probed iteration, executed open loop; medians over pairs of\n"
                "                 Spearman(model cost, real frame's cost), (model cost, task distance), (real frame's cost, task\n"
                "                 distance), and the task distance after the sample's model-best / real-best / nearest candidate\n"
                "                 over the start's\n", o.candidate_sample);
    for (const CandidateSummary& cs : r->candidates)
      std::printf("    iteration %3d  %6.3f  %6.3f  %6.3f   %.3f / %.3f / %.3f\n", cs.iteration, cs.rho_model_real_median,
                  cs.rho_model_task_median, cs.rho_real_task_median, cs.task_of_model_best_ratio_median,
                  cs.task_of_real_best_ratio_median, cs.task_min_ratio_median);
  }
  std::printf("  %.1f s\n", r->seconds);
  return 0;
}

}  // namespace

void RegisterProbe(CLI::App& app) {
  auto a = std::make_shared<ProbeArgs>();
  CLI::App* cmd = app.add_subcommand(
      "probe", "Diagnose a world model on evaluation pairs: cost ranking, prediction error, search vs model failures");
  cmd->add_option("--task", a->task, "pusht or cube")->required();
  cmd->add_option("--method", a->method, "planner whose single plan call is probed (default cem)");
  cmd->add_option("--K", a->k, "candidates per iteration (default 300, the LeWM CEM setting)")->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--pairs", a->pairs, "start/goal pairs (the first N of prism eval's seed)")->check(CLI::Range(1, 100000));
  cmd->add_option("--seed", a->seed, "evaluation seed: picks the pairs and the planner's noise");
  cmd->add_option("--models", a->models, "directory with wm.safetensors (and prior.safetensors) (default models/<task>)");
  cmd->add_option("--data", a->data, "the set the pairs come from (default data/<task>-eval.h5; under protocol pairs "
                                     "\"train\", as --protocol reference, data/<task>-train.h5)");
  cmd->add_option("--protocol", a->protocol_json,
                  std::string(kProtocolFlagHelp) + "; also goal_offset (it must stay the expert comparison's 25)");
  cmd->add_option("--planner", a->planner_json, "planner overrides as JSON, e.g. '{\"iterations\": 10}'");
  cmd->add_option("--task-options", a->task_options_json, "simulator options as JSON (pusht: friction, clip_actions)");
  cmd->add_flag("--compare-bf16", a->compare_bf16,
                "also rescore every iteration's candidates with bf16 rollouts and report how their ranking agrees");
  cmd->add_option("--second-opinion", a->second_opinion,
                  "a second world-model file over the same encoder: how it, and the mean of the two models' final "
                  "embeddings, score the expert's actions and the plan (are the first model's exploits shared?); with "
                  "--candidates also how both rank the executed candidates (a two-member ensemble's order)");
  cmd->add_option("--readout-frames", a->readout_frames,
                  "fit a linear read-out of the task's state from embeddings on N frames of --data and report, per "
                  "state column, the errors of the goal frame, the expert rollout's and the plan's predictions in the "
                  "task's units (0: off; 5000 is plenty)")
      ->check(CLI::Range(0, 1000000));
  cmd->add_flag("--real-history", a->real_history,
                "give the predictor the start's real history (the frames before it in its episode, as a later plan "
                "call sees them) instead of the start frame padded, as an episode's first plan call sees it");
  cmd->add_option("--candidates", a->candidates,
                  "also execute N of the plan call's candidates (evenly spaced in cost order) at its first, last and two "
                  "middle iterations, and rank-correlate their model cost, real final frame's cost and task distance "
                  "(0: off; at most K)")
      ->check(CLI::Range(0, 1 << 20));
  cmd->add_option("--candidates-out", a->candidates_out,
                  "with --candidates: also write every executed candidate as a 26-frame episode (start frame, then each "
                  "step) to this .h5 (kind \"candidates\"; training data for a predictor: the sequences the search visits)");
  cmd->add_flag("--json", a->json, "print JSON with per-pair records");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a] { SetExitCode(RunProbe(*a)); });
}

}  // namespace prism::cli
