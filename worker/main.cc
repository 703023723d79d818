// prism-worker: claims evaluation jobs from prism-server and runs them in-process.
#include <cstdlib>

#include <CLI/CLI.hpp>
#include <spdlog/spdlog.h>

#include "common/util/stop_signal.h"
#include "worker/worker.h"

int main(int argc, char** argv) {
  using namespace prism::worker;
  CLI::App app{"prism-worker: pulls jobs from prism-server over HTTP, runs the episodes, reports per-episode records"};
  WorkerOptions o;
  const char* env_token = std::getenv("PRISM_WORKER_TOKEN");
  o.token = env_token ? env_token : "";
  std::string log_level = "info";
  app.add_option("--server", o.server_url, "server URL")->envname("PRISM_SERVER")->capture_default_str();
  app.add_option("--token", o.token, "worker bearer token (default: $PRISM_WORKER_TOKEN)");
  app.add_option("--threads", o.threads, "episodes in parallel (results do not depend on it)")->check(CLI::Range(1, 256))->capture_default_str();
  app.add_flag("--once", o.once, "run at most one job, then exit");
  app.add_flag("--exit-when-idle", o.exit_when_idle, "exit when the server has no job to give");
  app.add_option("--name", o.name, "worker name shown in the job table (default host:pid)");
  app.add_option("--poll-ms", o.poll_ms, "wait between claims while the queue is empty")->check(CLI::Range(10, 600000))->capture_default_str();
  app.add_option("--data-dir", o.assets.data_dir, "evaluation sets <dir>/<task>-eval.h5 and training sets <dir>/<task>-train.h5 (made here when missing)")->capture_default_str();
  app.add_option("--models-dir", o.assets.models_dir, "model sets: <dir>/<name>/wm.safetensors, prior.safetensors (a sweep names a set; the default set of a task is named after the task)")->capture_default_str();
  app.add_option("--eval-episodes", o.assets.eval_episodes, "episodes of a generated evaluation set (an existing one must match)")->check(CLI::Range(1, 1000000))->capture_default_str();
  app.add_option("--eval-seed", o.assets.eval_seed, "seed of a generated evaluation set (an existing one must match)")->capture_default_str();
  app.add_option("--eval-recipe", o.assets.eval_recipe,
                 "collection recipe of a generated evaluation set (v1, v2; default: the shipped models' set, pusht v2, cube v1)")
      ->check(CLI::IsMember({"v1", "v2"}));
  app.add_option("--train-episodes", o.assets.train_episodes,
                 "episodes of a generated training set, which the reference protocol draws pairs from (0: the shipped "
                 "models' set, pusht 8500, cube 5000; an existing one must match)")
      ->check(CLI::Range(0, 1000000))->capture_default_str();
  app.add_option("--train-seed", o.assets.train_seed, "seed of a generated training set")->capture_default_str();
  app.add_option("--train-recipe", o.assets.train_recipe,
                 "collection recipe of a generated training set (v1, v2; default: the shipped models' set, pusht v2, cube v1)")
      ->check(CLI::IsMember({"v1", "v2"}));
  app.add_option("--eval-image-size", o.assets.eval_image_size, "image size of a generated evaluation set")->check(CLI::Range(8, 1024))->capture_default_str();
  app.add_option("--test-delay-ms", o.test_delay_ms, "testing only: wait this long after each claim, heartbeating")->group("Testing");
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")->capture_default_str();
  CLI11_PARSE(app, argc, argv);
  o.assets.collect_threads = o.threads;

  spdlog::set_pattern("%Y-%m-%dT%H:%M:%S.%e%z level=%l prog=prism-worker %v");
  spdlog::set_level(spdlog::level::from_str(log_level));

  Worker worker(o);
  // SIGTERM/SIGINT: finish the episodes already running, release the lease, exit.
  auto watcher = prism::StopSignalWatcher::Start([&](int sig) {
    spdlog::info("event=signal signal={} action=finish_running_episodes_and_release", sig);
    worker.RequestStop();
  });
  if (!watcher.ok()) return 1;
  const int rc = worker.Run();
  watcher->reset();
  return rc;
}
