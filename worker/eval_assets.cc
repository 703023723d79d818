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

nlohmann::json EvalAssets::Describe(const EpisodeDataset& d) const {
  const auto& a = d.attributes();
  return {{"path", d.path()},
          {"seed", a.contains("seed") ? a["seed"] : nlohmann::json(nullptr)},
          {"episodes", d.episodes()},
          {"frames", d.frames()},
          {"image_size", d.image_size()}};
}

Status EvalAssets::Generate(const std::string& task, const std::string& path) {
  std::error_code ec;
  std::filesystem::create_directories(options_.data_dir, ec);
  if (ec) return FailedPrecondition("cannot create --data-dir '" + options_.data_dir + "': " + ec.message());
  const std::string lock_path = (std::filesystem::path(options_.data_dir) / ("." + task + "-eval.lock")).string();
  PRISM_ASSIGN_OR_RETURN(auto lock, FileLock::Acquire(lock_path));
  if (std::filesystem::exists(path)) return Status::Ok();  // another worker made it while we waited
  spdlog::info("event=eval_set_generate task={} episodes={} seed={} image_size={} path={}", task,
               options_.eval_episodes, options_.eval_seed, options_.eval_image_size, path);
  CollectOptions c;
  c.task = task;
  c.episodes = options_.eval_episodes;
  c.seed = options_.eval_seed;
  c.image_size = options_.eval_image_size;
  PRISM_RETURN_IF_ERROR(ApplyCollectRecipe(options_.eval_recipe, &c));
  c.out = path;
  c.workers = std::max(1, options_.collect_threads);
  c.progress = false;
  PRISM_ASSIGN_OR_RETURN(CollectSummary s, Collect(c));
  spdlog::info("event=eval_set_ready task={} episodes={} frames={} seconds={:.1f}", task, s.episodes, s.frames, s.seconds);
  return Status::Ok();
}

StatusOr<const EpisodeDataset*> EvalAssets::EvalSet(const std::string& task) {
  std::lock_guard lock(mu_);
  if (auto it = sets_.find(task); it != sets_.end()) return it->second.get();
  const std::string path = EvalSetPath(task);
  if (!std::filesystem::exists(path)) PRISM_RETURN_IF_ERROR(Generate(task, path).WithContext("evaluation set for " + task));
  PRISM_ASSIGN_OR_RETURN(auto data, EpisodeDataset::Open(path));
  const auto& a = data->attributes();
  const bool seed_ok = a.contains("seed") && a["seed"].is_number_integer() &&
                       a["seed"].get<int64_t>() == static_cast<int64_t>(options_.eval_seed);
  if (a.contains("recipe") && a["recipe"] != options_.eval_recipe)
    return FailedPrecondition("evaluation set '" + path + "' was collected with recipe " + a["recipe"].dump() +
                              ", but this worker expects --eval-recipe " + options_.eval_recipe +
                              "; delete the file or pass a matching flag");
  if (!seed_ok || data->episodes() != options_.eval_episodes)
    return FailedPrecondition("evaluation set '" + path + "' has seed " + (a.contains("seed") ? a["seed"].dump() : "?") +
                              " and " + std::to_string(data->episodes()) + " episodes, but this worker expects --eval-seed " +
                              std::to_string(options_.eval_seed) + " and --eval-episodes " +
                              std::to_string(options_.eval_episodes) + "; delete the file or pass matching flags");
  const EpisodeDataset* out = data.get();
  sets_[task] = std::move(data);
  return out;
}

nlohmann::json LoadedModels::ToJson() const {
  nlohmann::json j = digest.ToJson();
  j["name"] = name;
  return j;
}

StatusOr<LoadedModels> EvalAssets::Models(const contract::ModelRef& ref, bool need_prior) {
  PRISM_RETURN_IF_ERROR(contract::ValidateModelSetName(ref.name));
  const std::string key = ref.name + (need_prior ? "#prior" : "");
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
    auto b = ModelBundle::Load(m.dir, need_prior);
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
