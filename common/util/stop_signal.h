// Graceful stop on SIGTERM / SIGINT for the long-running mains (prism-server, prism-worker).
//
// A signal handler may run on any thread (libraries can start threads before main) and may do
// almost nothing, so it only writes the signal number to a pipe; a dedicated thread reads it and
// calls `on_stop(signal)` outside signal context. SIGPIPE is ignored (a peer closing a socket is an
// error value, not a death). One watcher per process; destroying it wakes and joins its thread.
#pragma once

#include <functional>
#include <memory>
#include <thread>

#include "common/util/status.h"

namespace prism {

class StopSignalWatcher {
 public:
  static StatusOr<std::unique_ptr<StopSignalWatcher>> Start(std::function<void(int)> on_stop);
  ~StopSignalWatcher();

 private:
  StopSignalWatcher() = default;
  std::thread thread_;
};

}  // namespace prism
