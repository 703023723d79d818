// A child process with one pipe from it: posix_spawn of an argv, the child's file descriptor `child_fd`
// (>= 3) connected to the write end of a pipe whose read end the parent keeps. The child inherits
// stdin, stdout and stderr, so its messages reach the same terminal or log. Used where work must run in
// separate processes rather than threads (e.g. Cube's collection, whose software GL renderer serialises
// threads; see common/dataset/collect.h).
//
// ReadFully / WriteFully move exactly n bytes across a pipe (retrying partial transfers and EINTR); a
// pipe that ends early is an error naming how many bytes were missing. The destructor of a Subprocess
// that was not waited for kills the child (SIGTERM) and reaps it, so no child outlives an error path.
#pragma once

#include <sys/types.h>

#include <cstddef>
#include <memory>
#include <string>
#include <vector>

#include "common/util/status.h"

namespace prism {

class Subprocess {
 public:
  // Starts argv[0] (a path, not searched in PATH) with argv; the child's `child_fd` (>= 3) is the pipe's write
  // end. `env`: the child's environment ("NAME=value" entries); null: this process's current one. Pass
  // the environment the process started with where a library may have changed it since: libxsmm's
  // initialisation adds OMP_PROC_BIND=TRUE, which makes libgomp pin a child's main thread to CPU 0 (measured:
  // two helpers then shared one core).
  static StatusOr<std::unique_ptr<Subprocess>> Spawn(const std::vector<std::string>& argv, int child_fd,
                                                     const std::vector<std::string>* env = nullptr);
  ~Subprocess();
  Subprocess(const Subprocess&) = delete;
  Subprocess& operator=(const Subprocess&) = delete;

  int read_fd() const { return read_fd_; }
  pid_t pid() const { return pid_; }

  // Closes the read end, waits for the child and returns its exit status ("exited with status 3",
  // "killed by signal 9" as an error; Ok for status 0).
  Status Wait();
  // Sends SIGTERM (a no-op once waited for).
  void Terminate();

 private:
  Subprocess(pid_t pid, int read_fd) : pid_(pid), read_fd_(read_fd) {}
  pid_t pid_ = -1;
  int read_fd_ = -1;
  bool waited_ = false;
};

Status WriteFully(int fd, const void* data, size_t n);
Status ReadFully(int fd, void* data, size_t n);

// A path that starts the running executable again ("/proc/self/exe", valid for Spawn: it names this process's
// binary even if the file on disk was replaced), for re-running oneself as a helper.
std::string SelfExecutable();

}  // namespace prism
