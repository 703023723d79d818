#include "train/dp_trainer.h"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include "common/dataset/episode_dataset.h"
#include "common/dataset/latent_cache.h"
#include "common/nn/ddim_sampler.h"
#include "common/nn/model_io.h"
#include "common/nn/safetensors.h"
#include "common/nn/world_model.h"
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

// Every frame's latent (frames, D) and normalised action (frames, A); per frame its episode's last frame.
struct DpData {
  torch::Tensor z, actions;
  std::vector<int64_t> last_frame;
  std::vector<int64_t> train, val;  // sample start rows
};

struct DpBatch {
  torch::Tensor cond;    // (N, 2D)
  torch::Tensor target;  // (N, A, T)
};

// Samples `starts` with goal offsets `offsets`: condition and the edge-padded action chunk.
DpBatch Gather(const DpData& d, int horizon, const std::vector<int64_t>& starts, const std::vector<int64_t>& offsets) {
  const int64_t n = static_cast<int64_t>(starts.size());
  std::vector<int64_t> goal(n), rows(n * horizon);
  for (int64_t i = 0; i < n; ++i) {
    const int64_t t = starts[i], last = d.last_frame[t];
    goal[i] = std::min(t + offsets[i], last);
    for (int64_t k = 0; k < horizon; ++k) rows[i * horizon + k] = std::min(t + k, last - 1);  // last frame: no action
  }
  torch::Tensor s = torch::tensor(starts, torch::kLong), g = torch::tensor(goal, torch::kLong);
  DpBatch b;
  b.cond = torch::cat({d.z.index_select(0, s), d.z.index_select(0, g)}, 1);
  b.target = d.actions.index_select(0, torch::tensor(rows, torch::kLong)).view({n, horizon, -1}).permute({0, 2, 1}).contiguous();
  return b;
}

// Batch `step`'s starts and goal offsets, from DeriveKey(seed, step) only.
void DrawBatch(uint64_t seed, long step, const std::vector<int64_t>& pool, int batch, int goal_offset,
               std::vector<int64_t>* starts, std::vector<int64_t>* offsets) {
  std::mt19937_64 rng(DeriveKey({seed, 0xD1FFB4ull, static_cast<uint64_t>(step)}));
  std::uniform_int_distribution<size_t> pick(0, pool.size() - 1);
  std::uniform_int_distribution<int64_t> off(1, goal_offset);
  starts->resize(batch);
  offsets->resize(batch);
  for (int i = 0; i < batch; ++i) {
    (*starts)[i] = pool[pick(rng)];
    (*offsets)[i] = off(rng);
  }
}

// Noisy inputs for targets x0 at steps k with noise eps: sqrt(a_k) x0 + sqrt(1 - a_k) eps.
torch::Tensor AddNoise(const torch::Tensor& alphas, const torch::Tensor& x0, const torch::Tensor& eps, const torch::Tensor& k) {
  torch::Tensor a = alphas.index_select(0, k).view({-1, 1, 1});
  return a.sqrt() * x0 + (1 - a).sqrt() * eps;
}

}  // namespace

torch::Tensor DdimSampleTorch(TorchConditionalUnet1D& model, const torch::Tensor& cond, torch::Tensor x, int train_steps,
                              int steps) {
  const std::vector<double> ac = SquaredCosineAlphasCumprod(train_steps);
  const std::vector<int> ts = DdimTimesteps(train_steps, steps);
  for (size_t i = 0; i < ts.size(); ++i) {
    const int t = ts[i], prev = i + 1 < ts.size() ? ts[i + 1] : -1;
    torch::Tensor eps = model->forward(x, torch::full({x.size(0)}, static_cast<float>(t)), cond);
    const double a_t = ac[t], a_prev = prev >= 0 ? ac[prev] : 1.0;
    // The same float arithmetic as DdimStep: coefficients rounded to float first.
    const float s_t = static_cast<float>(std::sqrt(a_t)), n_t = static_cast<float>(std::sqrt(1.0 - a_t));
    torch::Tensor x0 = ((x - n_t * eps) / s_t).clamp(-1.0, 1.0);
    x = static_cast<float>(std::sqrt(a_prev)) * x0 + static_cast<float>(std::sqrt(1.0 - a_prev)) * eps;
  }
  return x;
}

StatusOr<nlohmann::json> TrainDiffusionPolicy(const DpTrainOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  if (o.batch < 1 || o.steps < 1) return InvalidArgument("train-dp: --batch and --steps must be >= 1");
  if (o.goal_offset < 1) return InvalidArgument("train-dp: --goal-offset must be >= 1");
  torch::set_num_threads(std::max(1, o.threads));

  PRISM_ASSIGN_OR_RETURN(WorldModel wm, WorldModel::Load(o.wm));
  PRISM_ASSIGN_OR_RETURN(SafetensorsFile wm_file, SafetensorsFile::Load(o.wm));
  StatusOr<nlohmann::json> prov_or = MetadataJson(wm_file, "provenance");
  const nlohmann::json wm_prov = prov_or.ok() && prov_or->is_object() ? *prov_or : nlohmann::json::object();
  const uint64_t split_seed = o.split_seed >= 0 ? static_cast<uint64_t>(o.split_seed) : wm_prov.value("train_seed", uint64_t{0});
  PRISM_ASSIGN_OR_RETURN(std::string wm_digest, FileDigest(o.wm));
  PRISM_ASSIGN_OR_RETURN(std::string encoder_digest, EncoderDigest(o.wm));
  const WorldModelConfig& wc = wm.config();
  DiffusionPolicyConfig pc = o.config;
  pc.embed_dim = wc.embed_dim;
  pc.unet.cond_dim = 2 * wc.embed_dim;
  pc.unet.action_dim = wc.action_dim;
  PRISM_RETURN_IF_ERROR(pc.Validate().WithContext("train-dp"));
  const int horizon = pc.unet.horizon, a = wc.action_dim;

  PRISM_ASSIGN_OR_RETURN(auto ds, EpisodeDataset::Open(o.data));
  if (ds->image_size() != wc.image_size || ds->action_dim() != a)
    return InvalidArgument("train-dp: world model (image " + std::to_string(wc.image_size) + ", A=" + std::to_string(a) +
                           ") does not match dataset '" + o.data + "'");
  const fs::path out_dir = fs::path(o.out).parent_path();
  const std::string cache_dir = o.cache_dir.empty() ? (out_dir / "latents").string() : o.cache_dir;
  LatentCacheInfo cache_info;
  PRISM_ASSIGN_OR_RETURN(Eigen::MatrixXf z, CachedLatents(o.wm, wm, *ds, (fs::path(cache_dir) / LatentCacheName(o.data, wm_digest)).string(),
                                                          o.threads, o.progress, &cache_info));
  DpData d;
  d.z = torch::from_blob(z.data(), {z.cols(), z.rows()}, torch::kFloat32).clone();
  z.resize(0, 0);

  // Split, then the action range from the training episodes only.
  const std::vector<bool> is_val = ValidationEpisodes(ds->episodes(), o.val_fraction, split_seed);
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> act = ds->actions();
  Eigen::MatrixXf train_rows(act.rows(), a);
  Eigen::Index n_train_rows = 0;
  d.last_frame.resize(ds->frames());
  for (int64_t e = 0; e < ds->episodes(); ++e) {
    const int64_t off = ds->ep_offset()[e], len = ds->ep_len()[e];
    for (int64_t t = off; t < off + len; ++t) d.last_frame[t] = off + len - 1;
    for (int64_t t = off; t + 1 < off + len; ++t) {  // frames with an action after them
      (is_val[e] ? d.val : d.train).push_back(t);
      if (!is_val[e] && act.row(t).allFinite()) train_rows.row(n_train_rows++) = act.row(t);
    }
  }
  if (d.train.empty() || d.val.empty()) return InvalidArgument("train-dp: dataset too small for a train/val split");
  PRISM_ASSIGN_OR_RETURN(ActionRange range, ActionRange::Fit(train_rows.topRows(n_train_rows)));
  for (Eigen::Index r = 0; r < act.rows(); ++r)
    for (int i = 0; i < a; ++i) act(r, i) = std::isfinite(act(r, i)) ? std::clamp(range.Normalise(i, act(r, i)), -1.0f, 1.0f) : 0.0f;
  d.actions = torch::from_blob(act.data(), {act.rows(), a}, torch::kFloat32).clone();

  // Fixed validation samples: starts, goal offsets, steps and noise from the split seed.
  std::vector<int64_t> val_starts = d.val, val_offsets;
  {
    std::mt19937_64 rng(DeriveKey({split_seed, 0xD1FFA1ull}));
    std::shuffle(val_starts.begin(), val_starts.end(), rng);
    if (static_cast<int>(val_starts.size()) > o.val_samples) val_starts.resize(o.val_samples);
    std::uniform_int_distribution<int64_t> off(1, o.goal_offset);
    for (size_t i = 0; i < val_starts.size(); ++i) val_offsets.push_back(off(rng));
  }
  const DpBatch val = Gather(d, horizon, val_starts, val_offsets);
  const int64_t n_chunks = std::min<int64_t>(o.val_sample_chunks, static_cast<int64_t>(val_starts.size()));
  const DpBatch val_exact =
      Gather(d, horizon, std::vector<int64_t>(val_starts.begin(), val_starts.begin() + n_chunks), std::vector<int64_t>(n_chunks, o.goal_offset));
  torch::Generator val_gen = torch::make_generator<torch::CPUGeneratorImpl>(DeriveKey({split_seed, 0xD1FFA2ull}));
  const torch::Tensor val_noise = torch::randn(val.target.sizes(), val_gen);
  const torch::Tensor val_k = torch::randint(0, pc.train_steps, {val.target.size(0)}, val_gen, torch::kLong);
  const torch::Tensor val_start_noise = torch::randn(val_exact.target.sizes(), val_gen);

  const std::vector<double> ac_d = SquaredCosineAlphasCumprod(pc.train_steps);
  const torch::Tensor alphas = torch::tensor(std::vector<float>(ac_d.begin(), ac_d.end()), torch::kFloat32);

  torch::manual_seed(o.seed);  // the initial weights
  TorchConditionalUnet1D model(pc.unet), ema(pc.unet);
  {
    torch::NoGradGuard ng;
    auto src = model->named_parameters();
    for (auto& p : ema->named_parameters()) p.value().copy_(src[p.key()]);
  }
  for (auto& p : ema->parameters()) p.set_requires_grad(false);
  torch::optim::AdamW opt(model->parameters(),
                          torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay).betas({0.95, 0.999}));
  const long eval_every = o.eval_every > 0 ? o.eval_every : std::max(1L, o.steps / 20);

  const std::string stem = (out_dir / fs::path(o.out).stem()).string();
  CheckpointDir ckpt("train-dp", stem + ".ckpt");
  const std::vector<CheckpointDir::Item> ckpt_items = {CheckpointDir::Of("model", model), CheckpointDir::Of("ema", ema),
                                                       CheckpointDir::Of("optim", opt)};
  PRISM_RETURN_IF_ERROR(MakeParents(o.out));
  long step = 0;
  double best = INFINITY, prior_seconds = 0;
  long best_step = -1;
  nlohmann::json evals = nlohmann::json::array(), best_val = nullptr;
  const nlohmann::json base_identity = {{"steps", o.steps}, {"batch", o.batch}, {"seed", o.seed}, {"wm_digest", wm_digest},
                                        {"data", o.data}, {"config", pc.ToJson()}, {"goal_offset", o.goal_offset}};
  // The optimiser and validation options, part of the identity since session 31 (a checkpoint written before holds
  // none and is checked on the rest only).
  const nlohmann::json options = {{"lr", o.lr},
                                  {"weight_decay", o.weight_decay},
                                  {"warmup_steps", o.warmup_steps},
                                  {"val_fraction", o.val_fraction},
                                  {"val_samples", o.val_samples},
                                  {"val_sample_chunks", o.val_sample_chunks},
                                  {"eval_every", eval_every},
                                  {"split_seed", o.split_seed}};
  nlohmann::json identity = base_identity;
  identity["options"] = options;
  if (o.resume && ckpt.HasState()) {
    PRISM_ASSIGN_OR_RETURN(nlohmann::json st, ckpt.ReadState());
    nlohmann::json stored = st.value("identity", nlohmann::json());
    if (stored.is_object() && !stored.contains("options")) stored["options"] = options;  // an older checkpoint
    if (stored != identity)
      return FailedPrecondition("train-dp: the checkpoint '" + ckpt.path() + "' was made with other options (steps, batch, seed, "
                                "sizes, goal offset, world model, data, learning rate, schedule or validation); rerun without --resume to start over");
    PRISM_RETURN_IF_ERROR(ckpt.Load(st, ckpt_items));
    step = st.at("step").get<long>();
    best = st.at("best").is_null() ? INFINITY : st.at("best").get<double>();
    best_step = st.value("best_step", -1L);
    evals = st.value("evals", nlohmann::json::array());
    best_val = st.value("best_val", nlohmann::json(nullptr));
    prior_seconds = st.value("seconds", 0.0);
    if (o.progress) std::fprintf(stderr, "train-dp: resuming at step %ld of %ld\n", step, o.steps);
  }
  const auto t_train = std::chrono::steady_clock::now();
  auto elapsed = [&] { return prior_seconds + std::chrono::duration<double>(std::chrono::steady_clock::now() - t_train).count(); };

  auto save_checkpoint = [&]() -> Status {
    nlohmann::json st = {{"identity", identity}, {"step", step},
                         {"best", std::isfinite(best) ? nlohmann::json(best) : nlohmann::json(nullptr)},
                         {"best_step", best_step}, {"best_val", best_val}, {"evals", evals}, {"seconds", elapsed()}};
    return ckpt.Save(ckpt_items, st);
  };

  auto validate = [&](double* denoise, double* action_mse) {
    torch::NoGradGuard ng;
    ema->eval();
    double sum = 0;
    const int64_t n = val.target.size(0), chunk = 512;
    for (int64_t b = 0; b < n; b += chunk) {
      const int64_t m = std::min(chunk, n - b);
      torch::Tensor x0 = val.target.narrow(0, b, m), eps = val_noise.narrow(0, b, m), k = val_k.narrow(0, b, m);
      torch::Tensor pred = ema->forward(AddNoise(alphas, x0, eps, k), k.to(torch::kFloat32), val.cond.narrow(0, b, m));
      sum += (pred - eps).square().mean().item<double>() * static_cast<double>(m);
    }
    *denoise = sum / static_cast<double>(n);
    torch::Tensor sample = DdimSampleTorch(ema, val_exact.cond, val_start_noise.clone(), pc.train_steps, pc.ddim_steps);
    *action_mse = (sample - val_exact.target).narrow(2, 0, pc.execute).square().mean().item<double>();
  };

  auto export_ema = [&](const nlohmann::json& val_entry) -> Status {
    nlohmann::json prov = {{"dataset", o.data}, {"dataset_seed", ds->attributes().value("seed", nlohmann::json(nullptr))},
                           {"world_model", o.wm}, {"world_model_digest", wm_digest}, {"train_seed", o.seed},
                           {"split_seed", split_seed}, {"step", step}, {"steps_planned", o.steps}, {"batch", o.batch},
                           {"lr", o.lr}, {"goal_offset", o.goal_offset},
                           {"goals", "hindsight: the frame o steps ahead in the same episode, o uniform in [1, goal_offset]"},
                           {"select_rule", "lowest validation denoising loss of the EMA weights"},
                           {"val", val_entry}, {"train_samples", d.train.size()}, {"val_samples", d.val.size()},
                           {"git_commit", prism::BuildCommit()}};
    return ExportSafetensors(*ema, o.out,
                             {{"format", "prism-dp-v1"}, {"config", pc.ToJson().dump()}, {"normalizer", range.ToJson().dump()},
                              {"world_model", wm_digest}, {"world_model_encoder", encoder_digest},
                              {"provenance", prov.dump()}});
  };

  model->train();
  std::vector<int64_t> starts, offsets;
  double sum_loss = 0;
  long count = 0;
  bool out_of_time = false;
  ProgressBar bar("train-dp", o.steps, o.progress);
  const long first_step = step;
  while (step < o.steps) {
    const double lr = WarmupCosine(o.lr, step, o.warmup_steps, o.steps);
    for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
    DrawBatch(o.seed, step, d.train, o.batch, o.goal_offset, &starts, &offsets);
    const DpBatch b = Gather(d, horizon, starts, offsets);
    torch::Generator gen = torch::make_generator<torch::CPUGeneratorImpl>(DeriveKey({o.seed, 0xD1FFB5ull, static_cast<uint64_t>(step)}));
    torch::Tensor eps = torch::randn(b.target.sizes(), gen);
    torch::Tensor k = torch::randint(0, pc.train_steps, {o.batch}, gen, torch::kLong);
    torch::Tensor pred = model->forward(AddNoise(alphas, b.target, eps, k), k.to(torch::kFloat32), b.cond);
    torch::Tensor loss = torch::mse_loss(pred, eps);
    opt.zero_grad();
    loss.backward();
    opt.step();
    ++step;
    {
      torch::NoGradGuard ng;
      const double decay = std::clamp(1.0 - std::pow(1.0 + static_cast<double>(step), -0.75), 0.0, 0.9999);
      auto src = model->named_parameters();
      for (auto& p : ema->named_parameters()) p.value().mul_(decay).add_(src[p.key()], 1.0 - decay);
    }
    sum_loss += loss.item<double>();
    ++count;
    const double secs_run = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_train).count();
    char note[96];
    std::snprintf(note, sizeof note, "loss %.4f  %.0f samples/s", sum_loss / count,
                  (step - first_step) * static_cast<double>(o.batch) / std::max(secs_run, 1e-9));
    bar.Update(step, note);
    if (step % eval_every == 0 || step == o.steps) {
      out_of_time = o.max_minutes > 0 &&
                    std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() > 60 * o.max_minutes;
      double vd = 0, vm = 0;
      validate(&vd, &vm);
      nlohmann::json e = {{"step", step}, {"samples", static_cast<int64_t>(step) * o.batch}, {"train_loss", sum_loss / count},
                          {"val_denoise", vd}, {"val_action_mse", vm}, {"lr", lr}, {"seconds", elapsed()}};
      evals.push_back(e);
      sum_loss = 0;
      count = 0;
      if (vd < best) {
        best = vd;
        best_step = step;
        best_val = e;
        PRISM_RETURN_IF_ERROR(export_ema(e));
      }
      PRISM_RETURN_IF_ERROR(save_checkpoint());
      if (o.progress)
        std::fprintf(stderr, "\nstep %ld: val denoise %.5f action mse %.5f%s\n", step, vd, vm, best_step == step ? " (best)" : "");
      if (out_of_time) break;
    }
  }
  bar.Finish();

  std::ofstream csv(stem + ".csv");
  if (!csv) return FailedPrecondition("cannot write '" + stem + ".csv'");
  csv << "step,samples,train_loss,val_denoise,val_action_mse,lr,seconds\n";
  std::vector<double> xs, tr, vd, vm;
  for (const auto& e : evals) {
    csv << e["step"] << "," << e["samples"] << "," << e["train_loss"] << "," << e["val_denoise"] << "," << e["val_action_mse"]
        << "," << e["lr"] << "," << e["seconds"] << "\n";
    xs.push_back(e["step"].get<double>());
    tr.push_back(e["train_loss"].get<double>());
    vd.push_back(e["val_denoise"].get<double>());
    vm.push_back(e["val_action_mse"].get<double>());
  }
  csv.close();
  LinePlotOptions po;
  po.title = "diffusion policy: " + o.out;
  po.x_label = "step";
  po.y_label = "MSE";
  po.log_y = true;
  PRISM_RETURN_IF_ERROR(WriteLinePlot(stem + ".png", {{"train denoise", xs, tr}, {"val denoise", xs, vd},
                                                      {"val action (10-step DDIM)", xs, vm}}, po));
  const double run_secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_train).count();
  int64_t params = 0;
  for (const auto& p : model->parameters()) params += p.numel();
  return nlohmann::json{{"out", o.out},
                        {"steps", step},
                        {"steps_planned", o.steps},
                        {"samples_per_second", (step - first_step) * static_cast<double>(o.batch) / std::max(run_secs, 1e-9)},
                        {"best_step", best_step},
                        {"best_val", best_val},
                        {"params", params},
                        {"config", pc.ToJson()},
                        {"train_samples", d.train.size()},
                        {"val_samples", d.val.size()},
                        {"latents", cache_info.ToJson()},
                        {"seconds", elapsed()},
                        {"stopped_by_time_limit", out_of_time && step < o.steps}};
}

}  // namespace prism::train
