#include "train/predictor_trainer.h"

#include <chrono>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/dataset/episode_dataset.h"
#include "common/dataset/latent_cache.h"
#include "common/nn/model_io.h"
#include "common/nn/world_model.h"
#include "common/planning/action_scaler.h"
#include "common/util/build_commit.h"
#include "common/util/file_io.h"
#include "common/util/progress.h"
#include "common/util/random.h"
#include "train/checkpoint.h"
#include "train/episode_split.h"
#include "train/line_plot.h"
#include "train/schedule.h"
#include "train/torch_models.h"

namespace prism::train {
namespace {

namespace fs = std::filesystem;

// Every dataset's frames concatenated: latents (frames, D), normalised actions (frames, A),
// and per frame the first row of its episode.
struct LatentData {
  torch::Tensor z, actions;
  std::vector<int64_t> episode_start;
  std::vector<int64_t> train, val;  // window start rows (global), train and validation episodes
};

// Rows r of one episode that start a window: frames r + H*B must exist and actions r .. r + H*B - 1 be finite.
void AddWindows(int64_t off, int64_t len, int64_t span, std::vector<int64_t>* out) {
  for (int64_t r = off; r + span <= off + len - 1; ++r) out->push_back(r);
}

struct Batch {
  torch::Tensor history;  // (N, h, D)
  torch::Tensor targets;  // (N, H, D)
  torch::Tensor blocks;   // (N, H, B*A)
};

// Gathers windows `starts`; pad[i] selects the padded history for window i.
Batch Gather(const LatentData& d, const WorldModelConfig& c, int horizon, const std::vector<int64_t>& starts,
             const std::vector<uint8_t>& pad) {
  const int64_t n = static_cast<int64_t>(starts.size()), h = c.history, b = c.action_block, a = c.action_dim;
  std::vector<int64_t> hist_rows(n * h), target_rows(n * horizon), action_rows(n * horizon * b);
  for (int64_t i = 0; i < n; ++i) {
    const int64_t r = starts[i], first = d.episode_start[r];
    const int64_t earliest = r - ((r - first) / b) * b;  // the episode's earliest frame on r's grid
    for (int64_t j = 0; j < h; ++j) {
      const int64_t row = r - (h - 1 - j) * b;
      hist_rows[i * h + j] = pad[i] ? r : std::max(row, earliest);
    }
    for (int64_t k = 0; k < horizon; ++k) {
      target_rows[i * horizon + k] = r + (k + 1) * b;
      for (int64_t s = 0; s < b; ++s) action_rows[(i * horizon + k) * b + s] = r + k * b + s;
    }
  }
  auto idx = [](std::vector<int64_t>& v) { return torch::from_blob(v.data(), {static_cast<int64_t>(v.size())}, torch::kLong).clone(); };
  Batch out;
  out.history = d.z.index_select(0, idx(hist_rows)).view({n, h, -1});
  out.targets = d.z.index_select(0, idx(target_rows)).view({n, horizon, -1});
  out.blocks = d.actions.index_select(0, idx(action_rows)).view({n, horizon, b * a});
  return out;
}

struct Losses {
  torch::Tensor pred, rollout;
};

Losses BatchLosses(TorchWorldModel& wm, const Batch& bt, int horizon) {
  const int64_t h = wm->config.history;
  std::vector<torch::Tensor> real, own, preds, outs, targets;
  for (int64_t j = 0; j < h; ++j) {
    real.push_back(bt.history.select(1, j));
    own.push_back(bt.history.select(1, j));
  }
  for (int k = 0; k < horizon; ++k) {
    const torch::Tensor block = bt.blocks.select(1, k);
    preds.push_back(wm->Step(torch::cat(std::vector<torch::Tensor>(real.end() - h, real.end()), 1), block));
    // The first open-loop step has the same (real) history as the teacher-forced one: computed once.
    own.push_back(k == 0 ? preds.back() : wm->Step(torch::cat(std::vector<torch::Tensor>(own.end() - h, own.end()), 1), block));
    outs.push_back(own.back());
    targets.push_back(bt.targets.select(1, k));
    real.push_back(bt.targets.select(1, k));
  }
  const torch::Tensor t = torch::stack(targets);
  return {torch::mse_loss(torch::stack(preds), t), torch::mse_loss(torch::stack(outs), t)};
}

// Draws batch `step`: window indices and pad flags from DeriveKey(seed, step) only.
void DrawBatch(uint64_t seed, long step, const std::vector<int64_t>& pool, int batch, double pad_p,
               std::vector<int64_t>* starts, std::vector<uint8_t>* pad) {
  std::mt19937_64 rng(DeriveKey({seed, 0x57A6E2ull, static_cast<uint64_t>(step)}));
  std::uniform_int_distribution<size_t> pick(0, pool.size() - 1);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  starts->resize(batch);
  pad->resize(batch);
  for (int i = 0; i < batch; ++i) {
    (*starts)[i] = pool[pick(rng)];
    (*pad)[i] = u(rng) < pad_p ? 1 : 0;
  }
}

struct ValResult {
  double pred = 0, rollout = 0;
};

ValResult Validate(TorchWorldModel& wm, const LatentData& d, int horizon, const std::vector<int64_t>& val,
                   const std::vector<uint8_t>& val_pad) {
  torch::NoGradGuard ng;
  wm->eval();
  ValResult v;
  int64_t count = 0;
  for (size_t b = 0; b < val.size(); b += 2048) {
    const size_t e = std::min(val.size(), b + 2048);
    std::vector<int64_t> s(val.begin() + b, val.begin() + e);
    std::vector<uint8_t> p(val_pad.begin() + b, val_pad.begin() + e);
    const Losses l = BatchLosses(wm, Gather(d, wm->config, horizon, s, p), horizon);
    const double w = static_cast<double>(e - b);
    v.pred += l.pred.item<double>() * w;
    v.rollout += l.rollout.item<double>() * w;
    count += static_cast<int64_t>(e - b);
  }
  v.pred /= std::max<int64_t>(1, count);
  v.rollout /= std::max<int64_t>(1, count);
  wm->train();
  return v;
}

}  // namespace

StatusOr<nlohmann::json> TrainPredictor(const PredictorTrainOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (o.data.empty()) return InvalidArgument("train-predictor: at least one --data set is needed");
  if (o.out.empty()) return InvalidArgument("train-predictor: --out is required");
  if (o.batch < 1 || o.windows < o.batch) return InvalidArgument("train-predictor: --windows must be >= --batch >= 1");
  if (o.horizon < 1) return InvalidArgument("train-predictor: --horizon must be >= 1");
  if (o.pad_probability < 0 || o.pad_probability > 1) return InvalidArgument("train-predictor: --pad-probability must be in [0, 1]");
  torch::set_num_threads(std::max(1, o.threads));

  // The frozen stage-1 model (Eigen engine for the latents; libtorch twin for training).
  PRISM_ASSIGN_OR_RETURN(WorldModel eigen_wm, WorldModel::Load(o.encoder));
  if (!eigen_wm.scaler()) return InvalidArgument("train-predictor: '" + o.encoder + "' has no action scaler in its metadata");
  const ActionScaler scaler = *eigen_wm.scaler();
  PRISM_ASSIGN_OR_RETURN(SafetensorsFile enc_file, SafetensorsFile::Load(o.encoder));
  StatusOr<nlohmann::json> prov_or = MetadataJson(enc_file, "provenance");
  const nlohmann::json stage1 = prov_or.ok() && prov_or->is_object() ? *prov_or : nlohmann::json::object();
  const uint64_t split_seed = o.split_seed >= 0 ? static_cast<uint64_t>(o.split_seed) : stage1.value("train_seed", uint64_t{0});
  if (o.predictor_hidden < 0) return InvalidArgument("train-predictor: --predictor-hidden must be > 0");
  if (!o.data_repeat.empty() && o.data_repeat.size() != o.data.size())
    return InvalidArgument("train-predictor: --data-repeat has " + std::to_string(o.data_repeat.size()) +
                           " values for " + std::to_string(o.data.size()) + " --data sets (one per set, in order)");
  for (size_t i = 0; i < o.data_repeat.size(); ++i)
    if (o.data_repeat[i] < 1)
      return InvalidArgument("train-predictor: --data-repeat value " + std::to_string(o.data_repeat[i]) + " for '" +
                             o.data[i] + "' must be >= 1");
  WorldModelConfig c = eigen_wm.config();
  if (o.fresh_predictor && !o.init.empty())
    return InvalidArgument("train-predictor: --fresh-predictor and --init contradict each other (--init would replace "
                           "the fresh predictor's weights)");
  const bool widened = (o.predictor_hidden > 0 && o.predictor_hidden != c.predictor_hidden) || o.fresh_predictor;
  if (widened) {
    if (o.predictor_hidden > 0) c.predictor_hidden = o.predictor_hidden;
    torch::manual_seed(o.seed);  // the fresh predictor's initialisation (header)
  }
  TorchWorldModel wm(c);
  if (!widened) {
    PRISM_RETURN_IF_ERROR(ImportSafetensors(*wm, enc_file));
  } else {  // everything but the predictor from the encoder file
    TorchWorldModel stage1(eigen_wm.config());
    PRISM_RETURN_IF_ERROR(ImportSafetensors(*stage1, enc_file));
    torch::NoGradGuard ng;
    for (auto& [dst, src] : std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>>{
             {wm->encoder.ptr().get(), stage1->encoder.ptr().get()},
             {wm->projector.ptr().get(), stage1->projector.ptr().get()},
             {wm->action_encoder.ptr().get(), stage1->action_encoder.ptr().get()}}) {
      auto dst_params = dst->named_parameters();
      for (const auto& p : src->named_parameters()) dst_params[p.key()].copy_(p.value());
      auto dst_buffers = dst->named_buffers();
      for (const auto& b : src->named_buffers()) dst_buffers[b.key()].copy_(b.value());
    }
  }
  if (!o.init.empty()) {
    PRISM_ASSIGN_OR_RETURN(SafetensorsFile init_file, SafetensorsFile::Load(o.init));
    TorchWorldModel init(c);
    PRISM_RETURN_IF_ERROR(ImportSafetensors(*init, init_file).WithContext("--init '" + o.init + "'"));
    torch::NoGradGuard ng;
    for (auto& [name, src] : std::vector<std::pair<torch::nn::Module*, torch::nn::Module*>>{
             {wm->predictor.ptr().get(), init->predictor.ptr().get()},
             {wm->action_encoder.ptr().get(), init->action_encoder.ptr().get()}}) {
      auto dst_params = name->named_parameters();
      for (const auto& p : src->named_parameters()) dst_params[p.key()].copy_(p.value());
    }
  }
  // Only the predictor and the action encoder train.
  for (auto& p : wm->encoder->parameters()) p.set_requires_grad(false);
  for (auto& p : wm->projector->parameters()) p.set_requires_grad(false);
  std::vector<torch::Tensor> trainable;
  for (auto& p : wm->predictor->parameters()) trainable.push_back(p);
  for (auto& p : wm->action_encoder->parameters()) trainable.push_back(p);

  // Latents of every dataset, cached.
  const fs::path out_dir = fs::path(o.out).parent_path();
  const std::string cache_dir = o.cache_dir.empty() ? (out_dir / "latents").string() : o.cache_dir;
  PRISM_ASSIGN_OR_RETURN(std::string enc_digest, FileDigest(o.encoder));
  LatentData d;
  std::vector<torch::Tensor> zs, acts;
  nlohmann::json sources = nlohmann::json::array();
  const int64_t span = static_cast<int64_t>(o.horizon) * c.action_block;
  int64_t row0 = 0;
  for (size_t di = 0; di < o.data.size(); ++di) {
    const std::string& path = o.data[di];
    const int repeat = o.data_repeat.empty() ? 1 : o.data_repeat[di];
    PRISM_ASSIGN_OR_RETURN(auto ds, EpisodeDataset::Open(path));
    if (ds->action_dim() != c.action_dim || ds->image_size() != c.image_size)
      return InvalidArgument("train-predictor: dataset '" + path + "' (" + std::to_string(ds->image_size()) + " px, A=" +
                             std::to_string(ds->action_dim()) + ") does not match the encoder (" +
                             std::to_string(c.image_size) + " px, A=" + std::to_string(c.action_dim) + ")");
    LatentCacheInfo info;
    PRISM_ASSIGN_OR_RETURN(Eigen::MatrixXf z, CachedLatents(o.encoder, eigen_wm, *ds,
                                                            (fs::path(cache_dir) / LatentCacheName(path, enc_digest)).string(),
                                                            o.threads, o.progress, &info));
    zs.push_back(torch::from_blob(z.data(), {z.cols(), z.rows()}, torch::kFloat32).clone());
    Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> act = ds->actions();
    for (Eigen::Index r = 0; r < act.rows(); ++r) {
      if (!act.row(r).allFinite()) { act.row(r).setZero(); continue; }
      scaler.Transform(act.row(r).data(), 1);
    }
    acts.push_back(torch::from_blob(act.data(), {act.rows(), act.cols()}, torch::kFloat32).clone());
    const std::vector<bool> is_val = ValidationEpisodes(ds->episodes(), o.val_fraction, split_seed);
    std::vector<int64_t> val_here;
    size_t train_before = d.train.size();
    for (int64_t e = 0; e < ds->episodes(); ++e) {
      const int64_t off = row0 + ds->ep_offset()[e], len = ds->ep_len()[e];
      for (int64_t r = 0; r < len; ++r) d.episode_start.push_back(off);
      AddWindows(off, len, span, is_val[e] ? &val_here : &d.train);
    }
    if (repeat > 1) {  // a copy: inserting a vector's own range into it is undefined
      const std::vector<int64_t> listed_once(d.train.begin() + static_cast<std::ptrdiff_t>(train_before), d.train.end());
      for (int k = 1; k < repeat; ++k) d.train.insert(d.train.end(), listed_once.begin(), listed_once.end());
    }
    std::mt19937_64 rng(split_seed ^ 0xBA1ull);
    std::shuffle(val_here.begin(), val_here.end(), rng);
    if (static_cast<int>(val_here.size()) > o.val_windows) val_here.resize(o.val_windows);
    d.val.insert(d.val.end(), val_here.begin(), val_here.end());
    sources.push_back({{"data", path},
                       {"seed", ds->attributes().value("seed", nlohmann::json(nullptr))},
                       {"episodes", ds->episodes()},
                       {"frames", ds->frames()},
                       {"train_windows", (d.train.size() - train_before) / repeat},
                       {"repeat", repeat},
                       {"val_windows", val_here.size()},
                       {"latents", info.ToJson()}});
    row0 += ds->frames();
  }
  d.z = torch::cat(zs, 0);
  d.actions = torch::cat(acts, 0);
  zs.clear();
  acts.clear();
  if (d.train.empty() || d.val.empty())
    return InvalidArgument("train-predictor: the datasets have no training or no validation windows of " +
                           std::to_string(o.horizon) + " blocks");
  std::vector<uint8_t> val_pad(d.val.size());
  for (size_t i = 0; i < d.val.size(); ++i) val_pad[i] = (i % 2 == 1) ? 1 : 0;  // half padded, as in training

  const long total_steps = static_cast<long>(o.windows / o.batch);
  const long eval_every = o.eval_every > 0 ? o.eval_every : std::max(1L, total_steps / 20);
  torch::optim::AdamW opt(trainable, torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));

  // Checkpoint: <stem>.ckpt/ (train/checkpoint.h: model and optim, then state.json).
  const std::string stem = (out_dir / fs::path(o.out).stem()).string();
  CheckpointDir ckpt("train-predictor", stem + ".ckpt");
  const std::vector<CheckpointDir::Item> ckpt_items = {CheckpointDir::Of("model", wm), CheckpointDir::Of("optim", opt)};
  PRISM_RETURN_IF_ERROR(MakeParents(o.out));
  long step = 0;
  double best = INFINITY;
  long best_step = -1;
  nlohmann::json evals = nlohmann::json::array(), best_val = nullptr;
  double prior_seconds = 0;
  // The loss and optimiser options, checked on resume since session 31 (a checkpoint written before holds none and is
  // checked on the rest only).
  nlohmann::json options = {{"lr", o.lr},
                                  {"weight_decay", o.weight_decay},
                                  {"warmup_steps", o.warmup_steps},
                                  {"grad_clip", o.grad_clip},
                                  {"rollout_weight", o.rollout_weight},
                                  {"pad_probability", o.pad_probability},
                                  {"horizon", o.horizon},
                                  {"val_fraction", o.val_fraction},
                                  {"val_windows", o.val_windows},
                                  {"eval_every", eval_every},
                                  {"split_seed", o.split_seed},
                                  {"init", o.init}};
  if (!o.data_repeat.empty()) options["data_repeat"] = o.data_repeat;  // only when set: older checkpoints stay resumable
  if (o.resume && ckpt.HasState()) {
    PRISM_ASSIGN_OR_RETURN(nlohmann::json st, ckpt.ReadState());
    if (st.contains("options") && st["options"] != options)
      return FailedPrecondition("train-predictor: the checkpoint '" + ckpt.path() + "' was made with other options (learning rate, "
                                "schedule, loss weights, horizon, validation, evaluation interval, split seed, --init or --data-repeat); "
                                "rerun without --resume to start over");
    if (st.value("total_steps", -1L) != total_steps || st.value("batch", -1) != o.batch || st.value("seed", uint64_t{0}) != o.seed ||
        st.value("encoder_digest", std::string()) != enc_digest || st.value("data", nlohmann::json()) != nlohmann::json(o.data) ||
        st.value("predictor_hidden", eigen_wm.config().predictor_hidden) != c.predictor_hidden ||
        st.value("fresh_predictor", widened) != widened)
      return FailedPrecondition("train-predictor: the checkpoint '" + ckpt.path() + "' was made with other options (windows, batch, seed, "
                                "encoder, data, predictor width or --fresh-predictor); rerun without --resume to start over");
    PRISM_RETURN_IF_ERROR(ckpt.Load(st, ckpt_items));
    step = st.at("step").get<long>();
    best = st.value("best", static_cast<double>(INFINITY));
    if (st.at("best").is_null()) best = INFINITY;
    best_step = st.value("best_step", -1L);
    evals = st.value("evals", nlohmann::json::array());
    best_val = st.value("best_val", nlohmann::json(nullptr));
    prior_seconds = st.value("seconds", 0.0);
    if (o.progress) std::fprintf(stderr, "train-predictor: resuming at step %ld of %ld\n", step, total_steps);
  }
  const double train_seconds_before = prior_seconds;
  const auto t_train = std::chrono::steady_clock::now();
  auto elapsed = [&] { return prior_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - t_train).count(); };

  auto save_checkpoint = [&]() -> Status {
    const nlohmann::json st = {{"step", step},          {"total_steps", total_steps}, {"batch", o.batch},
                         {"seed", o.seed},         {"encoder_digest", enc_digest}, {"data", o.data},
                         {"predictor_hidden", c.predictor_hidden}, {"fresh_predictor", widened}, {"options", options},
                         {"best", std::isfinite(best) ? nlohmann::json(best) : nlohmann::json(nullptr)},
                         {"best_step", best_step}, {"best_val", best_val},     {"evals", evals},
                         {"seconds", elapsed()}};
    return ckpt.Save(ckpt_items, st);
  };

  auto export_best = [&](const nlohmann::json& val) -> Status {
    nlohmann::json prov = {{"stage", 2},
                           {"stage1", stage1},
                           {"encoder", o.encoder},
                           {"encoder_digest", enc_digest},
                           {"init", o.init.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.init)},
                           {"predictor_hidden", c.predictor_hidden},
                           {"fresh_predictor", widened},
                           {"sources", sources},
                           {"split_seed", split_seed},
                           {"train_seed", split_seed},
                           {"batch_seed", o.seed},
                           {"step", step},
                           {"windows_seen", static_cast<int64_t>(step) * o.batch},
                           {"windows_planned", static_cast<int64_t>(total_steps) * o.batch},
                           {"batch", o.batch},
                           {"lr", o.lr},
                           {"horizon", o.horizon},
                           {"rollout_weight", o.rollout_weight},
                           {"pad_probability", o.pad_probability},
                           {"select_rule", "lowest val_pred + val_rollout (all datasets' validation windows)"},
                           {"val", val},
                           {"git_commit", prism::BuildCommit()}};
    std::map<std::string, std::string> meta = {{"config", c.ToJson().dump()},
                                               {"scaler", scaler.ToJson().dump()},
                                               {"format", "prism-world-model-v1"},
                                               {"provenance", prov.dump()}};
    return ExportSafetensors(*wm, o.out, meta);
  };

  wm->train();
  wm->encoder->eval();  // frozen: BatchNorm statistics never move
  std::vector<int64_t> starts;
  std::vector<uint8_t> pad;
  double sum_pred = 0, sum_roll = 0;
  long count = 0;
  bool out_of_time = false;
  ProgressBar bar("train-predictor", total_steps, o.progress);
  const long first_step = step;
  while (step < total_steps) {
    const double lr = WarmupCosine(o.lr, step, o.warmup_steps, total_steps);
    for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    DrawBatch(o.seed, step, d.train, o.batch, o.pad_probability, &starts, &pad);
    const Losses l = BatchLosses(wm, Gather(d, c, o.horizon, starts, pad), o.horizon);
    torch::Tensor loss = l.pred + o.rollout_weight * l.rollout;
    opt.zero_grad();
    loss.backward();
    torch::nn::utils::clip_grad_norm_(trainable, o.grad_clip);
    opt.step();
    sum_pred += l.pred.item<double>();
    sum_roll += l.rollout.item<double>();
    ++count;
    ++step;
    const double secs_run = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_train).count();
    char note[128];
    std::snprintf(note, sizeof note, "pred %.4f rollout %.4f  %.0f windows/s", sum_pred / count, sum_roll / count,
                  (step - first_step) * static_cast<double>(o.batch) / std::max(secs_run, 1e-9));
    bar.Update(step, note);
    if (step % eval_every == 0 || step == total_steps) {
      // Stops happen only here, at an evaluation step, so a resumed run evaluates (and selects) exactly
      // where an uninterrupted one does.
      out_of_time = (o.max_minutes > 0 &&
                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() > 60 * o.max_minutes) ||
                    (o.stop_after_steps > 0 && step - first_step >= o.stop_after_steps);
      const ValResult v = Validate(wm, d, o.horizon, d.val, val_pad);
      const double select = v.pred + v.rollout;
      nlohmann::json e = {{"step", step},
                          {"windows", static_cast<int64_t>(step) * o.batch},
                          {"train_pred", sum_pred / count},
                          {"train_rollout", sum_roll / count},
                          {"val_pred", v.pred},
                          {"val_rollout", v.rollout},
                          {"val_select", select},
                          {"lr", lr},
                          {"seconds", elapsed()}};
      evals.push_back(e);
      sum_pred = sum_roll = 0;
      count = 0;
      if (select < best) {
        best = select;
        best_step = step;
        best_val = e;
        PRISM_RETURN_IF_ERROR(export_best(e));
      }
      PRISM_RETURN_IF_ERROR(save_checkpoint());
      if (o.progress)
        std::fprintf(stderr, "\nstep %ld: val pred %.5f rollout %.5f%s\n", step, v.pred, v.rollout, best_step == step ? " (best)" : "");
      if (out_of_time) break;
    }
  }
  bar.Finish();

  // Curves from the whole evaluation history (including steps before a resume).
  std::ofstream csv(stem + ".csv");
  if (!csv) return FailedPrecondition("cannot write '" + stem + ".csv'");
  csv << "step,windows,train_pred,train_rollout,val_pred,val_rollout,val_select,lr,seconds\n";
  std::vector<double> xs, trp, vap, trr, var;
  for (const auto& e : evals) {
    csv << e["step"] << "," << e["windows"] << "," << e["train_pred"] << "," << e["train_rollout"] << "," << e["val_pred"]
        << "," << e["val_rollout"] << "," << e["val_select"] << "," << e["lr"] << "," << e["seconds"] << "\n";
    xs.push_back(e["windows"].get<double>() / 1e6);
    trp.push_back(e["train_pred"].get<double>());
    trr.push_back(e["train_rollout"].get<double>());
    vap.push_back(e["val_pred"].get<double>());
    var.push_back(e["val_rollout"].get<double>());
  }
  csv.close();
  LinePlotOptions po;
  po.title = "stage 2 (predictor on cached latents): " + fs::path(o.out).string();
  po.x_label = "windows seen (millions)";
  po.y_label = "MSE";
  po.log_y = true;
  PRISM_RETURN_IF_ERROR(WriteLinePlot(stem + ".png", {{"train pred", xs, trp}, {"val pred", xs, vap},
                                                      {"train rollout", xs, trr}, {"val rollout", xs, var}}, po));
  const double run_secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_train).count();
  int64_t params = 0;
  for (const auto& p : trainable) params += p.numel();
  return nlohmann::json{{"out", o.out},
                        {"windows_seen", static_cast<int64_t>(step) * o.batch},
                        {"steps", step},
                        {"total_steps", total_steps},
                        {"windows_per_second", (step - first_step) * static_cast<double>(o.batch) / std::max(run_secs, 1e-9)},
                        {"best_step", best_step},
                        {"best_val", best_val},
                        {"trainable_params", params},
                        {"sources", sources},
                        {"train_windows", d.train.size()},
                        {"val_windows", d.val.size()},
                        {"seconds", elapsed()},
                        {"seconds_before_resume", train_seconds_before},
                        {"stopped_by_time_limit", out_of_time && step < total_steps},
                        {"stopped_early", out_of_time && step < total_steps}};
}

}  // namespace prism::train
