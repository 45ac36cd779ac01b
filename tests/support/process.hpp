// Test support: start a child process by path, stop it by PID (never by name), reap it with
// a bounded wait.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace marc::test {

// Where the project's executables are: $MARC_BIN_DIR, else beside this test binary (every
// executable lands in build/bin).
inline std::string bin_dir() {
  if (const char* d = std::getenv("MARC_BIN_DIR"); d && *d) return d;
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "build/bin";
  std::string self(buf, static_cast<std::size_t>(n));
  return self.substr(0, self.rfind('/'));
}

// The whole text of a file ("" if missing): logs and outputs of child processes.
inline std::string slurp(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

// Waits (bounded) until the file matches `re`; returns the first capture group (or the match),
// "" at the limit.
// from: only what was written at or after this byte offset counts (a file that already holds
// an earlier instance's matching line, e.g. a log appended to across restarts).
inline std::string wait_for_match(const std::string& path, const std::string& re, std::chrono::milliseconds limit,
                                  std::size_t from = 0) {
  const auto end = std::chrono::steady_clock::now() + limit;
  const std::regex rx(re);
  while (std::chrono::steady_clock::now() < end) {
    std::smatch m;
    const std::string all = slurp(path);
    const std::string s = from < all.size() ? all.substr(from) : std::string();
    if (std::regex_search(s, m, rx)) return m.size() > 1 ? m[1].str() : m[0].str();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return "";
}

// Evidence from a service that seems stuck: sends it SIGTERM and waits (bounded) for its stop
// deadline (service::run, MARC_STOP_DEADLINE_MS, 4 s by default) to write its phase and every
// thread's stack (gdb) into its log; returns that log. A service that stops in time just says
// so in its log. pid: the service's (a launcher's line "started, pid N"); 0 or less: the log only.
inline std::string stacks_of(int pid, const std::string& log,
                             std::chrono::milliseconds limit = std::chrono::seconds(15)) {
  if (pid <= 0 || ::kill(pid, SIGTERM) != 0) return slurp(log);
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end && ::kill(pid, 0) == 0) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  return slurp(log);
}

class Child {
 public:
  // stdout_path / stderr_path: redirect the child's output to these files (empty: inherit).
  explicit Child(std::vector<std::string> argv, const std::string& stdout_path = {},
                 const std::string& stderr_path = {}) {
    pid_ = ::fork();
    if (pid_ == 0) {
      auto redirect = [](const std::string& path, int fd) {
        if (path.empty()) return;
        const int f = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        if (f >= 0) ::dup2(f, fd);
      };
      redirect(stdout_path, 1);
      redirect(stderr_path, 2);
      std::vector<char*> a;
      for (auto& s : argv) a.push_back(s.data());
      a.push_back(nullptr);
      ::execv(a[0], a.data());
      ::_exit(127);
    }
  }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  ~Child() {
    if (pid_ > 0 && !reaped_) {
      ::kill(pid_, SIGKILL);
      int st;
      ::waitpid(pid_, &st, 0);
    }
  }
  pid_t pid() const { return pid_; }
  void signal(int sig) { ::kill(pid_, sig); }
  // Exit code (or 128 + signal); -1 if still running after `timeout` (then it is killed).
  int wait(std::chrono::milliseconds timeout) {
    const auto end = std::chrono::steady_clock::now() + timeout;
    int st = 0;
    while (std::chrono::steady_clock::now() < end) {
      const pid_t r = ::waitpid(pid_, &st, WNOHANG);
      if (r == pid_) {
        reaped_ = true;
        return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &st, 0);
    reaped_ = true;
    return -1;
  }

 private:
  pid_t pid_ = -1;
  bool reaped_ = false;
};

}  // namespace marc::test
