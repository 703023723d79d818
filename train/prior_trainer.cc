#include "train/prior_trainer.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>

#include "common/dataset/episode_dataset.h"
#include "common/dataset/latent_cache.h"
#include "common/nn/world_model.h"
#include "common/util/build_commit.h"
#include "common/util/file_io.h"
#include "common/util/progress.h"
#include "train/line_plot.h"
#include "train/schedule.h"
#include "train/torch_models.h"

namespace prism::train {

torch::Tensor BetaNll(const torch::Tensor& mu, const torch::Tensor& sigma, const torch::Tensor& target, double beta) {
  torch::Tensor nll = (target - mu).square() / (2 * sigma.square()) + torch::log(sigma);
  return (sigma.detach().pow(2 * beta) * nll).mean();
}

StatusOr<nlohmann::json> TrainPrior(const PriorTrainOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  torch::set_num_threads(std::max(1, o.threads));
  torch::manual_seed(o.seed);
  PRISM_ASSIGN_OR_RETURN(auto ds, EpisodeDataset::Open(o.data));
  PRISM_ASSIGN_OR_RETURN(WorldModel wm, WorldModel::Load(o.wm));
  if (!wm.scaler()) return InvalidArgument("train-prior: '" + o.wm + "' has no action scaler in its metadata");
  const WorldModelConfig& wc = wm.config();
  if (wc.image_size != ds->image_size() || wc.action_dim != ds->action_dim())
    return InvalidArgument("train-prior: world model (image " + std::to_string(wc.image_size) + ", A=" +
                           std::to_string(wc.action_dim) + ") does not match dataset '" + o.data + "'");
  const ActionScaler& scaler = *wm.scaler();
  const int d = wc.embed_dim, a = wc.action_dim, hb = o.horizon * wc.action_block;

  // 1. Cache frozen-encoder features of every frame (Eigen engine, parallel over frames).
  const int64_t n = ds->frames();
  PRISM_ASSIGN_OR_RETURN(Eigen::MatrixXf feats, EncodeFrames(wm, *ds, o.threads, o.progress));

  // 2. Samples: every start t whose next H*B actions are all valid; goal = the episode's final frame, or
  //    (goal_offset_max > 0) the frame o ~ U[1, goal_offset_max] after t, clipped to the final frame.
  if (o.goal_offset_max < 0) return InvalidArgument("train-prior: goal_offset_max must be >= 0");
  std::vector<int64_t> order(ds->episodes());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(o.seed ^ 0x9121ull);
  std::shuffle(order.begin(), order.end(), rng);
  const int64_t n_val = std::max<int64_t>(1, static_cast<int64_t>(std::llround(o.val_fraction * ds->episodes())));
  std::vector<bool> is_val(ds->episodes(), false);
  for (int64_t i = 0; i < n_val && i < static_cast<int64_t>(order.size()); ++i) is_val[order[i]] = true;
  std::vector<int64_t> rows[2], goals[2];
  std::mt19937_64 goal_rng(o.seed ^ 0x60a1ull);
  for (int64_t e = 0; e < ds->episodes(); ++e) {
    const int64_t off = ds->ep_offset()[e], len = ds->ep_len()[e];
    for (int64_t t = off; t + hb <= off + len - 1; ++t) {  // actions t .. t+hb-1 exist (the last frame's is NaN)
      rows[is_val[e]].push_back(t);
      const int64_t last = off + len - 1;
      goals[is_val[e]].push_back(o.goal_offset_max == 0 ? last
                                                        : std::min(last, t + std::uniform_int_distribution<int64_t>(
                                                                                 1, o.goal_offset_max)(goal_rng)));
    }
  }
  if (rows[0].empty() || rows[1].empty()) return InvalidArgument("train-prior: dataset too small for a train/val split");
  torch::Tensor z_all = torch::from_blob(feats.data(), {n, d}, torch::kFloat32).clone();
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> act = ds->actions();
  for (Eigen::Index r = 0; r < act.rows(); ++r) {
    if (!act.row(r).allFinite()) act.row(r).setZero();
    else scaler.Transform(act.row(r).data(), 1);
  }
  torch::Tensor act_all = torch::from_blob(act.data(), {act.rows(), a}, torch::kFloat32).clone();
  auto make_set = [&](int which, torch::Tensor* z, torch::Tensor* zg, torch::Tensor* target) {
    torch::Tensor r = torch::tensor(rows[which], torch::kLong), g = torch::tensor(goals[which], torch::kLong);
    *z = z_all.index_select(0, r);
    *zg = z_all.index_select(0, g);
    torch::Tensor idx = r.view({-1, 1}) + torch::arange(hb, torch::kLong).view({1, -1});
    *target = act_all.index_select(0, idx.flatten()).view({r.size(0), hb * a});
  };
  torch::Tensor tz, tzg, ty, vz, vzg, vy;
  make_set(0, &tz, &tzg, &ty);
  make_set(1, &vz, &vzg, &vy);

  // 3. Train.
  PriorHeadConfig pc;
  pc.embed_dim = d;
  pc.horizon = o.horizon;
  pc.action_block = wc.action_block;
  pc.action_dim = a;
  pc.hidden = o.hidden;
  TorchPriorHead head(pc);
  torch::optim::AdamW opt(head->parameters(),
                          torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay).betas({0.9, 0.999}));
  const int64_t n_train = tz.size(0);
  const long steps_per_epoch = (n_train + o.batch - 1) / o.batch, total = steps_per_epoch * o.epochs;
  const std::string stem = (std::filesystem::path(o.out).parent_path() / std::filesystem::path(o.out).stem()).string();
  PRISM_RETURN_IF_ERROR(MakeParents(o.out));
  std::ofstream csv(stem + ".csv");
  if (!csv) return FailedPrecondition("cannot write '" + stem + ".csv'");
  csv << "epoch,step,train_nll,val_nll,val_mse_mu,lr,seconds\n";
  double best = INFINITY;
  int best_epoch = -1;
  long step = 0;
  std::vector<double> ex, tr, va;
  nlohmann::json epochs = nlohmann::json::array();
  ProgressBar bar("train-prior", o.epochs, o.progress);
  for (int epoch = 0; epoch < o.epochs; ++epoch) {
    head->train();
    torch::Tensor perm = torch::randperm(n_train, torch::kLong);
    double sum = 0;
    long count = 0;
    for (long s = 0; s < steps_per_epoch; ++s, ++step) {
      for (auto& g : opt.param_groups())
        static_cast<torch::optim::AdamWOptions&>(g.options()).lr(WarmupCosine(o.lr, step, o.warmup_steps, total));
      torch::Tensor idx = perm.narrow(0, s * o.batch, std::min<int64_t>(o.batch, n_train - s * o.batch));
      auto [mu, sigma] = head->forward(tz.index_select(0, idx), tzg.index_select(0, idx));
      torch::Tensor loss = BetaNll(mu, sigma, ty.index_select(0, idx), o.beta);
      opt.zero_grad();
      loss.backward();
      opt.step();
      sum += loss.item<double>();
      ++count;
    }
    head->eval();
    double vnll, vmse;
    {
      torch::NoGradGuard ng;
      auto [mu, sigma] = head->forward(vz, vzg);
      vnll = BetaNll(mu, sigma, vy, o.beta).item<double>();
      vmse = (mu - vy).square().mean().item<double>();
    }
    const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
    csv << epoch + 1 << "," << step << "," << sum / count << "," << vnll << "," << vmse << ","
        << WarmupCosine(o.lr, step, o.warmup_steps, total) << "," << secs << "\n";
    ex.push_back(epoch + 1);
    tr.push_back(sum / count);
    va.push_back(vnll);
    epochs.push_back({{"epoch", epoch + 1}, {"train_nll", sum / count}, {"val_nll", vnll}, {"val_mse_mu", vmse}});
    char note[80];
    std::snprintf(note, sizeof note, "train %.4f val %.4f (mse %.3f)", sum / count, vnll, vmse);
    bar.Update(epoch + 1, note);
    if (vnll < best) {
      best = vnll;
      best_epoch = epoch + 1;
      nlohmann::json prov = {{"dataset", o.data}, {"dataset_seed", ds->attributes().value("seed", nlohmann::json(nullptr))},
                             {"world_model", o.wm}, {"train_seed", o.seed}, {"epoch", epoch + 1},
                             {"goal", o.goal_offset_max == 0 ? std::string("final frame")
                                                             : "o ~ U[1, " + std::to_string(o.goal_offset_max) + "] ahead"},
                             {"epochs_planned", o.epochs}, {"val_nll", vnll}, {"val_mse_mu", vmse},
                             {"train_nll", sum / count}, {"train_samples", n_train}, {"val_samples", vz.size(0)},
                             {"wall_seconds", secs}, {"git_commit", prism::BuildCommit()}};
      PRISM_RETURN_IF_ERROR(ExportSafetensors(*head, o.out,
                                              {{"config", pc.ToJson().dump()}, {"scaler", scaler.ToJson().dump()},
                                               {"format", "prism-prior-head-v1"}, {"provenance", prov.dump()}}));
    }
  }
  bar.Finish();
  LinePlotOptions po;
  po.title = "prior head: " + o.data;
  po.x_label = "epoch";
  po.y_label = "beta-NLL";
  PRISM_RETURN_IF_ERROR(WriteLinePlot(stem + ".png", {{"train", ex, tr}, {"val", ex, va}}, po));
  int64_t params = 0;
  for (const auto& p : head->parameters()) params += p.numel();
  return nlohmann::json{{"out", o.out}, {"best_epoch", best_epoch}, {"best_val_nll", best}, {"epochs", epochs},
                        {"goal_offset_max", o.goal_offset_max},
                        {"params", params}, {"train_samples", n_train}, {"val_samples", vz.size(0)},
                        {"wall_seconds", std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count()}};
}

}  // namespace prism::train
