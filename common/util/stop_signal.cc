#include "common/util/stop_signal.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <csignal>
#include <cstring>

namespace prism {

namespace {

int g_signal_pipe[2] = {-1, -1};

void OnSignal(int sig) {
  const char c = static_cast<char>(sig);
  [[maybe_unused]] ssize_t n = ::write(g_signal_pipe[1], &c, 1);
}

}  // namespace

StatusOr<std::unique_ptr<StopSignalWatcher>> StopSignalWatcher::Start(std::function<void(int)> on_stop) {
  if (g_signal_pipe[0] >= 0) return FailedPrecondition("a StopSignalWatcher is already running");
  if (::pipe2(g_signal_pipe, O_CLOEXEC) != 0) return Internal(std::string("pipe2: ") + std::strerror(errno));
  struct sigaction sa = {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGTERM, &sa, nullptr);
  sigaction(SIGINT, &sa, nullptr);
  std::signal(SIGPIPE, SIG_IGN);
  std::unique_ptr<StopSignalWatcher> w(new StopSignalWatcher());
  w->thread_ = std::thread([on_stop = std::move(on_stop)] {
    char sig = 0;
    while (::read(g_signal_pipe[0], &sig, 1) < 0 && errno == EINTR) {
    }
    if (sig != 0) on_stop(sig);  // 0 is our own wake-up at exit
  });
  return w;
}

StopSignalWatcher::~StopSignalWatcher() {
  const char wake = 0;
  while (::write(g_signal_pipe[1], &wake, 1) < 0 && errno == EINTR) {
  }
  thread_.join();
}

}  // namespace prism
