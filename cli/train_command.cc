// prism train-wm / train-predictor / train-prior / train-dp / recalibrate-wm (see train/world_model_trainer.h,
// train/predictor_trainer.h, train/prior_trainer.h, train/dp_trainer.h).
#include <iostream>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "train/dp_trainer.h"
#include "train/predictor_trainer.h"
#include "train/prior_trainer.h"
#include "train/world_model_trainer.h"

namespace prism::cli {
namespace {

// `base` with the --config flag's JSON object merged on top, parsed by Config::FromJson; the error names --config.
template <typename Config>
StatusOr<Config> ConfigWithOverrides(nlohmann::json base, const std::string& overrides) {
  PRISM_ASSIGN_OR_RETURN(nlohmann::json over, ParseJsonArg("--config", overrides));
  base.merge_patch(over);
  auto config = Config::FromJson(base);
  if (!config.ok()) return InvalidArgument("--config: " + config.status().message());
  return config;
}

struct TrainWmArgs {
  train::WorldModelTrainOptions o;
  std::string task, config_json, select = "pred_rollout";
  bool json = false, quiet = false;
};

int RunTrainWm(TrainWmArgs a) {
  a.o.select_by_total = a.select == "total";
  auto base = WorldModelConfig::ForTask(a.task);
  if (!base.ok()) { std::cerr << "prism train-wm: " << base.status().message() << "\n"; return 2; }
  auto config = ConfigWithOverrides<WorldModelConfig>(base->ToJson(), a.config_json);
  if (!config.ok()) { std::cerr << "prism train-wm: " << config.status().message() << "\n"; return 2; }
  a.o.config = *config;
  a.o.progress = !a.quiet;
  auto r = train::TrainWorldModel(a.o);
  if (!r.ok()) { std::cerr << "prism train-wm: " << r.status().ToString() << "\n"; return 1; }
  if (a.json) std::cout << r->dump(2) << "\n";
  else std::printf("world model -> %s (best epoch %d, val pred + rollout %.4f, %.0f s)\n", a.o.out.c_str(), (*r)["best_epoch"].get<int>(),
                   (*r)["best_val_select"].get<double>(), (*r)["wall_seconds"].get<double>());
  return 0;
}

struct TrainPriorArgs {
  train::PriorTrainOptions o;
  std::string task;
  bool json = false, quiet = false;
};

int RunTrainPrior(TrainPriorArgs a) {
  a.o.progress = !a.quiet;
  auto r = train::TrainPrior(a.o);
  if (!r.ok()) { std::cerr << "prism train-prior: " << r.status().ToString() << "\n"; return 1; }
  if (a.json) std::cout << r->dump(2) << "\n";
  else std::printf("prior head -> %s (best epoch %d, val beta-NLL %.4f, %.0f s)\n", a.o.out.c_str(),
                   (*r)["best_epoch"].get<int>(), (*r)["best_val_nll"].get<double>(), (*r)["wall_seconds"].get<double>());
  return 0;
}

struct TrainPredictorArgs {
  train::PredictorTrainOptions o;
  bool json = false, quiet = false;
};

int RunTrainPredictor(TrainPredictorArgs a) {
  a.o.progress = !a.quiet;
  auto r = train::TrainPredictor(a.o);
  if (!r.ok()) { std::cerr << "prism train-predictor: " << r.status().ToString() << "\n"; return 1; }
  if (a.json) {
    std::cout << r->dump(2) << "\n";
  } else {
    const nlohmann::json& b = (*r)["best_val"];
    std::printf("world model (stage 2) -> %s: %lld windows seen (%.0f windows/s), best at step %ld: val pred %.5f, rollout %.5f%s\n",
                a.o.out.c_str(), static_cast<long long>((*r)["windows_seen"].get<int64_t>()),
                (*r)["windows_per_second"].get<double>(), (*r)["best_step"].get<long>(),
                b.is_object() ? b["val_pred"].get<double>() : NAN, b.is_object() ? b["val_rollout"].get<double>() : NAN,
                (*r)["stopped_by_time_limit"].get<bool>() ? " (stopped by --max-minutes; --resume continues)" : "");
  }
  return 0;
}

struct TrainDpArgs {
  train::DpTrainOptions o;
  std::string config_json;
  bool json = false, quiet = false;
};

int RunTrainDp(TrainDpArgs a) {
  auto config = ConfigWithOverrides<DiffusionPolicyConfig>(a.o.config.ToJson(), a.config_json);
  if (!config.ok()) { std::cerr << "prism train-dp: " << config.status().message() << "\n"; return 2; }
  a.o.config = *config;
  a.o.progress = !a.quiet;
  auto r = train::TrainDiffusionPolicy(a.o);
  if (!r.ok()) { std::cerr << "prism train-dp: " << r.status().ToString() << "\n"; return 1; }
  if (a.json) {
    std::cout << r->dump(2) << "\n";
  } else {
    const nlohmann::json& b = (*r)["best_val"];
    std::printf("diffusion policy -> %s: %ld steps (%.0f samples/s), best at step %ld: val denoise %.5f, action MSE %.5f%s\n",
                a.o.out.c_str(), (*r)["steps"].get<long>(), (*r)["samples_per_second"].get<double>(), (*r)["best_step"].get<long>(),
                b.is_object() ? b["val_denoise"].get<double>() : NAN, b.is_object() ? b["val_action_mse"].get<double>() : NAN,
                (*r)["stopped_by_time_limit"].get<bool>() ? " (stopped by --max-minutes; --resume continues)" : "");
  }
  return 0;
}

struct RecalibrateArgs {
  train::RecalibrateOptions o;
  bool json = false;
};

int RunRecalibrate(const RecalibrateArgs& a) {
  auto r = train::RecalibrateWorldModel(a.o);
  if (!r.ok()) { std::cerr << "prism recalibrate-wm: " << r.status().ToString() << "\n"; return 1; }
  if (a.json) std::cout << r->dump(2) << "\n";
  else
    std::printf("world model -> %s: val pred %.4f -> %.4f, rollout %.4f -> %.4f, SIGReg %.2f -> %.2f (%d batches, %.0f s)\n",
                a.o.out.c_str(), (*r)["before"]["val_pred"].get<double>(), (*r)["after"]["val_pred"].get<double>(),
                (*r)["before"]["val_rollout"].get<double>(), (*r)["after"]["val_rollout"].get<double>(),
                (*r)["before"]["val_sigreg"].get<double>(), (*r)["after"]["val_sigreg"].get<double>(), a.o.batches,
                (*r)["seconds"].get<double>());
  return 0;
}

}  // namespace

void RegisterTrain(CLI::App& app) {
  auto w = std::make_shared<TrainWmArgs>();
  CLI::App* wm = app.add_subcommand("train-wm", "Train the JEPA world model (encoder + predictor) on an HDF5 dataset");
  wm->add_option("--task", w->task, "pusht or cube (default sizes)")->required();
  wm->add_option("--data", w->o.data, "training set (.h5)")->required();
  wm->add_option("--out", w->o.out, "output wm.safetensors (curves go next to it: .csv, .png)")->required();
  wm->add_option("--config", w->config_json, "world-model size overrides as JSON");
  wm->add_option("--epochs", w->o.epochs, "epochs")->check(CLI::Range(1, 100000));
  wm->add_option("--steps-per-epoch", w->o.steps_per_epoch, "steps per epoch (0: one pass over the windows)");
  wm->add_option("--batch", w->o.batch, "windows per step")->check(CLI::Range(2, 100000));
  wm->add_option("--window", w->o.window, "frames per training window")->check(CLI::Range(2, 64));
  wm->add_option("--lr", w->o.lr, "AdamW learning rate")->check(CLI::PositiveNumber);
  wm->add_option("--weight-decay", w->o.weight_decay, "AdamW weight decay");
  wm->add_option("--sigreg-lambda", w->o.sigreg_lambda, "SIGReg weight lambda");
  wm->add_option("--rollout-weight", w->o.rollout_weight, "weight of the open-loop rollout loss (0: teacher forcing only)");
  wm->add_option("--warmup", w->o.warmup_steps, "linear warm-up steps");
  wm->add_option("--select", w->select, "checkpoint rule: pred_rollout (validation prediction + rollout error) or total "
                                        "(the whole validation objective, SIGReg included)")
      ->check(CLI::IsMember({"pred_rollout", "total"}));
  wm->add_option("--seed", w->o.seed, "training seed");
  wm->add_option("--threads", w->o.threads, "torch threads (bit-reproducible at 1)")->check(CLI::Range(1, 256));
  wm->add_option("--max-minutes", w->o.max_minutes, "wall-time limit; the best checkpoint so far is kept");
  wm->add_option("--max-frames-in-memory", w->o.max_frames_in_memory,
                 "pixels in memory at once (0: all); larger sets train on a seeded subset of episodes per epoch")
      ->check(CLI::Range(int64_t{0}, int64_t{1} << 40));
  wm->add_option("--stop-after-epochs", w->o.stop_after_epochs, "stop after this many whole epochs in this run (--resume continues)")
      ->check(CLI::Range(0, 1000000));
  wm->add_option("--keep-every", w->o.keep_every,
                 "also export every Nth whole epoch as <out stem>.epoch<N>.safetensors (0: only the best file)")
      ->check(CLI::Range(0, 1000000));
  wm->add_flag("--resume", w->o.resume, "continue from <out stem>.ckpt/ after the last whole epoch (same options required)");
  wm->add_option("--init-from", w->o.init_from,
                 "start from this wm.safetensors' weights (same config) with a fresh optimiser and schedule: a warm restart")
      ->check(CLI::ExistingFile);
  wm->add_flag("--json", w->json, "print a JSON summary");
  wm->add_flag("--quiet", w->quiet, "no progress output");
  wm->callback([w] { SetExitCode(RunTrainWm(*w)); });

  auto p = std::make_shared<TrainPriorArgs>();
  auto q = std::make_shared<TrainPredictorArgs>();
  CLI::App* tp = app.add_subcommand(
      "train-predictor", "Stage 2: train the predictor and action encoder on cached latents of a frozen encoder");
  tp->add_option("--encoder", q->o.encoder, "stage-1 wm.safetensors: frozen encoder, action scaler, sizes")->required();
  tp->add_option("--init", q->o.init, "wm.safetensors whose predictor + action encoder start training (default: --encoder's)");
  tp->add_option("--predictor-hidden", q->o.predictor_hidden,
                 "predictor width; unlike the encoder file's, a fresh predictor of this width is trained (seeded by --seed)")
      ->check(CLI::Range(1, 4096));
  tp->add_flag("--fresh-predictor", q->o.fresh_predictor,
               "a fresh, seeded predictor even at the encoder file's width (a width screen's control); not with --init");
  tp->add_option("--data", q->o.data, "datasets (.h5), repeatable: the expert set, then planner sets")->required();
  tp->add_option("--data-repeat", q->o.data_repeat,
                 "per --data set, in order, how often its training windows are listed (>= 1; default 1 each): a small "
                 "set's share of every batch")
      ->delimiter(',');
  tp->add_option("--out", q->o.out, "output wm.safetensors (curves .csv/.png and the .ckpt/ checkpoint go next to it)")->required();
  tp->add_option("--cache-dir", q->o.cache_dir, "latent caches (default: <out folder>/latents)");
  tp->add_option("--windows", q->o.windows, "training windows seen in total")
      ->check(CLI::Range(int64_t{1}, int64_t{1} << 40))
      ->take_last();
  tp->add_option("--batch", q->o.batch, "windows per step")->check(CLI::Range(1, 1 << 20));
  tp->add_option("--horizon", q->o.horizon, "open-loop rollout blocks per window (the planner's H)")->check(CLI::Range(1, 64));
  tp->add_option("--lr", q->o.lr, "AdamW learning rate")->check(CLI::PositiveNumber);
  tp->add_option("--weight-decay", q->o.weight_decay, "AdamW weight decay");
  tp->add_option("--warmup", q->o.warmup_steps, "linear warm-up steps");
  tp->add_option("--rollout-weight", q->o.rollout_weight, "weight of the open-loop rollout loss");
  tp->add_option("--pad-probability", q->o.pad_probability, "share of windows with a padded history (the planner's first call)")
      ->check(CLI::Range(0.0, 1.0));
  tp->add_option("--val-windows", q->o.val_windows, "validation windows per dataset")->check(CLI::Range(1, 1 << 24));
  tp->add_option("--eval-every", q->o.eval_every, "steps between validation + checkpoint (0: 20 per run)");
  tp->add_option("--split-seed", q->o.split_seed, "episode split seed (default: the encoder's training seed)");
  tp->add_option("--seed", q->o.seed, "batch-draw seed");
  tp->add_option("--threads", q->o.threads, "torch threads (bit-reproducible at 1)")->check(CLI::Range(1, 256));
  tp->add_option("--max-minutes", q->o.max_minutes, "wall-time limit; checkpoints first, --resume continues");
  tp->add_option("--stop-after-steps", q->o.stop_after_steps,
                 "stop at the first evaluation after this many steps in this run (--resume continues)");
  tp->add_flag("--resume", q->o.resume, "continue from <out stem>.ckpt/ (same options required)");
  tp->add_flag("--json", q->json, "print a JSON summary");
  tp->add_flag("--quiet", q->quiet, "no progress bar");
  tp->callback([q] { SetExitCode(RunTrainPredictor(*q)); });

  CLI::App* pr = app.add_subcommand("train-prior", "Train the PRISM action-prior head on frozen world-model features");
  pr->add_option("--task", p->task, "pusht or cube")->required();
  pr->add_option("--data", p->o.data, "training set (.h5)")->required();
  pr->add_option("--wm", p->o.wm, "the frozen world model (wm.safetensors)")->required();
  pr->add_option("--out", p->o.out, "output prior.safetensors")->required();
  pr->add_option("--epochs", p->o.epochs, "epochs (paper: 50)")->check(CLI::Range(1, 100000));
  pr->add_option("--batch", p->o.batch, "batch size (paper: 256)")->check(CLI::Range(1, 100000));
  pr->add_option("--lr", p->o.lr, "AdamW learning rate (paper: 3e-4)")->check(CLI::PositiveNumber);
  pr->add_option("--warmup", p->o.warmup_steps, "linear warm-up steps (paper: 1000)");
  pr->add_option("--horizon", p->o.horizon, "H plan-steps predicted (paper: 5)")->check(CLI::Range(1, 100));
  pr->add_option("--seed", p->o.seed, "training seed");
  pr->add_option("--goal-offset-max", p->o.goal_offset_max,
                 "0 (default, the paper): goal = the episode's final frame; N > 0: goal o ~ U[1, N] frames ahead "
                 "(hindsight goals, an ablation; train/prior_trainer.h)")
      ->check(CLI::Range(0, 100000));
  pr->add_option("--threads", p->o.threads, "threads")->check(CLI::Range(1, 256));
  pr->add_flag("--json", p->json, "print a JSON summary");
  pr->add_flag("--quiet", p->quiet, "no progress output");
  pr->callback([p] { SetExitCode(RunTrainPrior(*p)); });

  auto dp = std::make_shared<TrainDpArgs>();
  CLI::App* td = app.add_subcommand(
      "train-dp", "Train the goal-conditioned Diffusion Policy (method dp) on cached embeddings of a frozen world model");
  td->add_option("--data", dp->o.data, "expert training set (.h5), the world model's")->required();
  td->add_option("--wm", dp->o.wm, "the frozen world model (wm.safetensors)")->required();
  td->add_option("--out", dp->o.out, "output dp.safetensors (curves .csv/.png and the .ckpt/ checkpoint go next to it)")->required();
  td->add_option("--config", dp->config_json,
                 "size overrides as JSON, merged into the defaults, e.g. '{\"unet\": {\"down_dims\": [32, 64, 128]}}'");
  td->add_option("--cache-dir", dp->o.cache_dir, "latent caches (default: <out folder>/latents)");
  td->add_option("--goal-offset", dp->o.goal_offset, "hindsight goals up to this many steps ahead (the protocol's goal_offset)")
      ->check(CLI::Range(1, 10000));
  td->add_option("--steps", dp->o.steps, "optimiser steps")->check(CLI::Range(1L, 100000000L));
  td->add_option("--batch", dp->o.batch, "samples per step")->check(CLI::Range(1, 1 << 20));
  td->add_option("--lr", dp->o.lr, "AdamW learning rate")->check(CLI::PositiveNumber);
  td->add_option("--warmup", dp->o.warmup_steps, "linear warm-up steps");
  td->add_option("--eval-every", dp->o.eval_every, "steps between validation + checkpoint (0: 20 per run)");
  td->add_option("--split-seed", dp->o.split_seed, "episode split seed (default: the world model's training seed)");
  td->add_option("--seed", dp->o.seed, "batch and noise seed");
  td->add_option("--threads", dp->o.threads, "torch threads")->check(CLI::Range(1, 256));
  td->add_option("--max-minutes", dp->o.max_minutes, "wall-time limit; checkpoints first, --resume continues");
  td->add_flag("--resume", dp->o.resume, "continue from <out stem>.ckpt/ (same options required)");
  td->add_flag("--json", dp->json, "print a JSON summary");
  td->add_flag("--quiet", dp->quiet, "no progress bar");
  td->callback([dp] { SetExitCode(RunTrainDp(*dp)); });

  auto r = std::make_shared<RecalibrateArgs>();
  CLI::App* rc = app.add_subcommand("recalibrate-wm", "Re-estimate a world model's BatchNorm statistics on its training set");
  rc->add_option("--wm", r->o.wm, "input wm.safetensors")->required();
  rc->add_option("--data", r->o.data, "the training set it was trained on (.h5)")->required();
  rc->add_option("--out", r->o.out, "output wm.safetensors (may be the input)")->required();
  rc->add_option("--batches", r->o.batches, "training batches averaged")->check(CLI::Range(1, 100000));
  rc->add_option("--batch", r->o.batch, "windows per batch")->check(CLI::Range(2, 100000));
  rc->add_option("--threads", r->o.threads, "torch threads")->check(CLI::Range(1, 256));
  rc->add_flag("--json", r->json, "print a JSON summary");
  rc->callback([r] { SetExitCode(RunRecalibrate(*r)); });
}

}  // namespace prism::cli
