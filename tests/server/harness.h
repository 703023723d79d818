// Test harness for the service tests: child processes (prism-server,
// prism-worker) on loopback, temporary directories, and an HTTP client.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

namespace prism::testing {

using nlohmann::json;

inline std::string MakeTempDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("prism_" + name + "_" + std::to_string(::getpid()) + "_" +
                    std::to_string(std::chrono::steady_clock::now().time_since_epoch().count() % 1000000));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

// Polls `pred` every 20 ms until it holds or `timeout` passes.
inline bool WaitFor(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto end = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < end) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return pred();
}

// A child process with stdout and stderr appended to a log file.
class Process {
 public:
  Process(std::vector<std::string> argv, const std::map<std::string, std::string>& env, const std::string& log_path)
      : log_path_(log_path) {
    std::vector<std::string> envs;
    for (char** e = environ; *e; ++e) {
      const std::string kv = *e;
      const std::string key = kv.substr(0, kv.find('='));
      if (!env.count(key) && key.rfind("PRISM_", 0) != 0) envs.push_back(kv);
    }
    for (const auto& [k, v] : env) envs.push_back(k + "=" + v);
    std::vector<char*> args, envp;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    for (auto& e : envs) envp.push_back(e.data());
    envp.push_back(nullptr);
    const int fd = ::open(log_path.c_str(), O_WRONLY | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
    pid_ = ::fork();
    if (pid_ == 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
      ::execve(args[0], args.data(), envp.data());
      ::_exit(127);
    }
    ::close(fd);
  }
  ~Process() {
    if (Running()) {
      Signal(SIGKILL);
      Wait();
    }
  }
  Process(const Process&) = delete;
  Process& operator=(const Process&) = delete;

  pid_t pid() const { return pid_; }
  void Signal(int sig) {
    if (pid_ > 0 && exit_code_ == kRunning) ::kill(pid_, sig);
  }
  bool Running() {
    if (exit_code_ != kRunning) return false;
    int status = 0;
    if (::waitpid(pid_, &status, WNOHANG) == pid_) {
      exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
      return false;
    }
    return true;
  }
  // Waits for exit; the exit code, or 128 + signal.
  int Wait() {
    if (exit_code_ != kRunning) return exit_code_;
    int status = 0;
    ::waitpid(pid_, &status, 0);
    exit_code_ = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
    return exit_code_;
  }
  // Waits up to `timeout` for exit; -1 if still running.
  int WaitFor(std::chrono::milliseconds timeout) {
    prism::testing::WaitFor([&] { return !Running(); }, timeout);
    return Running() ? -1 : exit_code_;
  }
  std::string Log() const {
    std::ifstream in(log_path_);
    return std::string(std::istreambuf_iterator<char>(in), {});
  }

 private:
  static constexpr int kRunning = -1000;
  pid_t pid_ = -1;
  int exit_code_ = kRunning;
  std::string log_path_;
};

struct Response {
  int status = 0;  // 0: no response (connection failed)
  std::string body;
  std::string content_type;
  std::string location;
  std::string www_authenticate;
  json Json() const { return json::parse(body, nullptr, false); }
};

// A small synchronous HTTP client for one base URL.
class Http {
 public:
  explicit Http(const std::string& url, const std::string& token = "") : client_(url) {
    if (!token.empty()) client_.set_bearer_token_auth(token);
    client_.set_connection_timeout(5, 0);
    client_.set_read_timeout(30, 0);
    client_.set_keep_alive(true);
    client_.set_tcp_nodelay(true);
  }
  Response Get(const std::string& path) { return Wrap(client_.Get(path.c_str())); }
  Response Get(const std::string& path, const httplib::Headers& headers) { return Wrap(client_.Get(path.c_str(), headers)); }
  Response Post(const std::string& path, const std::string& body, const httplib::Headers& headers = {}) {
    return Wrap(client_.Post(path.c_str(), headers, body, "application/json"));
  }
  Response Post(const std::string& path, const json& body, const httplib::Headers& headers = {}) {
    return Post(path, body.dump(), headers);
  }

 private:
  static Response Wrap(const httplib::Result& r) {
    Response out;
    if (!r) return out;
    out.status = r->status;
    out.body = r->body;
    out.content_type = r->get_header_value("Content-Type");
    out.location = r->get_header_value("Location");
    out.www_authenticate = r->get_header_value("WWW-Authenticate");
    return out;
  }
  httplib::Client client_;
};

// prism-server on a free loopback port with a database in `dir`.
class ServerProcess {
 public:
  ServerProcess(const std::string& dir, std::vector<std::string> extra = {},
                std::map<std::string, std::string> env = {}, int port = 0)
      : dir_(dir) {
    const std::string port_file = dir + "/port";
    std::filesystem::remove(port_file);
    std::vector<std::string> argv = {PRISM_SERVER_BIN, "--listen", "127.0.0.1:" + std::to_string(port), "--db",
                                     dir + "/prism.db", "--port-file", port_file};
    argv.insert(argv.end(), extra.begin(), extra.end());
    process_ = std::make_unique<Process>(argv, env, dir + "/server.log");
    ready_ = prism::testing::WaitFor(
        [&] {
          std::ifstream in(port_file);
          return static_cast<bool>(in >> port_) || !process_->Running();
        },
        std::chrono::seconds(20));
    ready_ = ready_ && process_->Running() && port_ > 0;
  }
  bool ready() const { return ready_; }
  int port() const { return port_; }
  std::string url() const { return "http://127.0.0.1:" + std::to_string(port_); }
  Process& process() { return *process_; }
  std::string Log() const { return process_->Log(); }

 private:
  std::string dir_;
  std::unique_ptr<Process> process_;
  int port_ = 0;
  bool ready_ = false;
};

inline std::unique_ptr<Process> StartWorker(const std::string& url, const std::string& dir, const std::string& name,
                                            std::vector<std::string> extra = {},
                                            std::map<std::string, std::string> env = {}) {
  std::vector<std::string> argv = {PRISM_WORKER_BIN, "--server", url, "--name", name, "--poll-ms", "50"};
  argv.insert(argv.end(), extra.begin(), extra.end());
  return std::make_unique<Process>(argv, env, dir + "/" + name + ".log");
}

// Waits until sweep `id` reaches a terminal status; returns its last summary.
inline json WaitForSweep(Http& http, int64_t id, std::chrono::milliseconds timeout) {
  json last;
  prism::testing::WaitFor(
      [&] {
        Response r = http.Get("/v1/sweeps/" + std::to_string(id));
        if (r.status != 200) return false;
        last = r.Json();
        const std::string s = last.value("status", "");
        return s == "succeeded" || s == "failed" || s == "cancelled";
      },
      timeout);
  return last;
}

}  // namespace prism::testing
