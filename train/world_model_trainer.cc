#include "train/world_model_trainer.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <filesystem>
#include <fstream>
#include <numeric>
#include <random>

#include "common/dataset/episode_dataset.h"
#include "common/nn/model_io.h"
#include "common/planning/action_scaler.h"
#include "common/util/build_commit.h"
#include "common/util/file_io.h"
#include "common/util/progress.h"
#include "common/util/random.h"
#include "train/checkpoint.h"
#include "train/episode_split.h"
#include "train/line_plot.h"
#include "train/schedule.h"
#include "train/sigreg.h"
#include "train/torch_models.h"

namespace prism::train {
namespace {

struct Windows {
  std::vector<int64_t> train, val;  // first rows of valid windows
};

// Windows of `window` frames `stride` rows apart inside one episode; episodes are split by a seeded shuffle.
Windows MakeWindows(const EpisodeDataset& ds, int window, int stride, double val_fraction, uint64_t seed) {
  const int64_t e = ds.episodes();
  const std::vector<bool> is_val = ValidationEpisodes(e, val_fraction, seed);
  Windows w;
  const int64_t span = static_cast<int64_t>(window - 1) * stride;
  for (int64_t ep = 0; ep < e; ++ep) {
    const int64_t off = ds.ep_offset()[ep], len = ds.ep_len()[ep];
    for (int64_t r = off; r + span <= off + len - 1; ++r) (is_val[ep] ? w.val : w.train).push_back(r);
  }
  return w;
}

struct Losses {
  torch::Tensor pred, sigreg, rollout;
};

// Prediction and SIGReg losses of a batch of windows starting at `starts`.
Losses WindowLosses(TorchWorldModel& wm, const torch::Tensor& pixels, const torch::Tensor& actions,
                    const torch::Tensor& starts, int window, const SigRegOptions& sro, bool rollout) {
  const WorldModelConfig& c = wm->config;
  const int64_t n = starts.size(0), b = c.action_block, a = c.action_dim, h = c.history, d = c.embed_dim;
  torch::Tensor offsets = torch::arange(window, torch::kLong) * b;                        // (T)
  torch::Tensor frame_rows = starts.view({-1, 1}) + offsets.view({1, -1});                // (N, T)
  torch::Tensor images = TorchWorldModelImpl::Preprocess(pixels.index_select(0, frame_rows.flatten()));
  torch::Tensor z = wm->Encode(images).view({n, window, d});
  torch::Tensor step_rows = torch::arange(b, torch::kLong);
  std::vector<torch::Tensor> preds, targets, blocks;
  for (int k = 0; k + 1 < window; ++k) {
    std::vector<torch::Tensor> hist;
    for (int64_t j = 0; j < h; ++j) hist.push_back(z.select(1, std::max<int64_t>(0, k - (h - 1) + j)));
    torch::Tensor rows = frame_rows.select(1, k).view({-1, 1}) + step_rows.view({1, -1});  // (N, B)
    blocks.push_back(actions.index_select(0, rows.flatten()).view({n, b * a}));
    preds.push_back(wm->Step(torch::cat(hist, 1), blocks.back()));
    targets.push_back(z.select(1, k + 1));
  }
  Losses l;
  l.pred = torch::mse_loss(torch::stack(preds), torch::stack(targets));
  l.sigreg = SigReg(z.view({n * window, d}), sro);
  if (rollout) {
    // Open loop from the first frame, as the planner rolls out: the predictor's own outputs
    // become its history. Scores every step of the window against the encoded frames.
    std::vector<torch::Tensor> zs(h, z.select(1, 0)), outs;
    for (int k = 0; k + 1 < window; ++k) {
      zs.push_back(wm->Step(torch::cat(std::vector<torch::Tensor>(zs.end() - h, zs.end()), 1), blocks[k]));
      outs.push_back(zs.back());
    }
    l.rollout = torch::mse_loss(torch::stack(outs), torch::stack(targets));
  } else {
    l.rollout = torch::zeros({}, z.options());
  }
  return l;
}

struct TrainingTensors {
  torch::Tensor actions;  // (frames, A), normalised with the scaler, NaN rows zeroed
  torch::Tensor pixels;   // (frames, P, P, 3) uint8
};

StatusOr<TrainingTensors> LoadTrainingTensors(const EpisodeDataset& ds, const ActionScaler& scaler) {
  Eigen::Matrix<float, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> act = ds.actions();
  for (Eigen::Index r = 0; r < act.rows(); ++r) {
    if (!act.row(r).allFinite()) { act.row(r).setZero(); continue; }
    scaler.Transform(act.row(r).data(), 1);
  }
  TrainingTensors t;
  t.actions = torch::from_blob(act.data(), {act.rows(), act.cols()}, torch::kFloat32).clone();
  t.pixels = torch::empty({ds.frames(), ds.image_size(), ds.image_size(), 3}, torch::kUInt8);
  PRISM_RETURN_IF_ERROR(ds.ReadPixels(0, ds.frames(), t.pixels.data_ptr<uint8_t>()));
  return t;
}

// The fixed validation subset: the split's validation windows, shuffled by the seed, at most `limit`.
torch::Tensor ValidationRows(const Windows& w, uint64_t seed, int limit) {
  std::vector<int64_t> val_subset = w.val;
  std::mt19937_64 rng(seed ^ 0xBA1ull);
  std::shuffle(val_subset.begin(), val_subset.end(), rng);
  if (static_cast<int>(val_subset.size()) > limit) val_subset.resize(limit);
  return torch::tensor(val_subset, torch::kLong);
}

struct ValLosses {
  double pred = 0, sigreg = 0, rollout = 0;
};

// Validation in eval mode (BatchNorm running stats) with fixed SIGReg directions (seeded by `seed`).
ValLosses Validate(TorchWorldModel& wm, const TrainingTensors& t, const torch::Tensor& val_rows, int window,
                   const SigRegOptions& sro, uint64_t seed) {
  wm->eval();
  torch::NoGradGuard ng;
  torch::manual_seed(seed + 7777);
  ValLosses v;
  const int64_t nv = val_rows.size(0);
  int chunks = 0;
  for (int64_t b = 0; b < nv; b += 256, ++chunks) {
    Losses l = WindowLosses(wm, t.pixels, t.actions, val_rows.narrow(0, b, std::min<int64_t>(256, nv - b)), window, sro, true);
    v.pred += l.pred.item<double>();
    v.sigreg += l.sigreg.item<double>();
    v.rollout += l.rollout.item<double>();
  }
  v.pred /= chunks;
  v.sigreg /= chunks;
  v.rollout /= chunks;
  return v;
}

// BatchNorm recalibration over `batches` batches of `batch` random training windows (all their frames, as in a
// training step, so the batch statistics are those the network was trained with).
void RecalibrateOnTrainingWindows(TorchWorldModel& wm, const TrainingTensors& t, const Windows& w, int window,
                                  int batch, int batches, uint64_t seed) {
  const WorldModelConfig& c = wm->config;
  torch::manual_seed(seed + 4242);
  torch::Tensor train_rows = torch::tensor(w.train, torch::kLong);
  torch::Tensor offsets = torch::arange(window, torch::kLong) * c.action_block;
  RecalibrateBatchNorm(*wm, batches, [&](int) {
    torch::Tensor idx = torch::randint(static_cast<int64_t>(w.train.size()), {batch}, torch::kLong);
    torch::Tensor rows = (train_rows.index_select(0, idx).view({-1, 1}) + offsets.view({1, -1})).flatten();
    wm->Encode(TorchWorldModelImpl::Preprocess(t.pixels.index_select(0, rows)));
  });
}

}  // namespace

namespace {

// A compact copy of some episodes: their frames' pixels and actions, and where each episode starts in it.
struct ResidentSet {
  TrainingTensors tensors;
  std::map<int64_t, int64_t> compact_offset;  // dataset episode -> first compact row
};

StatusOr<ResidentSet> LoadEpisodes(const EpisodeDataset& ds, const ActionScaler& scaler, const std::vector<int64_t>& episodes) {
  int64_t frames = 0;
  for (int64_t e : episodes) frames += ds.ep_len()[e];
  const int p = ds.image_size(), a = ds.action_dim();
  ResidentSet r;
  r.tensors.pixels = torch::empty({frames, p, p, 3}, torch::kUInt8);
  r.tensors.actions = torch::empty({frames, a}, torch::kFloat32);
  uint8_t* px = r.tensors.pixels.data_ptr<uint8_t>();
  float* act = r.tensors.actions.data_ptr<float>();
  int64_t row = 0;
  for (int64_t e : episodes) {
    const int64_t off = ds.ep_offset()[e], len = ds.ep_len()[e];
    r.compact_offset[e] = row;
    PRISM_RETURN_IF_ERROR(ds.ReadPixels(off, len, px + row * p * p * 3));
    for (int64_t i = 0; i < len; ++i) {
      float* dst = act + (row + i) * a;
      const auto src = ds.actions().row(off + i);
      if (!src.allFinite()) {
        std::fill(dst, dst + a, 0.0f);
        continue;
      }
      std::copy(src.data(), src.data() + a, dst);
      scaler.Transform(dst, 1);
    }
    row += len;
  }
  return r;
}

// The episode of every dataset row (for remapping window starts).
std::vector<int64_t> RowEpisodes(const EpisodeDataset& ds) {
  std::vector<int64_t> ep(ds.frames());
  for (int64_t e = 0; e < ds.episodes(); ++e)
    std::fill(ep.begin() + ds.ep_offset()[e], ep.begin() + ds.ep_offset()[e] + ds.ep_len()[e], e);
  return ep;
}

}  // namespace

StatusOr<nlohmann::json> TrainWorldModel(const WorldModelTrainOptions& o) {
  const auto t_start = std::chrono::steady_clock::now();
  torch::set_num_threads(std::max(1, o.threads));
  torch::manual_seed(o.seed);
  PRISM_ASSIGN_OR_RETURN(auto ds, EpisodeDataset::Open(o.data));
  WorldModelConfig c = o.config;
  c.action_dim = ds->action_dim();
  c.image_size = ds->image_size();
  PRISM_RETURN_IF_ERROR(c.Validate());
  if (o.window < 2) return InvalidArgument("train-wm: --window must be >= 2");
  if (o.max_frames_in_memory < 0) return InvalidArgument("train-wm: --max-frames-in-memory must be >= 0");
  Windows w = MakeWindows(*ds, o.window, c.action_block, o.val_fraction, o.seed);
  if (w.train.empty() || w.val.empty())
    return InvalidArgument("train-wm: dataset '" + o.data + "' is too small for windows of " + std::to_string(o.window) +
                           " frames " + std::to_string(c.action_block) + " steps apart with a validation split");

  // The action scaler: fitted on the training episodes' actions (NaN rows dropped).
  PRISM_ASSIGN_OR_RETURN(ActionScaler scaler, ActionScaler::Fit(ds->actions()));
  const bool chunked = o.max_frames_in_memory > 0 && ds->frames() > o.max_frames_in_memory;
  const std::vector<int64_t> row_episode = chunked ? RowEpisodes(*ds) : std::vector<int64_t>();

  // Validation: the fixed subset; in chunked mode only its episodes are read.
  torch::Tensor val_rows = ValidationRows(w, o.seed, o.val_windows);
  TrainingTensors val_data;
  TrainingTensors all_data;  // the whole set (not chunked)
  if (!chunked) {
    PRISM_ASSIGN_OR_RETURN(all_data, LoadTrainingTensors(*ds, scaler));
    val_data = all_data;
  } else {
    std::vector<int64_t> val_eps;
    auto vr = val_rows.accessor<int64_t, 1>();
    for (int64_t i = 0; i < val_rows.size(0); ++i) val_eps.push_back(row_episode[vr[i]]);
    std::sort(val_eps.begin(), val_eps.end());
    val_eps.erase(std::unique(val_eps.begin(), val_eps.end()), val_eps.end());
    PRISM_ASSIGN_OR_RETURN(ResidentSet vs, LoadEpisodes(*ds, scaler, val_eps));
    for (int64_t i = 0; i < val_rows.size(0); ++i) {
      const int64_t g = vr[i], e = row_episode[g];
      vr[i] = vs.compact_offset.at(e) + (g - ds->ep_offset()[e]);
    }
    val_data = std::move(vs.tensors);
  }
  // Training episodes (those with at least one training window), for chunked epochs.
  std::vector<int64_t> train_eps;
  if (chunked) {
    for (int64_t r : w.train) train_eps.push_back(row_episode[r]);
    train_eps.erase(std::unique(train_eps.begin(), train_eps.end()), train_eps.end());
  }

  TorchWorldModel wm(c);
  // Draw stream of epochs' subsets and batches: 0 for a fresh run (the historical seeds), 1 for a warm restart.
  const uint64_t stream = o.init_from.empty() ? 0 : 1;
  nlohmann::json init_provenance;
  if (!o.init_from.empty()) {
    PRISM_ASSIGN_OR_RETURN(SafetensorsFile init, SafetensorsFile::Load(o.init_from));
    PRISM_ASSIGN_OR_RETURN(nlohmann::json icj, MetadataJson(init, "config"));
    PRISM_ASSIGN_OR_RETURN(WorldModelConfig ic, WorldModelConfig::FromJson(icj));
    if (ic.ToJson() != c.ToJson())
      return InvalidArgument("train-wm: --init-from '" + o.init_from + "' has config " + ic.ToJson().dump() +
                             ", this run " + c.ToJson().dump());
    PRISM_RETURN_IF_ERROR(ImportSafetensors(*wm, init));
    StatusOr<nlohmann::json> ip = MetadataJson(init, "provenance");
    init_provenance = ip.ok() && ip->is_object() ? *ip : nlohmann::json(nullptr);
    // The same split needs the same training seed and data set; a file that says otherwise would validate on
    // windows it trained on.
    if (init_provenance.is_object()) {
      const nlohmann::json& ip_seed = init_provenance.value("train_seed", nlohmann::json(nullptr));
      if (ip_seed.is_number_unsigned() && ip_seed.get<uint64_t>() != o.seed)
        return InvalidArgument("train-wm: --init-from '" + o.init_from + "' was trained with --seed " + ip_seed.dump() +
                               ", this run has " + std::to_string(o.seed) + " (the episode split would differ)");
      const nlohmann::json& ip_eps = init_provenance.value("dataset_episodes", nlohmann::json(nullptr));
      if (ip_eps.is_number_integer() && ip_eps.get<int64_t>() != ds->episodes())
        return InvalidArgument("train-wm: --init-from '" + o.init_from + "' was trained on " + ip_eps.dump() +
                               " episodes, '" + o.data + "' has " + std::to_string(ds->episodes()) + " (another data set)");
    }
  }
  torch::optim::AdamW opt(wm->parameters(), torch::optim::AdamWOptions(o.lr).weight_decay(o.weight_decay));
  const int64_t n_train_all = static_cast<int64_t>(w.train.size());
  const long steps_per_epoch = o.steps_per_epoch > 0 ? o.steps_per_epoch : std::max<int64_t>(1, n_train_all / o.batch);
  const long total_steps = steps_per_epoch * o.epochs;
  SigRegOptions sro;
  sro.directions = o.sigreg_directions;

  const std::string stem = (std::filesystem::path(o.out).parent_path() / std::filesystem::path(o.out).stem()).string();
  CheckpointDir ckpt("train-wm", stem + ".ckpt");
  const std::vector<CheckpointDir::Item> ckpt_items = {CheckpointDir::Of("model", wm), CheckpointDir::Of("optim", opt)};
  PRISM_RETURN_IF_ERROR(MakeParents(o.out));
  nlohmann::json epochs = nlohmann::json::array();
  double best = INFINITY;
  int best_epoch = -1;
  long step = 0;
  int first_epoch = 0;
  double seconds_before = 0;
  nlohmann::json init_val = nullptr;  // a warm restart's starting validation (below; kept in the checkpoint)
  std::vector<double> ex, tr, va;
  nlohmann::json run_key = {{"data", o.data},   {"epochs", o.epochs}, {"steps_per_epoch", steps_per_epoch},
                                  {"batch", o.batch}, {"seed", o.seed},     {"config", c.ToJson()},
                                  {"lr", o.lr},       {"window", o.window}, {"max_frames_in_memory", o.max_frames_in_memory}};
  if (!o.init_from.empty()) run_key["init_from"] = o.init_from;
  // The loss and optimiser options, part of the run's identity since session 31. A checkpoint written before them
  // holds only the keys above and is checked on those (its run cannot be told apart on these).
  const nlohmann::json loss_key = {{"sigreg_lambda", o.sigreg_lambda},   {"rollout_weight", o.rollout_weight},
                                   {"weight_decay", o.weight_decay},     {"warmup_steps", o.warmup_steps},
                                   {"grad_clip", o.grad_clip},           {"sigreg_directions", o.sigreg_directions},
                                   {"select_by_total", o.select_by_total}, {"val_fraction", o.val_fraction},
                                   {"val_windows", o.val_windows}};
  run_key.update(loss_key);
  if (o.resume && ckpt.HasState()) {
    PRISM_ASSIGN_OR_RETURN(nlohmann::json st, ckpt.ReadState());
    nlohmann::json stored = st.value("run", nlohmann::json::object()), expected = run_key;
    if (stored.is_object() && !stored.contains("sigreg_lambda"))  // an older checkpoint: compare what it recorded
      for (const auto& [k, v] : loss_key.items()) expected.erase(k);
    if (stored != expected)
      return FailedPrecondition("train-wm: the checkpoint '" + ckpt.path() + "' was made with other options; rerun without --resume");
    PRISM_RETURN_IF_ERROR(ckpt.Load(st, ckpt_items));
    first_epoch = st.at("epoch").get<int>();
    step = st.at("step").get<long>();
    best = st.at("best").is_null() ? INFINITY : st.at("best").get<double>();
    best_epoch = st.value("best_epoch", -1);
    epochs = st.value("epochs", nlohmann::json::array());
    seconds_before = st.value("seconds", 0.0);
    init_val = st.value("init_val", nlohmann::json(nullptr));
    for (const auto& e : epochs) {
      ex.push_back(e["epoch"].get<double>());
      tr.push_back(e["train_pred"].get<double>() + o.sigreg_lambda * e["train_sigreg"].get<double>() +
                   o.rollout_weight * e["train_rollout"].get<double>());
      va.push_back(e["val_total"].get<double>());
    }
    // The generator as the uninterrupted run left it after validating epoch first_epoch.
    torch::manual_seed(o.seed + 1000 + static_cast<uint64_t>(first_epoch - 1) + (stream ? 0x5EED0000u : 0u));
    if (o.progress) std::fprintf(stderr, "train-wm: resuming after epoch %d of %d\n", first_epoch, o.epochs);
  }
  // A warm restart validates its starting weights first (the same windows and rule), so the summary says what the
  // continuation added; the run's own checkpoint rule still picks among its epochs.
  if (!o.init_from.empty() && first_epoch == 0) {
    const ValLosses v0 = Validate(wm, val_data, val_rows, o.window, sro, o.seed);
    init_val = {{"val_pred", v0.pred}, {"val_sigreg", v0.sigreg}, {"val_rollout", v0.rollout},
                {"val_select", o.select_by_total ? v0.pred + o.sigreg_lambda * v0.sigreg + o.rollout_weight * v0.rollout
                                                 : v0.pred + o.rollout_weight * v0.rollout}};
    if (o.progress)
      std::fprintf(stderr, "train-wm: initialised from %s: val pred %.4f rollout %.4f\n", o.init_from.c_str(), v0.pred, v0.rollout);
    torch::manual_seed(o.seed + 0x5EED0000u);  // the restart's own stream (a resumed run reseeds above)
  }
  auto elapsed = [&] {
    return seconds_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count();
  };
  std::ofstream csv(stem + ".csv");
  if (!csv) return FailedPrecondition("cannot write '" + stem + ".csv'");
  csv << "epoch,step,train_pred,train_sigreg,train_rollout,val_pred,val_sigreg,val_rollout,val_total,lr,seconds\n";
  for (const auto& e : epochs)
    csv << e["epoch"] << "," << e.value("step", 0L) << "," << e["train_pred"] << "," << e["train_sigreg"] << ","
        << e["train_rollout"] << "," << e["val_pred"] << "," << e["val_sigreg"] << "," << e["val_rollout"] << ","
        << e["val_total"] << "," << e.value("lr", 0.0) << "," << e["seconds"] << "\n";
  csv.flush();
  bool out_of_time = false, stopped_early = false;
  std::vector<std::string> snapshots;  // --keep-every files written by this run
  long discarded_steps = 0;  // steps of an epoch cut short by --max-minutes (dropped: see below)
  int64_t n_train = n_train_all;
  for (int epoch = first_epoch; epoch < o.epochs && !out_of_time; ++epoch) {
    // This epoch's training windows and pixels: all of them, or a seeded subset of episodes that fits.
    TrainingTensors chunk_data;
    torch::Tensor train_rows;
    if (!chunked) {
      train_rows = torch::tensor(w.train, torch::kLong);
    } else {
      std::vector<int64_t> eps = train_eps;
      std::mt19937_64 rng(stream == 0 ? DeriveKey({o.seed, 0xC4u, static_cast<uint64_t>(epoch)})
                                      : DeriveKey({o.seed, 0xC4u, static_cast<uint64_t>(epoch), stream}));
      std::shuffle(eps.begin(), eps.end(), rng);
      int64_t frames = 0;
      size_t take = 0;
      while (take < eps.size() && frames + ds->ep_len()[eps[take]] <= o.max_frames_in_memory) frames += ds->ep_len()[eps[take++]];
      eps.resize(std::max<size_t>(1, take));
      std::sort(eps.begin(), eps.end());
      PRISM_ASSIGN_OR_RETURN(ResidentSet rs, LoadEpisodes(*ds, scaler, eps));
      std::vector<int64_t> rows;
      const int64_t span = static_cast<int64_t>(o.window - 1) * c.action_block;
      for (int64_t e : eps)
        for (int64_t r = 0; r + span <= ds->ep_len()[e] - 1; ++r) rows.push_back(rs.compact_offset.at(e) + r);
      train_rows = torch::tensor(rows, torch::kLong);
      chunk_data = std::move(rs.tensors);
    }
    const TrainingTensors& data = chunked ? chunk_data : all_data;
    n_train = train_rows.size(0);
    wm->train();
    torch::Tensor perm = torch::randperm(n_train, torch::kLong);
    double sum_pred = 0, sum_sig = 0, sum_roll = 0;
    long count = 0;
    ProgressBar bar("train-wm epoch " + std::to_string(epoch + 1) + "/" + std::to_string(o.epochs), steps_per_epoch, o.progress);
    const long epoch_first_step = step;
    for (long s = 0; s < steps_per_epoch; ++s, ++step) {
      const double lr = WarmupCosine(o.lr, step, o.warmup_steps, total_steps);
      for (auto& g : opt.param_groups()) static_cast<torch::optim::AdamWOptions&>(g.options()).lr(lr);
      const int64_t begin = (s * o.batch) % n_train;
      torch::Tensor idx = perm.narrow(0, begin, std::min<int64_t>(o.batch, n_train - begin));
      Losses l = WindowLosses(wm, data.pixels, data.actions, train_rows.index_select(0, idx), o.window, sro, o.rollout_weight > 0);
      torch::Tensor loss = l.pred + o.sigreg_lambda * l.sigreg + o.rollout_weight * l.rollout;
      opt.zero_grad();
      loss.backward();
      torch::nn::utils::clip_grad_norm_(wm->parameters(), o.grad_clip);
      opt.step();
      sum_pred += l.pred.item<double>();
      sum_sig += l.sigreg.item<double>();
      sum_roll += l.rollout.item<double>();
      ++count;
      char note[96];
      std::snprintf(note, sizeof note, "pred %.4f sigreg %.3f rollout %.4f", sum_pred / count, sum_sig / count,
                    sum_roll / count);
      bar.Update(s + 1, note);
      if (o.max_minutes > 0 &&
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t_start).count() > 60 * o.max_minutes) {
        out_of_time = true;
        break;
      }
    }
    bar.Finish();
    chunk_data = TrainingTensors();  // free this epoch's pixels before validation
    // Out of time inside an epoch: its steps are dropped, unvalidated, unexported and uncheckpointed, so the exported
    // file, the curves and the checkpoint all end at the last whole epoch and --resume redoes this one from its start
    // (a partial epoch is not resumable bit for bit). Out of time at an epoch's last step: the epoch is whole and is
    // validated, exported and checkpointed as any other before the run stops.
    if (out_of_time && count < steps_per_epoch) {
      discarded_steps = count;
      break;
    }
    step = epoch_first_step + steps_per_epoch;  // also when the time ran out at the last step (the break skips ++step)
    // Validation on a fixed subset with fixed SIGReg directions, in eval mode (BatchNorm running stats).
    const ValLosses val = Validate(wm, val_data, val_rows, o.window, sro, o.seed);
    const double vp = val.pred, vs = val.sigreg, vr = val.rollout;
    // Training draws stay seeded after validation.
    torch::manual_seed(o.seed + 1000 + static_cast<uint64_t>(epoch) + (stream ? 0x5EED0000u : 0u));
    // Checkpoints are chosen by the validation prediction + rollout error unless select_by_total: the eval-mode
    // SIGReg term (BatchNorm running statistics) swings 11-137 between epochs and would dominate.
    const double vt = vp + o.sigreg_lambda * vs + o.rollout_weight * vr, tp = sum_pred / std::max(1L, count), ts = sum_sig / std::max(1L, count);
    const double secs = elapsed();
    const double tr_roll = sum_roll / std::max(1L, count);
    const double lr_now = WarmupCosine(o.lr, step, o.warmup_steps, total_steps);
    csv << epoch + 1 << "," << step << "," << tp << "," << ts << "," << tr_roll << "," << vp << "," << vs << "," << vr
        << "," << vt << "," << lr_now << "," << secs << "\n";
    csv.flush();
    epochs.push_back({{"epoch", epoch + 1}, {"step", step}, {"train_pred", tp}, {"train_sigreg", ts}, {"train_rollout", tr_roll},
                      {"val_pred", vp}, {"val_sigreg", vs}, {"val_rollout", vr}, {"val_total", vt}, {"lr", lr_now},
                      {"seconds", secs}, {"train_windows_this_epoch", n_train}});
    ex.push_back(epoch + 1);
    tr.push_back(tp + o.sigreg_lambda * ts + o.rollout_weight * tr_roll);
    va.push_back(vt);
    if (o.progress)
      std::fprintf(stderr, "epoch %d: train pred %.4f sigreg %.3f rollout %.4f | val %.4f (pred %.4f, sigreg %.3f, rollout %.4f)\n",
                   epoch + 1, tp, ts, tr_roll, vt, vp, vs, vr);
    const double select = o.select_by_total ? vt : vp + o.rollout_weight * vr;
    const bool is_best = select < best, keep = o.keep_every > 0 && (epoch + 1) % o.keep_every == 0;
    if (is_best) {
      best = select;
      best_epoch = epoch + 1;
    }
    if (is_best || keep) {
      nlohmann::json prov = {{"dataset", o.data},
                             {"dataset_seed", ds->attributes().value("seed", nlohmann::json(nullptr))},
                             {"dataset_episodes", ds->episodes()},
                             {"train_seed", o.seed},
                             {"epoch", epoch + 1},
                             {"epochs_planned", o.epochs},
                             {"steps", step},
                             {"batch", o.batch},
                             {"lr", o.lr},
                             {"sigreg_lambda", o.sigreg_lambda},
                             {"rollout_weight", o.rollout_weight},
                             {"window", o.window},
                             {"val_rollout", vr},
                             {"val_pred", vp},
                             {"val_sigreg", vs},
                             {"val_total", vt},
                             {"val_select", select},
                             {"select_rule", o.select_by_total ? "total" : "pred_rollout"},
                             {"train_pred", tp},
                             {"wall_seconds", secs},
                             {"git_commit", prism::BuildCommit()}};
      if (chunked) prov["max_frames_in_memory"] = o.max_frames_in_memory;
      if (!o.init_from.empty()) prov["init_from"] = {{"file", o.init_from}, {"provenance", init_provenance}};
      std::map<std::string, std::string> meta = {{"config", c.ToJson().dump()},
                                                 {"scaler", scaler.ToJson().dump()},
                                                 {"format", "prism-world-model-v1"},
                                                 {"provenance", prov.dump()}};
      if (is_best) PRISM_RETURN_IF_ERROR(ExportSafetensors(*wm, o.out, meta));
      if (keep) {
        const std::string snap = stem + ".epoch" + std::to_string(epoch + 1) + ".safetensors";
        PRISM_RETURN_IF_ERROR(ExportSafetensors(*wm, snap, meta));
        snapshots.push_back(snap);
      }
    }
    // A whole epoch (a partial one left the loop above): checkpoint it.
    const nlohmann::json st = {{"run", run_key},   {"epoch", epoch + 1},   {"step", step},
                               {"best", std::isfinite(best) ? nlohmann::json(best) : nlohmann::json(nullptr)},
                               {"best_epoch", best_epoch}, {"epochs", epochs}, {"seconds", secs},
                               {"init_val", init_val}};
    PRISM_RETURN_IF_ERROR(ckpt.Save(ckpt_items, st));
    if (o.stop_after_epochs > 0 && epoch + 1 - first_epoch >= o.stop_after_epochs && epoch + 1 < o.epochs) {
      stopped_early = true;
      break;
    }
  }
  LinePlotOptions po;
  po.title = "world model: " + o.data;
  po.x_label = "epoch";
  po.y_label = "loss (pred + lambda sigreg + w rollout)";
  po.log_y = true;
  PRISM_RETURN_IF_ERROR(WriteLinePlot(stem + ".png", {{"train", ex, tr}, {"val", ex, va}}, po));
  const double secs = elapsed();
  int64_t params = 0;
  for (const auto& p : wm->parameters()) params += p.numel();
  return nlohmann::json{{"out", o.out},           {"best_epoch", best_epoch}, {"best_val_select", best},
                        {"select_rule", o.select_by_total ? "total" : "pred_rollout"},
                        {"epochs", epochs},       {"wall_seconds", secs},     {"params", params},
                        {"train_windows", n_train_all}, {"val_windows", w.val.size()}, {"stopped_by_time_limit", out_of_time},
                        {"discarded_partial_epoch_steps", discarded_steps}, {"snapshots", snapshots},
                        {"chunked", chunked},     {"resumed_after_epoch", first_epoch}, {"stopped_early", stopped_early},
                        {"config", c.ToJson()}, {"init_from", o.init_from.empty() ? nlohmann::json(nullptr) : nlohmann::json(o.init_from)},
                        {"init_val", init_val}};
}

StatusOr<nlohmann::json> RecalibrateWorldModel(const RecalibrateOptions& o) {
  const auto t0 = std::chrono::steady_clock::now();
  if (o.batches < 1) return InvalidArgument("recalibrate-wm: --batches must be >= 1");
  torch::set_num_threads(std::max(1, o.threads));
  PRISM_ASSIGN_OR_RETURN(SafetensorsFile file, SafetensorsFile::Load(o.wm));
  PRISM_ASSIGN_OR_RETURN(nlohmann::json cj, MetadataJson(file, "config"));
  PRISM_ASSIGN_OR_RETURN(nlohmann::json sj, MetadataJson(file, "scaler"));
  PRISM_ASSIGN_OR_RETURN(WorldModelConfig c, WorldModelConfig::FromJson(cj));
  PRISM_ASSIGN_OR_RETURN(ActionScaler scaler, ActionScaler::FromJson(sj));
  StatusOr<nlohmann::json> prov_or = MetadataJson(file, "provenance");  // optional: older files lack it
  nlohmann::json prov = prov_or.ok() && prov_or->is_object() ? *prov_or : nlohmann::json::object();
  std::map<std::string, std::string> meta = file.metadata();
  const uint64_t seed = prov.value("train_seed", uint64_t{0});

  PRISM_ASSIGN_OR_RETURN(auto ds, EpisodeDataset::Open(o.data));
  if (ds->image_size() != c.image_size || ds->action_dim() != c.action_dim)
    return InvalidArgument("recalibrate-wm: dataset '" + o.data + "' (" + std::to_string(ds->image_size()) + " px, A=" +
                           std::to_string(ds->action_dim()) + ") does not match the world model (" +
                           std::to_string(c.image_size) + " px, A=" + std::to_string(c.action_dim) + ")");
  Windows w = MakeWindows(*ds, o.window, c.action_block, o.val_fraction, seed);
  if (w.train.empty() || w.val.empty()) return InvalidArgument("recalibrate-wm: dataset '" + o.data + "' is too small");
  PRISM_ASSIGN_OR_RETURN(TrainingTensors data, LoadTrainingTensors(*ds, scaler));

  TorchWorldModel wm(c);
  PRISM_RETURN_IF_ERROR(ImportSafetensors(*wm, file));  // every weight and statistic, so the init draws do not matter
  const torch::Tensor val_rows = ValidationRows(w, seed, o.val_windows);
  SigRegOptions sro;
  auto as_json = [](const ValLosses& v) {
    return nlohmann::json{{"val_pred", v.pred}, {"val_sigreg", v.sigreg}, {"val_rollout", v.rollout}};
  };
  const ValLosses before = Validate(wm, data, val_rows, o.window, sro, seed);
  RecalibrateOnTrainingWindows(wm, data, w, o.window, o.batch, o.batches, seed);
  const ValLosses after = Validate(wm, data, val_rows, o.window, sro, seed);

  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nlohmann::json rec = {{"batches", o.batches}, {"batch", o.batch}, {"data", o.data}, {"before", as_json(before)},
                        {"after", as_json(after)}, {"seconds", secs}, {"git_commit", prism::BuildCommit()}};
  prov["bn_recalibration"] = rec;
  meta["provenance"] = prov.dump();
  PRISM_RETURN_IF_ERROR(MakeParents(o.out));
  PRISM_RETURN_IF_ERROR(ExportSafetensors(*wm, o.out, meta));
  rec["out"] = o.out;
  return rec;
}

}  // namespace prism::train
