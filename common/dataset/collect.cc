#include "common/dataset/collect.h"

#include <chrono>
#include <cmath>
#include <condition_variable>
#include <map>
#include <mutex>
#include <thread>

#include "common/util/build_commit.h"
#include "common/util/progress.h"
#include "common/util/random.h"
#include "common/util/subprocess.h"

namespace prism {

nlohmann::json CollectSummary::ToJson() const {
  return {{"episodes", episodes},
          {"frames", frames},
          {"expert_success_rate", expert_success_rate},
          {"seconds", seconds},
          {"seconds_per_episode", seconds_per_episode}};
}

int DefaultMaxSteps(const std::string& task) { return task == "cube" ? 200 : 300; }
double DefaultActionNoise(const std::string& task) { return task == "cube" ? 0.1 : 0.2; }

bool IsNoisyEpisode(uint64_t seed, int episode, double noisy_fraction) {
  if (noisy_fraction <= 0) return false;
  const double u = static_cast<double>(DeriveKey({seed, static_cast<uint64_t>(episode), 2}) >> 11) * 0x1.0p-53;
  return u < noisy_fraction;
}

Status CollectEpisode(Task& task, Expert& expert, uint64_t seed, int episode, int image_size, int max_steps,
                      Episode* out) {
  const int a = task.action_dim();
  task.Reset(DeriveKey({seed, static_cast<uint64_t>(episode), 0}));
  expert.Begin(task, DeriveKey({seed, static_cast<uint64_t>(episode), 1}));
  *out = Episode();
  out->image_size = image_size;
  Image img;
  std::vector<float> action(a);
  auto record = [&](bool last) -> Status {
    PRISM_RETURN_IF_ERROR(task.Render(image_size, &img));
    out->pixels.insert(out->pixels.end(), img.rgb.begin(), img.rgb.end());
    const std::vector<float> s = task.ObservationState();
    out->states.insert(out->states.end(), s.begin(), s.end());
    const TaskState sim = task.GetState();
    out->sim_states.insert(out->sim_states.end(), sim.begin(), sim.end());
    if (last) out->actions.insert(out->actions.end(), a, NAN);
    ++out->frames;
    return Status::Ok();
  };
  for (int t = 0; t < max_steps; ++t) {
    const bool more = expert.Act(task, action.data());
    if (!more) break;
    PRISM_RETURN_IF_ERROR(record(false));
    out->actions.insert(out->actions.end(), action.begin(), action.end());
    task.Step(action.data());
  }
  PRISM_RETURN_IF_ERROR(record(true));  // the final frame, whose action is NaN
  out->expert_success = expert.Succeeded(task);
  return Status::Ok();
}

ShippedSets ShippedDataSets(const std::string& task) {
  ShippedSets s;
  if (task == "pusht") {
    s.train_episodes = 8500;
    s.train_recipe = s.eval_recipe = "v2";
  } else if (task == "cube") {
    s.train_episodes = 5000;
    s.train_recipe = s.eval_recipe = "v2";
  } else {
    s.train_episodes = 1000;
    s.train_recipe = s.eval_recipe = "v1";
  }
  return s;
}

std::string ShippedSets::CollectCommand(const std::string& task, bool training, const std::string& out) const {
  return "prism collect --task " + task + " --episodes " + std::to_string(training ? train_episodes : eval_episodes) +
         " --seed " + std::to_string(training ? train_seed : eval_seed) + " --recipe " +
         (training ? train_recipe : eval_recipe) + " --out " + out + (task == "cube" ? " --processes 2" : "");
}

Status ApplyCollectRecipe(const std::string& recipe, CollectOptions* o) {
  if (o->task != "pusht" && o->task != "cube") return InvalidArgument("collect recipe: unknown task '" + o->task + "'");
  const bool pusht = o->task == "pusht";
  if (recipe == "v1") {
    o->action_noise = pusht ? 0.2 : 0.1;
    o->action_noise_max = 0;
    o->pace = 1.0;
    o->detour_probability = 0;
    o->continue_after_goal = false;
    o->max_steps = 0;
    o->task_options = pusht ? nlohmann::json{{"friction", 1.0}, {"clip_actions", true}} : nlohmann::json::object();
  } else if (recipe == "v2") {
    o->task_options = nlohmann::json::object();
    if (pusht) {
      o->action_noise = 0.1, o->action_noise_max = 0.4, o->pace = 0.6, o->detour_probability = 0.5, o->max_steps = 600;
      o->continue_after_goal = false;
    } else {
      o->action_noise = 0.05, o->action_noise_max = 0.15, o->pace = 1.0, o->detour_probability = 0, o->max_steps = 200;
      o->continue_after_goal = true;
    }
  } else {
    return InvalidArgument("unknown collect recipe '" + recipe + "' (valid: v1, v2)");
  }
  o->recipe = recipe;
  return Status::Ok();
}

namespace {

// What every collection path derives from the options: validated, the experts' options resolved.
struct CollectSetup {
  std::unique_ptr<Task> probe;  // reset once: its dimensions and resolved options
  int max_steps = 0;
  ExpertOptions eo, noisy_eo;
};

StatusOr<CollectSetup> Setup(const CollectOptions& o) {
  if (o.episodes < 1) return InvalidArgument("collect: --episodes must be >= 1");
  if (o.image_size < 8 || o.image_size > 1024) return InvalidArgument("collect: --image-size must be in [8, 1024]");
  if (o.workers < 1) return InvalidArgument("collect: --workers must be >= 1");
  if (o.processes < 1) return InvalidArgument("collect: --processes must be >= 1");
  if (o.processes > 1 && o.workers > 1) return InvalidArgument("collect: use --workers or --processes, not both");
  if (o.processes > 1 && o.shard_command.empty()) return InvalidArgument("collect: --processes needs a helper command");
  if (o.noisy_fraction < 0 || o.noisy_fraction > 1) return InvalidArgument("collect: --noisy-fraction must be in [0, 1]");
  if (o.noisy_fraction > 0 && o.noisy_action_noise <= 0)
    return InvalidArgument("collect: --noisy-fraction needs --noisy-noise > 0");
  if (o.pace <= 0 || o.pace > 1) return InvalidArgument("collect: --pace must be in (0, 1]");
  if (o.detour_probability < 0 || o.detour_probability > 1) return InvalidArgument("collect: --detour-probability must be in [0, 1]");
  CollectSetup c;
  PRISM_ASSIGN_OR_RETURN(c.probe, MakeTask(o.task, o.task_options));
  c.max_steps = o.max_steps > 0 ? o.max_steps : DefaultMaxSteps(o.task);
  c.eo.action_noise = o.action_noise >= 0 ? o.action_noise : DefaultActionNoise(o.task);
  c.eo.action_noise_max = o.action_noise_max;
  c.eo.pace = o.pace;
  c.eo.detour_probability = o.detour_probability;
  c.eo.continue_after_goal = o.continue_after_goal;
  if (o.action_noise_max > 0 && o.action_noise_max < c.eo.action_noise)
    return InvalidArgument("collect: --noise-max must be >= --noise");
  c.noisy_eo = c.eo;
  c.noisy_eo.action_noise = o.noisy_action_noise;
  c.noisy_eo.action_noise_max = 0;
  c.probe->Reset(0);
  return c;
}

// One episode on a pipe (CollectShard -> Collect): this header, then pixels, actions, states, sim_states.
struct EpisodeRecordHeader {
  uint32_t magic = 0x31504550;  // "PEP1"
  int32_t episode = 0, frames = 0, image_size = 0, expert_success = 0;
  uint64_t pixels = 0, actions = 0, states = 0, sim_states = 0;  // element counts
};

Status WriteEpisodeRecord(int fd, int e, const Episode& ep) {
  EpisodeRecordHeader h;
  h.episode = e, h.frames = ep.frames, h.image_size = ep.image_size, h.expert_success = ep.expert_success;
  h.pixels = ep.pixels.size(), h.actions = ep.actions.size(), h.states = ep.states.size();
  h.sim_states = ep.sim_states.size();
  PRISM_RETURN_IF_ERROR(WriteFully(fd, &h, sizeof(h)));
  PRISM_RETURN_IF_ERROR(WriteFully(fd, ep.pixels.data(), ep.pixels.size()));
  PRISM_RETURN_IF_ERROR(WriteFully(fd, ep.actions.data(), ep.actions.size() * sizeof(float)));
  PRISM_RETURN_IF_ERROR(WriteFully(fd, ep.states.data(), ep.states.size() * sizeof(float)));
  return WriteFully(fd, ep.sim_states.data(), ep.sim_states.size() * sizeof(double));
}

Status ReadEpisodeRecord(int fd, int expected_episode, Episode* ep) {
  EpisodeRecordHeader h;
  PRISM_RETURN_IF_ERROR(ReadFully(fd, &h, sizeof(h)));
  const EpisodeRecordHeader ref;
  if (h.magic != ref.magic) return DataLoss("not an episode record");
  if (h.episode != expected_episode)
    return DataLoss("episode " + std::to_string(h.episode) + " where " + std::to_string(expected_episode) + " was due");
  constexpr uint64_t kMax = uint64_t{1} << 34;  // 16 G elements: a corrupt header, not an episode
  if (h.frames < 1 || h.pixels > kMax || h.actions > kMax || h.states > kMax || h.sim_states > kMax)
    return DataLoss("episode record with impossible sizes");
  *ep = Episode();
  ep->frames = h.frames, ep->image_size = h.image_size, ep->expert_success = h.expert_success != 0;
  ep->pixels.resize(h.pixels), ep->actions.resize(h.actions), ep->states.resize(h.states);
  ep->sim_states.resize(h.sim_states);
  PRISM_RETURN_IF_ERROR(ReadFully(fd, ep->pixels.data(), ep->pixels.size()));
  PRISM_RETURN_IF_ERROR(ReadFully(fd, ep->actions.data(), ep->actions.size() * sizeof(float)));
  PRISM_RETURN_IF_ERROR(ReadFully(fd, ep->states.data(), ep->states.size() * sizeof(float)));
  return ReadFully(fd, ep->sim_states.data(), ep->sim_states.size() * sizeof(double));
}

// Collect's writer loop over helper processes: episode e comes from helper e % N, in order.
Status WriteFromProcesses(const CollectOptions& o, EpisodeWriter& writer, ProgressBar& bar, int* written,
                          int* successes) {
  const int n = std::min(o.processes, o.episodes);
  std::vector<std::unique_ptr<Subprocess>> helpers;
  for (int p = 0; p < n; ++p) {
    std::vector<std::string> argv = o.shard_command;
    argv.insert(argv.end(), {"--shard", std::to_string(p) + "/" + std::to_string(n), "--shard-fd", "3"});
    PRISM_ASSIGN_OR_RETURN(auto h, Subprocess::Spawn(argv, 3, o.shard_environment.empty() ? nullptr : &o.shard_environment));
    helpers.push_back(std::move(h));
  }
  auto fail = [&](int p, const Status& st) {
    for (auto& h : helpers) h->Terminate();
    Status exit = helpers[p]->Wait();
    return Status(StatusCode::kUnavailable,
                  "collect: helper process " + std::to_string(p) + " of " + std::to_string(n) + " (episodes " +
                      std::to_string(p) + ", " + std::to_string(p + n) + ", ...) failed before episode " +
                      std::to_string(*written) + ": " + st.message() + (exit.ok() ? "" : " (" + exit.message() + ")"));
  };
  for (int e = 0; e < o.episodes; ++e) {
    if (o.cancel && o.cancel->load()) break;
    Episode ep;
    const int p = e % n;
    if (Status st = ReadEpisodeRecord(helpers[p]->read_fd(), e, &ep); !st.ok()) {
      if (o.cancel && o.cancel->load()) break;
      return fail(p, st);
    }
    PRISM_RETURN_IF_ERROR(writer.Append(ep));
    *successes += ep.expert_success;
    ++*written;
    bar.Update(*written, "success " + std::to_string(*successes) + "/" + std::to_string(*written));
  }
  if (*written < o.episodes) return Status::Ok();  // cancelled: the caller reports it; the helpers are killed
  for (int p = 0; p < n; ++p)
    if (Status st = helpers[p]->Wait(); !st.ok()) return fail(p, st);
  return Status::Ok();
}

}  // namespace

Status CollectShard(const CollectOptions& o, int shard, int shards, int fd) {
  if (shards < 1 || shard < 0 || shard >= shards) return InvalidArgument("collect: --shard must be p/N with 0 <= p < N");
  PRISM_ASSIGN_OR_RETURN(auto c, Setup(o));
  PRISM_ASSIGN_OR_RETURN(auto task, MakeTask(o.task, o.task_options));
  PRISM_ASSIGN_OR_RETURN(auto expert, MakeExpert(o.task, c.eo));
  PRISM_ASSIGN_OR_RETURN(auto noisy_expert, MakeExpert(o.task, c.noisy_eo));
  for (int e = shard; e < o.episodes; e += shards) {
    if (o.cancel && o.cancel->load()) return Status(StatusCode::kUnavailable, "collect helper interrupted");
    Episode ep;
    Expert& ex = IsNoisyEpisode(o.seed, e, o.noisy_fraction) ? *noisy_expert : *expert;
    PRISM_RETURN_IF_ERROR(CollectEpisode(*task, ex, o.seed, e, o.image_size, c.max_steps, &ep));
    PRISM_RETURN_IF_ERROR(WriteEpisodeRecord(fd, e, ep).WithContext("collect helper: sending episode " + std::to_string(e)));
  }
  return Status::Ok();
}

StatusOr<CollectSummary> Collect(const CollectOptions& o) {
  if (o.out.empty()) return InvalidArgument("collect: --out is required");
  PRISM_ASSIGN_OR_RETURN(auto c, Setup(o));
  const int max_steps = c.max_steps;
  const ExpertOptions& eo = c.eo;
  const ExpertOptions& noisy_eo = c.noisy_eo;
  auto& probe = c.probe;
  PRISM_ASSIGN_OR_RETURN(auto writer, EpisodeWriter::Create(o.out, o.image_size, probe->action_dim(),
                                                            static_cast<int>(probe->ObservationState().size()),
                                                            static_cast<int>(probe->GetState().size())));
  const auto t0 = std::chrono::steady_clock::now();
  std::mutex mu;
  std::condition_variable cv;
  std::map<int, Episode> done;  // finished, not yet written (out of order)
  Status worker_error;
  std::atomic<int> next{0};
  std::atomic<bool> stop{false};
  const int threads = o.processes > 1 ? 0 : std::min(o.workers, o.episodes);  // processes: no threads here
  std::vector<std::thread> pool;
  for (int w = 0; w < threads; ++w) {
    pool.emplace_back([&] {
      auto task = MakeTask(o.task, o.task_options);
      auto expert = MakeExpert(o.task, eo);
      auto noisy_expert = MakeExpert(o.task, noisy_eo);
      Status st = !task.ok()           ? task.status()
                  : !expert.ok()       ? expert.status()
                  : !noisy_expert.ok() ? noisy_expert.status()
                                       : Status::Ok();
      for (int e = next.fetch_add(1); st.ok() && e < o.episodes && !stop; e = next.fetch_add(1)) {
        // Bound the out-of-order window so memory stays small whatever the worker count.
        {
          std::unique_lock lock(mu);
          cv.wait(lock, [&] { return stop || static_cast<int>(done.size()) < 4 * threads; });
        }
        Episode ep;
        Expert& ex = IsNoisyEpisode(o.seed, e, o.noisy_fraction) ? **noisy_expert : **expert;
        st = CollectEpisode(**task, ex, o.seed, e, o.image_size, max_steps, &ep);
        if (!st.ok()) break;
        std::lock_guard lock(mu);
        done.emplace(e, std::move(ep));
        cv.notify_all();
      }
      if (!st.ok()) {
        std::lock_guard lock(mu);
        if (worker_error.ok()) worker_error = st;
        stop = true;
        cv.notify_all();
      }
    });
  }
  ProgressBar bar("collect " + o.task, o.episodes, o.progress);
  int written = 0, successes = 0;
  Status st;
  if (o.processes > 1) st = WriteFromProcesses(o, *writer, bar, &written, &successes);
  while (threads > 0 && written < o.episodes) {
    Episode ep;
    {
      std::unique_lock lock(mu);
      cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return stop || done.count(written); });
      if (o.cancel && o.cancel->load()) stop = true;
      if (stop && !done.count(written)) break;
      if (!done.count(written)) continue;
      ep = std::move(done.at(written));
      done.erase(written);
      cv.notify_all();
    }
    st = writer->Append(ep);
    if (!st.ok()) break;
    successes += ep.expert_success;
    ++written;
    bar.Update(written, "success " + std::to_string(successes) + "/" + std::to_string(written));
  }
  {
    std::lock_guard lock(mu);
    stop = true;
    cv.notify_all();
  }
  for (auto& t : pool) t.join();
  if (!worker_error.ok()) return worker_error;
  PRISM_RETURN_IF_ERROR(st);
  if (written < o.episodes) return Status(StatusCode::kUnavailable, "collect interrupted after " + std::to_string(written) + " episodes; no file written");

  CollectSummary s;
  s.episodes = written;
  s.frames = writer->frames();
  s.expert_success_rate = static_cast<double>(successes) / written;
  s.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.seconds_per_episode = s.seconds / written * std::max(threads, std::min(o.processes, o.episodes));
  nlohmann::json attrs = {{"task", o.task},
                          {"seed", static_cast<int64_t>(o.seed)},
                          {"expert_success_rate", s.expert_success_rate},
                          {"expert_action_noise", eo.action_noise},
                          {"max_steps", max_steps},
                          {"action_dim", probe->action_dim()},
                          {"task_options", probe->options()},
                          {"render_style", probe->render_style()},
                          {"git_commit", prism::BuildCommit()}};  // no timings: the same seed gives the same bytes
  if (o.continue_after_goal) attrs["continue_after_goal"] = true;
  if (!o.recipe.empty()) attrs["recipe"] = o.recipe;
  if (o.pace != 1.0 || o.action_noise_max > 0 || o.detour_probability > 0) {  // only then: older sets keep their attributes
    attrs["expert_pace"] = o.pace;
    attrs["expert_action_noise_max"] = std::max(o.action_noise_max, eo.action_noise);
    attrs["detour_probability"] = o.detour_probability;
  }
  if (o.noisy_fraction > 0) {  // only then, so datasets without noisy episodes keep their bytes
    attrs["noisy_fraction"] = o.noisy_fraction;
    attrs["noisy_action_noise"] = o.noisy_action_noise;
  }
  PRISM_RETURN_IF_ERROR(writer->Finish(attrs));
  bar.Finish("expert success " + std::to_string(successes) + "/" + std::to_string(written));
  return s;
}

}  // namespace prism
