#include "worker/eval_assets.h"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>

#include <spdlog/spdlog.h>

#include "common/dataset/collect.h"

namespace prism::worker {
namespace {

// An exclusive flock held for this object's lifetime.
class FileLock {
 public:
  static StatusOr<std::unique_ptr<FileLock>> Acquire(const std::string& path) {
    const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return FailedPrecondition("cannot open lock file '" + path + "': " + std::strerror(errno));
    while (::flock(fd, LOCK_EX) != 0) {
      if (errno == EINTR) continue;
      const std::string err = std::strerror(errno);
      ::close(fd);
      return FailedPrecondition("cannot lock '" + path + "': " + err);
    }
    return std::unique_ptr<FileLock>(new FileLock(fd));
  }
  ~FileLock() {
    ::flock(fd_, LOCK_UN);
    ::close(fd_);
  }

 private:
  explicit FileLock(int fd) : fd_(fd) {}
  int fd_;
};

}  // namespace

std::string EvalAssets::EvalSetPath(const std::string& task) const {
  return (std::filesystem::path(options_.data_dir) / (task + "-eval.h5")).string();
}

std::string EvalAssets::TrainSetPath(const std::string& task) const {
  return (std::filesystem::path(options_.data_dir) / (task + "-train.h5")).string();
}

int AssetOptions::TrainEpisodes(const std::string& task) const {
  return train_episodes > 0 ? train_episodes : ShippedDataSets(task).train_episodes;
}
std::string AssetOptions::TrainRecipe(const std::string& task) const {
  return train_recipe.empty() ? ShippedDataSets(task).train_recipe : train_recipe;
}
std::string AssetOptions::EvalRecipe(const std::string& task) const {
  return eval_recipe.empty() ? ShippedDataSets(task).eval_recipe : eval_recipe;
}

nlohmann::json EvalAssets::Describe(const EpisodeDataset& d) const {
  const auto& a = d.attributes();
  return {{"path", d.path()},
          {"seed", a.contains("seed") ? a["seed"] : nlohmann::json(nullptr)},
          {"episodes", d.episodes()},
          {"frames", d.frames()},
          {"image_size", d.image_size()}};
}

EvalAssets::SetSpec EvalAssets::Spec(const std::string& task, contract::PairSource role) const {
  if (role == contract::PairSource::kTrainSet)
    return {"training set", "--train", TrainSetPath(task), options_.TrainEpisodes(task), options_.train_seed,
            options_.TrainRecipe(task)};
  return {"evaluation set", "--eval", EvalSetPath(task), options_.eval_episodes, options_.eval_seed, options_.EvalRecipe(task)};
}

Status EvalAssets::Generate(const std::string& task, const SetSpec& spec) {
  std::error_code ec;
  std::filesystem::create_directories(options_.data_dir, ec);
  if (ec) return FailedPrecondition("cannot create --data-dir '" + options_.data_dir + "': " + ec.message());
  std::string lock_name(".");  // .<task>-eval.lock, .<task>-train.lock
  lock_name += std::filesystem::path(spec.path).stem().string();
  lock_name += ".lock";
  const std::string lock_path = (std::filesystem::path(options_.data_dir) / lock_name).string();
  PRISM_ASSIGN_OR_RETURN(auto lock, FileLock::Acquire(lock_path));
  if (std::filesystem::exists(spec.path)) return Status::Ok();  // another worker made it while we waited
  spdlog::info("event=data_set_generate set=\"{}\" task={} episodes={} seed={} image_size={} path={}", spec.what, task,
               spec.episodes, spec.seed, options_.eval_image_size, spec.path);
  CollectOptions c;
  c.task = task;
  c.episodes = spec.episodes;
  c.seed = spec.seed;
  c.image_size = options_.eval_image_size;
  PRISM_RETURN_IF_ERROR(ApplyCollectRecipe(spec.recipe, &c));
  c.out = spec.path;
  c.workers = std::max(1, options_.collect_threads);
  c.progress = false;
  PRISM_ASSIGN_OR_RETURN(CollectSummary s, Collect(c));
  spdlog::info("event=data_set_ready set=\"{}\" task={} episodes={} frames={} seconds={:.1f}", spec.what, task, s.episodes,
               s.frames, s.seconds);
  return Status::Ok();
}

StatusOr<const EpisodeDataset*> EvalAssets::EvalSet(const std::string& task) {
  return PairSet(task, contract::PairSource::kEvalSet);
}

StatusOr<const EpisodeDataset*> EvalAssets::PairSet(const std::string& task, contract::PairSource role) {
  std::lock_guard lock(mu_);
  const std::string key = task + (role == contract::PairSource::kTrainSet ? "#train" : "");
  if (auto it = sets_.find(key); it != sets_.end()) return it->second.get();
  const SetSpec spec = Spec(task, role);
  const std::string& path = spec.path;
  if (!std::filesystem::exists(path)) PRISM_RETURN_IF_ERROR(Generate(task, spec).WithContext(spec.what + " for " + task));
  PRISM_ASSIGN_OR_RETURN(auto data, EpisodeDataset::Open(path));
  const auto& a = data->attributes();
  const bool seed_ok = a.contains("seed") && a["seed"].is_number_integer() &&
                       a["seed"].get<int64_t>() == static_cast<int64_t>(spec.seed);
  if (a.contains("recipe") && a["recipe"] != spec.recipe)
    return FailedPrecondition(spec.what + " '" + path + "' was collected with recipe " + a["recipe"].dump() +
                              ", but this worker expects " + spec.flag + "-recipe " + spec.recipe +
                              "; delete the file or pass a matching flag");
  if (!seed_ok || data->episodes() != spec.episodes)
    return FailedPrecondition(spec.what + " '" + path + "' has seed " + (a.contains("seed") ? a["seed"].dump() : "?") +
                              " and " + std::to_string(data->episodes()) + " episodes, but this worker expects " +
                              spec.flag + "-seed " + std::to_string(spec.seed) + " and " + spec.flag + "-episodes " +
                              std::to_string(spec.episodes) + "; delete the file or pass matching flags");
  const EpisodeDataset* out = data.get();
  sets_[key] = std::move(data);
  return out;
}

nlohmann::json LoadedModels::ToJson() const {
  nlohmann::json j = digest.ToJson();
  j["name"] = name;
  return j;
}

StatusOr<LoadedModels> EvalAssets::Models(const contract::ModelRef& ref, Method method) {
  PRISM_RETURN_IF_ERROR(contract::ValidateModelSetName(ref.name));
  const std::string key = ref.name + (MethodUsesPrior(method) ? "#prior" : "") + (MethodUsesDiffusionPolicy(method) ? "#dp" : "");
  std::lock_guard lock(mu_);
  auto it = models_.find(key);
  if (it == models_.end()) {
    LoadedModels m;
    m.name = ref.name;
    m.dir = (std::filesystem::path(options_.models_dir) / ref.name).string();
    const std::string what = "model set '" + ref.name + "' (" + m.dir + ")";
    if (!std::filesystem::is_directory(m.dir))
      return NotFound(what + " does not exist on this worker (--models-dir " + options_.models_dir + ")");
    auto digest = contract::DigestModelSet(m.dir);
    if (!digest.ok()) return digest.status().WithContext(what);
    m.digest = *digest;
    auto b = ModelBundle::LoadFor(m.dir, method);
    if (!b.ok()) return b.status().WithContext(what);
    m.bundle = *b;
    spdlog::info("event=models_loaded name={} dir={} sha256={}", m.name, m.dir, m.digest.sha256);
    it = models_.emplace(key, std::move(m)).first;
  }
  if (ref.sha256 && *ref.sha256 != it->second.digest.sha256)
    return FailedPrecondition("model set '" + ref.name + "' on this worker (" + it->second.dir + ") has digest " +
                              it->second.digest.sha256 + ", but the sweep pins " + *ref.sha256 +
                              ": the worker's weight files differ from the ones the sweep asks for");
  return it->second;
}

}  // namespace prism::worker
