#include "common/util/subprocess.h"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

extern char** environ;

namespace prism {

StatusOr<std::unique_ptr<Subprocess>> Subprocess::Spawn(const std::vector<std::string>& argv, int child_fd,
                                                        const std::vector<std::string>* env) {
  if (argv.empty()) return InvalidArgument("subprocess: empty argv");
  if (child_fd < 3) return InvalidArgument("subprocess: child_fd must be >= 3 (0-2 are inherited)");
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) return Internal(std::string("subprocess: pipe: ") + std::strerror(errno));
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  // dup2 clears close-on-exec on the copy; the originals (O_CLOEXEC) close at exec.
  posix_spawn_file_actions_adddup2(&actions, fds[1], child_fd);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  std::vector<char*> envp;
  if (env) {
    for (const auto& e : *env) envp.push_back(const_cast<char*>(e.c_str()));
    envp.push_back(nullptr);
  }
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &actions, nullptr, args.data(), env ? envp.data() : environ);
  posix_spawn_file_actions_destroy(&actions);
  close(fds[1]);
  if (rc != 0) {
    close(fds[0]);
    return Internal("subprocess: cannot start " + argv[0] + ": " + std::strerror(rc));
  }
  return std::unique_ptr<Subprocess>(new Subprocess(pid, fds[0]));
}

Subprocess::~Subprocess() {
  if (!waited_) {
    Terminate();
    (void)Wait();
  }
}

void Subprocess::Terminate() {
  if (!waited_ && pid_ > 0) kill(pid_, SIGTERM);
}

Status Subprocess::Wait() {
  if (read_fd_ >= 0) {
    close(read_fd_);
    read_fd_ = -1;
  }
  if (waited_) return Status::Ok();
  int status = 0;
  pid_t r;
  do {
    r = waitpid(pid_, &status, 0);
  } while (r < 0 && errno == EINTR);
  waited_ = true;
  if (r < 0) return Internal(std::string("subprocess: waitpid: ") + std::strerror(errno));
  if (WIFEXITED(status)) {
    if (WEXITSTATUS(status) == 0) return Status::Ok();
    return Internal("exited with status " + std::to_string(WEXITSTATUS(status)));
  }
  if (WIFSIGNALED(status)) return Internal("killed by signal " + std::to_string(WTERMSIG(status)));
  return Internal("ended with wait status " + std::to_string(status));
}

Status WriteFully(int fd, const void* data, size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = write(fd, p, n);
    if (w < 0) {
      if (errno == EINTR) continue;
      return Internal(std::string("write: ") + std::strerror(errno));
    }
    p += w;
    n -= static_cast<size_t>(w);
  }
  return Status::Ok();
}

Status ReadFully(int fd, void* data, size_t n) {
  char* p = static_cast<char*>(data);
  const size_t want = n;
  while (n > 0) {
    const ssize_t r = read(fd, p, n);
    if (r < 0) {
      if (errno == EINTR) continue;
      return Internal(std::string("read: ") + std::strerror(errno));
    }
    if (r == 0)
      return DataLoss("pipe ended " + std::to_string(n) + " of " + std::to_string(want) + " bytes early");
    p += r;
    n -= static_cast<size_t>(r);
  }
  return Status::Ok();
}

std::string SelfExecutable() {
  // Resolved in the spawned child before its exec, where /proc/self is still a copy of this process: the
  // helper runs this very binary even if the file was rebuilt or replaced since it started.
  return "/proc/self/exe";
}

}  // namespace prism
