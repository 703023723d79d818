// prism collect: expert episodes -> HDF5 (see common/dataset/collect.h).
#include <atomic>
#include <csignal>
#include <iostream>

#include "cli/commands.h"
#include "cli/planner_flags.h"
#include "common/dataset/collect.h"
#include "common/util/subprocess.h"

namespace prism::cli {
namespace {

std::atomic<bool> g_cancel{false};
void OnSignal(int) { g_cancel = true; }

struct CollectArgs {
  CollectOptions o;
  bool json = false;
  bool quiet = false;
  std::string task_options = "{}";
  std::string recipe;
  std::string shard;  // "p/N": run as helper p of N (CollectOptions::processes), internal
  int shard_fd = -1;
};

// "p/N" -> (p, N).
bool ParseShard(const std::string& s, int* p, int* n) {
  const auto slash = s.find('/');
  if (slash == std::string::npos) return false;
  try {
    size_t used = 0;
    *p = std::stoi(s.substr(0, slash), &used);
    if (used != slash) return false;
    *n = std::stoi(s.substr(slash + 1), &used);
    return used == s.size() - slash - 1 && *n >= 1 && *p >= 0 && *p < *n;
  } catch (const std::exception&) {
    return false;
  }
}

int RunCollect(CollectArgs a) {
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  a.o.cancel = &g_cancel;
  a.o.progress = !a.quiet;
  auto opts = ParseJsonArg("--task-options", a.task_options);
  if (!opts.ok()) {
    std::cerr << "prism collect: " << opts.status().ToString() << "\n";
    return 2;
  }
  a.o.task_options = *opts;
  if (!a.recipe.empty()) {
    if (Status st = ApplyCollectRecipe(a.recipe, &a.o); !st.ok()) {
      std::cerr << "prism collect: " << st.message() << "\n";
      return 2;
    }
  }
  if (!a.shard.empty()) {  // a helper: episodes to the pipe, nothing on stdout
    int p = 0, n = 1;
    if (!ParseShard(a.shard, &p, &n) || a.shard_fd < 3) {
      std::cerr << "prism collect: --shard must be p/N with 0 <= p < N, with --shard-fd >= 3\n";
      return 2;
    }
    a.o.processes = 1, a.o.workers = 1;
    if (Status st = CollectShard(a.o, p, n, a.shard_fd); !st.ok()) {
      if (g_cancel) return 130;  // stopped by the parent or the terminal: the parent reports it
      std::cerr << "prism collect (helper " << a.shard << "): " << st.ToString() << "\n";
      return 1;
    }
    return 0;
  }
  if (a.o.processes > 1) {  // helpers: this command line again (they add --shard), with the starting environment
    a.o.shard_command = CommandLine();
    a.o.shard_command.at(0) = SelfExecutable();
    a.o.shard_environment = StartingEnvironment();
  }
  auto s = Collect(a.o);
  if (!s.ok()) {
    std::cerr << "prism collect: " << s.status().ToString() << "\n";
    return g_cancel ? 130 : 1;
  }
  nlohmann::json j = s->ToJson();
  j["task"] = a.o.task;
  j["seed"] = a.o.seed;
  j["out"] = a.o.out;
  j["image_size"] = a.o.image_size;
  j["workers"] = a.o.workers;
  j["processes"] = a.o.processes;
  if (a.json) {
    std::cout << j.dump(2) << "\n";
  } else {
    std::printf("%s: %d episodes, %lld frames, expert success %.1f%%, %.2f s per episode -> %s\n", a.o.task.c_str(),
                s->episodes, static_cast<long long>(s->frames), 100 * s->expert_success_rate, s->seconds_per_episode,
                a.o.out.c_str());
  }
  return 0;
}

}  // namespace

void RegisterCollect(CLI::App& app) {
  auto a = std::make_shared<CollectArgs>();
  CLI::App* cmd = app.add_subcommand("collect", "Run a task's scripted expert and write the episodes to an HDF5 dataset");
  cmd->add_option("--task", a->o.task, "pusht or cube")->required();
  cmd->add_option("--episodes", a->o.episodes, "episodes to collect")->required()->check(CLI::Range(1, 10000000));
  cmd->add_option("--seed", a->o.seed, "dataset seed (episode e depends only on seed and e)")->required();
  cmd->add_option("--out", a->o.out, "output file (.h5); written as <out>.tmp and renamed when complete")->required();
  cmd->add_option("--image-size", a->o.image_size, "observation size P (P x P RGB)")->check(CLI::Range(8, 1024));
  cmd->add_option("--workers", a->o.workers, "episodes collected in parallel (the file is the same for any value)")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--processes", a->o.processes,
                  "helper processes instead of threads (the file is the same; faster for cube, whose GL rendering "
                  "serialises threads)")
      ->check(CLI::Range(1, 256))
      ->excludes(cmd->get_option("--workers"));
  cmd->add_option("--shard", a->shard, "internal: run as helper p/N of --processes")->group("");
  cmd->add_option("--shard-fd", a->shard_fd, "internal: the helper's pipe")->group("");
  cmd->add_option("--max-steps", a->o.max_steps, "step limit per episode (default: pusht 300, cube 200)")->check(CLI::Range(1, 100000));
  cmd->add_option("--noise", a->o.action_noise, "expert action noise std (default: pusht 0.2, cube 0.1)")->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--noise-max", a->o.action_noise_max,
                  "per-episode noise: each episode's std uniform in [--noise, --noise-max] (seeded)")->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--pace", a->o.pace, "expert speed factor in (0, 1]: episodes take about 1/pace as many steps")
      ->check(CLI::Range(0.01, 1.0));
  cmd->add_option("--detour-probability", a->o.detour_probability,
                  "pusht: share of episodes that push the block to a random intermediate pose first")->check(CLI::Range(0.0, 1.0));
  cmd->add_flag("--continue-after-goal", a->o.continue_after_goal,
                "cube: after each placement draw a new target and carry on, so episodes run --max-steps");
  cmd->add_option("--noisy-fraction", a->o.noisy_fraction,
                  "share of episodes (seeded per episode) run with --noisy-noise instead: off-expert actions for the world model")
      ->check(CLI::Range(0.0, 1.0));
  cmd->add_option("--noisy-noise", a->o.noisy_action_noise, "action noise std of the noisy episodes")->check(CLI::Range(0.0, 10.0));
  cmd->add_option("--task-options", a->task_options,
                  "simulator options as JSON (pusht: {\"friction\": 0, \"clip_actions\": false} are the defaults; "
                  "the -v1 sets used {\"friction\": 1, \"clip_actions\": true})");
  CLI::Option* recipe = cmd->add_option("--recipe", a->recipe,
                                         "a named recipe (v1: the sets before 2026-12-15; v2: the reference's scale and pace); "
                                         "sets noise, pace, detours, step limit and task options (common/dataset/collect.h)");
  for (const char* flag : {"--noise", "--noise-max", "--pace", "--detour-probability", "--continue-after-goal",
                           "--max-steps", "--task-options"})
    recipe->excludes(cmd->get_option(flag));
  cmd->add_flag("--json", a->json, "print a JSON summary on stdout");
  cmd->add_flag("--quiet", a->quiet, "no progress bar");
  cmd->callback([a] { SetExitCode(RunCollect(*a)); });
}

}  // namespace prism::cli
