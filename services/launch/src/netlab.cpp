#include "marc/launch/netlab.hpp"

#include <dirent.h>
#include <fcntl.h>
#include <linux/if.h>
#include <linux/if_tun.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <signal.h>
#include <spawn.h>
#include <sys/ioctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <deque>
#include <random>
#include <sstream>
#include <stdexcept>

#include "marc/bus/qos.hpp"

extern char** environ;

namespace marc::launch {
namespace {

using Clock = std::chrono::steady_clock;

// The lab's own threads take no signal: the supervisor's signal thread must get SIGCHLD and
// SIGTERM (a thread with them unblocked swallows them; see service::StopSignal).
void block_signals() {
  sigset_t all;
  sigfillset(&all);
  pthread_sigmask(SIG_BLOCK, &all, nullptr);
}

[[noreturn]] void bad(const std::string& text, const std::string& why) {
  throw bus::ConfigError("chaos: --net '" + text + "': " + why +
                         "; valid: 'loss P%' (0 < P <= 100), 'delay Dms' (0 < D <= 10000), "
                         "'partition HOST Ts' (a host of the system, or a process of a one-host system)");
}

// "50ms", "2s", "1.5s" -> milliseconds; -1 when it is not a duration.
long long parse_ms(const std::string& s) {
  std::size_t used = 0;
  double v = 0;
  try {
    v = std::stod(s, &used);
  } catch (const std::exception&) {
    return -1;
  }
  const std::string unit = s.substr(used);
  if (!std::isfinite(v) || v < 0) return -1;
  if (unit == "ms") return std::llround(v);
  if (unit == "s") return std::llround(v * 1000.0);
  return -1;
}

// Runs /usr/sbin/ip with args; throws with its stderr when it fails.
void ip(const std::vector<std::string>& args) {
  std::vector<std::string> argv{"/usr/sbin/ip"};
  argv.insert(argv.end(), args.begin(), args.end());
  std::vector<char*> cv;
  for (auto& a : argv) cv.push_back(a.data());
  cv.push_back(nullptr);
  int err[2];
  if (::pipe2(err, O_CLOEXEC) != 0) throw std::runtime_error("netlab: pipe: " + std::string(std::strerror(errno)));
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_adddup2(&fa, err[1], 2);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &fa, nullptr, cv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  ::close(err[1]);
  std::string text;
  char buf[512];
  for (ssize_t n; (n = ::read(err[0], buf, sizeof buf)) > 0;) text.append(buf, static_cast<std::size_t>(n));
  ::close(err[0]);
  int status = 0;
  if (rc == 0) ::waitpid(pid, &status, 0);
  if (rc != 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
    std::string cmd;
    for (const auto& a : argv) cmd += (cmd.empty() ? "" : " ") + a;
    while (!text.empty() && (text.back() == '\n' || text.back() == ' ')) text.pop_back();
    throw std::runtime_error("netlab: `" + cmd + "` failed" + (text.empty() ? "" : ": " + text) +
                             (::geteuid() != 0 ? " (network namespaces need root)" : ""));
  }
}

// Namespaces mc<pid>-* whose process is gone (a chaos run that was killed).
void remove_stale() {
  DIR* d = ::opendir("/run/netns");
  if (d == nullptr) return;
  std::vector<std::string> stale;
  while (const dirent* e = ::readdir(d)) {
    const std::string n = e->d_name;
    if (n.rfind("mc", 0) != 0) continue;
    const auto dash = n.find('-');
    if (dash == std::string::npos) continue;
    const long pid = std::strtol(n.substr(2, dash - 2).c_str(), nullptr, 10);
    if (pid > 0 && ::kill(static_cast<pid_t>(pid), 0) != 0 && errno == ESRCH) stale.push_back(n);
  }
  ::closedir(d);
  for (const auto& n : stale) {
    try {
      ip({"netns", "del", n});
    } catch (const std::exception&) {
    }
  }
}

}  // namespace

NetFault parse_net_fault(const std::string& text) {
  std::istringstream in(text);
  std::vector<std::string> w;
  for (std::string t; in >> t;) w.push_back(t);
  NetFault f;
  f.text = text;
  if (w.empty()) bad(text, "empty");
  if (w[0] == "loss") {
    if (w.size() != 2 || w[1].size() < 2 || w[1].back() != '%') bad(text, "give the loss as a percentage");
    double p = -1;
    std::size_t used = 0;
    try {
      p = std::stod(w[1], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used != w[1].size() - 1) bad(text, "'" + w[1] + "' is not a percentage");
    if (!(p > 0 && p <= 100)) bad(text, "the loss must be in (0, 100] %");
    f.kind = NetFault::Kind::kLoss;
    f.loss = p / 100.0;
  } else if (w[0] == "delay") {
    const long long ms = w.size() == 2 ? parse_ms(w[1]) : -1;
    if (ms <= 0 || ms > 10000) bad(text, "give one delay in ms or s, in (0, 10 s]");
    f.kind = NetFault::Kind::kDelay;
    f.delay = std::chrono::milliseconds(ms);
  } else if (w[0] == "partition") {
    const long long ms = w.size() == 3 ? parse_ms(w[2]) : -1;
    if (ms <= 0) bad(text, "give the host and how long, e.g. 'partition planner 2s'");
    f.kind = NetFault::Kind::kPartition;
    f.host = w[1];
    f.duration = std::chrono::milliseconds(ms);
  } else {
    bad(text, "unknown fault '" + w[0] + "'");
  }
  return f;
}

struct NetLab::Port {
  std::string netns;
  int fd = -1;
  std::atomic<bool> cut{false};
};

NetLab::NetLab(const std::vector<std::string>& hosts, std::uint64_t seed)
    : prefix_("mc" + std::to_string(::getpid())), seed_(seed) {
  if (hosts.size() > 250) throw std::runtime_error("netlab: at most 250 hosts");
  remove_stale();
  std::vector<std::string> names{"obs"};
  names.insert(names.end(), hosts.begin(), hosts.end());
  try {
    for (std::size_t k = 0; k < names.size(); ++k) {
      auto p = std::make_unique<Port>();
      p->netns = prefix_ + "-" + std::to_string(k);
      ip({"netns", "add", p->netns});
      ports_.push_back(std::move(p));
      Port& port = *ports_.back();
      if (k > 0) {
        netns_[names[k]] = port.netns;
        port_of_[names[k]] = k;
      }
      // The TAP device is made inside the namespace (on a thread of its own, which enters it):
      // the hub keeps its file descriptor, the device lives as long as that is open.
      std::string why;
      std::thread([&] {
        block_signals();
        const int ns = ::open(("/run/netns/" + port.netns).c_str(), O_RDONLY | O_CLOEXEC);
        if (ns < 0 || ::setns(ns, CLONE_NEWNET) != 0) {
          why = "cannot enter " + port.netns + ": " + std::strerror(errno);
          if (ns >= 0) ::close(ns);
          return;
        }
        ::close(ns);
        const int fd = ::open("/dev/net/tun", O_RDWR | O_NONBLOCK | O_CLOEXEC);
        if (fd < 0) {
          why = std::string("/dev/net/tun: ") + std::strerror(errno);
          return;
        }
        ifreq ifr{};
        ifr.ifr_flags = IFF_TAP | IFF_NO_PI;
        std::strncpy(ifr.ifr_name, kIface, IFNAMSIZ - 1);
        if (::ioctl(fd, TUNSETIFF, &ifr) != 0) {
          why = std::string("TUNSETIFF: ") + std::strerror(errno);
          ::close(fd);
          return;
        }
        port.fd = fd;
      }).join();
      if (port.fd < 0) throw std::runtime_error("netlab: " + why);
      const std::string addr = "10.99.0." + std::to_string(k + 1) + "/24";
      ip({"-n", port.netns, "link", "set", "lo", "up"});
      ip({"-n", port.netns, "addr", "add", addr, "dev", kIface});
      ip({"-n", port.netns, "link", "set", kIface, "up"});
      ip({"-n", port.netns, "route", "add", "224.0.0.0/4", "dev", kIface});
    }
  } catch (...) {
    for (auto& p : ports_) {
      if (p->fd >= 0) ::close(p->fd);
      try {
        ip({"netns", "del", p->netns});
      } catch (const std::exception&) {
      }
    }
    throw;
  }
  hub_ = std::thread([this] {
    block_signals();
    run_hub();
  });
}

NetLab::~NetLab() {
  stop_ = true;
  if (hub_.joinable()) hub_.join();
  leave();
  for (auto& p : ports_) {
    if (p->fd >= 0) ::close(p->fd);
    try {
      ip({"netns", "del", p->netns});
    } catch (const std::exception&) {
    }
  }
}

void NetLab::enter() {
  if (home_ns_ < 0) home_ns_ = ::open("/proc/thread-self/ns/net", O_RDONLY | O_CLOEXEC);
  const int ns = ::open(("/run/netns/" + ports_[0]->netns).c_str(), O_RDONLY | O_CLOEXEC);
  if (ns < 0 || ::setns(ns, CLONE_NEWNET) != 0) {
    const std::string e = std::strerror(errno);
    if (ns >= 0) ::close(ns);
    throw std::runtime_error("netlab: cannot enter " + ports_[0]->netns + ": " + e);
  }
  ::close(ns);
}

void NetLab::leave() {
  if (home_ns_ < 0) return;
  (void)::setns(home_ns_, CLONE_NEWNET);
  ::close(home_ns_);
  home_ns_ = -1;
}

void NetLab::set_loss(double p) { loss_ppm_ = static_cast<std::uint32_t>(std::lround(std::clamp(p, 0.0, 1.0) * 1e6)); }
void NetLab::set_delay(std::chrono::milliseconds d) { delay_us_ = d.count() * 1000; }
void NetLab::set_cut(const std::string& host, bool cut) { ports_.at(port_of_.at(host))->cut = cut; }

NetLab::Counters NetLab::counters() const {
  return {c_frames_.load(), c_delivered_.load(), c_lost_.load(), c_cut_.load(), c_delayed_.load(), c_overflow_.load()};
}

void NetLab::run_hub() {
  struct Held {
    Clock::time_point due;
    std::size_t from;
    std::vector<std::uint8_t> frame;
  };
  std::deque<Held> held;  // in order of arrival; with one delay for all, also of due time
  constexpr std::size_t kMaxHeld = 200000;
  std::mt19937_64 rng(seed_ ^ 0x6e65746c6162ull);
  std::uniform_int_distribution<std::uint32_t> draw(0, 999999);
  std::vector<pollfd> pfd;
  for (const auto& p : ports_) pfd.push_back({p->fd, POLLIN, 0});
  std::vector<std::uint8_t> buf(65536);
  const auto deliver = [&](std::size_t from, const std::uint8_t* f, std::size_t n) {
    if (ports_[from]->cut) {
      ++c_cut_;
      return;
    }
    for (std::size_t j = 0; j < ports_.size(); ++j) {
      if (j == from) continue;
      if (ports_[j]->cut) {
        ++c_cut_;
        continue;
      }
      if (::write(ports_[j]->fd, f, n) == static_cast<ssize_t>(n)) {
        ++c_delivered_;
      } else {
        ++c_overflow_;
      }
    }
  };
  while (!stop_) {
    int timeout_ms = 50;
    if (!held.empty()) {
      const auto wait = std::chrono::duration_cast<std::chrono::microseconds>(held.front().due - Clock::now()).count();
      timeout_ms = static_cast<int>(std::clamp<long long>((wait + 999) / 1000, 0, 50));
    }
    if (::poll(pfd.data(), pfd.size(), timeout_ms) < 0 && errno != EINTR) break;
    const auto now = Clock::now();
    for (std::size_t k = 0; k < pfd.size(); ++k) {
      if ((pfd[k].revents & POLLIN) == 0) continue;
      for (int burst = 0; burst < 256; ++burst) {
        const ssize_t n = ::read(pfd[k].fd, buf.data(), buf.size());
        if (n <= 0) break;
        ++c_frames_;
        if (ports_[k]->cut) {
          ++c_cut_;
          continue;
        }
        const std::uint32_t ppm = loss_ppm_;
        if (ppm > 0 && draw(rng) < ppm) {
          ++c_lost_;
          continue;
        }
        const std::int64_t d = delay_us_;
        if (d > 0) {
          if (held.size() >= kMaxHeld) {
            ++c_overflow_;
            continue;
          }
          ++c_delayed_;
          held.push_back(
              {now + std::chrono::microseconds(d), k, std::vector<std::uint8_t>(buf.begin(), buf.begin() + n)});
        } else {
          deliver(k, buf.data(), static_cast<std::size_t>(n));
        }
      }
    }
    const auto t = Clock::now();
    while (!held.empty() && held.front().due <= t) {
      deliver(held.front().from, held.front().frame.data(), held.front().frame.size());
      held.pop_front();
    }
  }
}

}  // namespace marc::launch
