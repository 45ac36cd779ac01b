#include "marc/launch/supervisor.hpp"

#include <fcntl.h>
#include <sched.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <thread>

#include "marc/bus/security.hpp"
#include "marc/service/mission.hpp"
#include "marc/service/runtime.hpp"

extern char** environ;

namespace marc::launch {

using Clock = std::chrono::steady_clock;

const char* to_string(ChildState s) {
  switch (s) {
    case ChildState::kRunning:
      return "running";
    case ChildState::kBackoff:
      return "restarting";
    case ChildState::kExited:
      return "exited";
    case ChildState::kFailed:
      return "failed";
    case ChildState::kStopped:
      return "stopped";
  }
  return "?";
}

namespace {
bool g_quiet = false;
void say(const char* fmt, const std::string& a) {
  if (g_quiet) return;
  char ts[16];
  const std::time_t t = std::time(nullptr);
  std::strftime(ts, sizeof ts, "%H:%M:%S", std::localtime(&t));
  std::printf("%s launch: ", ts);
  std::printf(fmt, a.c_str());
  std::printf("\n");
  std::fflush(stdout);
}
// The last non-empty line of a process's log (its error, when it failed), at most 400 characters.
std::string last_line(const std::string& path) {
  std::ifstream in(path);
  std::string line, last = "(its log is empty)";
  while (std::getline(in, line)) {
    if (!line.empty()) last = line;
  }
  return last.size() > 400 ? last.substr(0, 400) + "..." : last;
}

std::string describe_status(int st) {
  if (st >= 128) return "killed by signal " + std::to_string(st - 128) + " (" + strsignal(st - 128) + ")";
  return "exit code " + std::to_string(st);
}
const std::vector<std::string> kMarcRoles{"plant", "estimator", "navigator", "fbl", "planner", "monitor", "control"};
bool is_marc_role(const std::string& r) {
  return std::find(kMarcRoles.begin(), kMarcRoles.end(), r) != kMarcRoles.end();
}
}  // namespace

Supervisor::Supervisor(SystemSpec spec, SupervisorOptions opt) : spec_(std::move(spec)), opt_(std::move(opt)) {
  if (const char* id = std::getenv("MARC_LAUNCH_ID"); id && *id) {
    launch_id_ = id;
  } else {
    timespec now{};
    ::clock_gettime(CLOCK_REALTIME, &now);
    launch_id_ = spec_.name + "-" + std::to_string(::getpid()) + "-" + std::to_string(now.tv_sec) + "." +
                 std::to_string(now.tv_nsec / 1000);
  }
  for (const auto& p : spec_.processes) {
    if (!opt_.all_hosts && p.host != opt_.host) continue;
    Child c;
    c.spec = p;
    c.vendor = opt_.dds ? *opt_.dds : (p.dds.empty() ? spec_.dds : p.dds);
    c.domain = opt_.domain ? *opt_.domain : (p.domain ? *p.domain : spec_.domain);
    c.next_backoff = p.backoff;
    if (p.exec.empty() && !is_marc_role(p.role)) {
      throw bus::ConfigError(spec_.origin + ":" + std::to_string(p.line) + ": role '" + p.role + "' has no marc-" +
                             p.role +
                             " executable; give 'exec:' or one of plant, "
                             "estimator, navigator, fbl, planner, monitor, control");
    }
    children_.push_back(std::move(c));
  }
}

std::vector<std::string> Supervisor::command_of(const Child& c) const {
  std::vector<std::string> argv;
  const auto& host = spec_.hosts.at(c.spec.host);
  if (!host.netns.empty()) argv = {"/usr/sbin/ip", "netns", "exec", host.netns};
  argv.push_back(c.spec.exec.empty() ? opt_.bin_dir + "/marc-" + c.spec.role : c.spec.exec);
  if (c.spec.exec.empty()) {  // our processes take the common options
    argv.insert(argv.end(), {"--name", c.spec.name, "--dds", c.vendor, "--domain", std::to_string(c.domain), "--clock",
                             spec_.clock});
    if (!host.iface.empty()) argv.insert(argv.end(), {"--iface", host.iface});
    const std::string qos = c.spec.qos.empty() ? spec_.qos : c.spec.qos;
    if (!qos.empty()) argv.insert(argv.end(), {"--qos", qos});
  }
  for (const auto& a : c.spec.args) argv.push_back(expand(a, c));
  // The mission's tracking task is every navigator's (one definition: the judge scores the same).
  if (spec_.mission.track && c.spec.role == "navigator" && c.spec.exec.empty()) {
    argv.insert(argv.end(), {"--track", plant::to_string(*spec_.mission.track)});
  }
  // A primary that does not take its wheel back from its hot standby comes back weaker.
  if (c.spec.standby && !c.spec.handback && c.restarts > 0) argv.insert(argv.end(), {"--strength", "25"});
  return argv;
}

// ${NAME} in an argument is replaced by the system's argument NAME (--set, the environment, the
// default under args:; e.g. a run directory or the controller file a scenario trained); one with
// no value is an error naming it.
std::string Supervisor::expand(const std::string& arg, const Child& c) const {
  std::string out;
  for (std::size_t i = 0; i < arg.size(); ++i) {
    if (arg[i] == '$' && i + 1 < arg.size() && arg[i + 1] == '{') {
      const auto end = arg.find('}', i + 2);
      if (end == std::string::npos) break;
      const std::string name = arg.substr(i + 2, end - i - 2);
      const auto v = argument_value(spec_, name);
      if (!v) {
        throw bus::ConfigError(spec_.origin + ":" + std::to_string(c.spec.line) + ": process '" + c.spec.name +
                               "': argument '" + arg + "' needs " + name + ": give --set " + name +
                               "=VALUE, set the environment variable " + name + ", or a default under args:");
      }
      out += *v;
      i = end;
    } else {
      out += arg[i];
    }
  }
  return out;
}

void Supervisor::start(Child& c) {
  const auto argv = command_of(c);
  const std::string log = opt_.log_dir + "/" + c.spec.name + ".log";
  const pid_t parent = ::getpid();
  // The environment of the child, made before the fork (nothing but async-signal-safe calls
  // after it): the supervisor's, with this launch's MARC_LAUNCH_ID.
  std::vector<std::string> env_s{"MARC_LAUNCH_ID=" + launch_id_};
  for (char** e = environ; e && *e; ++e) {
    if (std::strncmp(*e, "MARC_LAUNCH_ID=", 15) != 0) env_s.emplace_back(*e);
  }
  std::vector<char*> env;
  for (auto& e : env_s) env.push_back(e.data());
  env.push_back(nullptr);
  std::vector<char*> a;
  for (const auto& s : argv) a.push_back(const_cast<char*>(s.c_str()));
  a.push_back(nullptr);
  const std::string rt_refused =
      c.spec.rt_priority == 0 ? std::string()
                              : "launch: " + c.spec.name + ": rt_priority " + std::to_string(c.spec.rt_priority) +
                                    ": SCHED_FIFO refused (it needs root, CAP_SYS_NICE or `ulimit -r` >= " +
                                    std::to_string(c.spec.rt_priority) + "): running with the normal scheduler\n";
  // Built before fork: between fork and exec the child may only make async-signal-safe calls
  // (the supervisor has other threads; stdio's lock may be held by one of them at the fork).
  const std::string exec_failed = "launch: cannot execute " + argv[0] + ": ";
  const pid_t pid = ::fork();
  if (pid == 0) {
    sigset_t none;
    sigemptyset(&none);
    pthread_sigmask(SIG_SETMASK, &none, nullptr);  // the supervisor blocks INT/TERM/CHLD
    ::setpgid(0, 0);                               // a terminal's Ctrl-C reaches the supervisor, which forwards it
    // If the supervisor dies (even by SIGKILL) its processes are told to stop: no orphans.
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(0);  // it died before prctl took effect
    const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    if (fd >= 0) {
      ::dup2(fd, 1);
      ::dup2(fd, 2);
    }
    if (c.spec.rt_priority > 0) {  // before exec: every thread of the process inherits it
      sched_param sp{};
      sp.sched_priority = c.spec.rt_priority;
      if (::sched_setscheduler(0, SCHED_FIFO, &sp) != 0) {
        [[maybe_unused]] const auto w = ::write(2, rt_refused.data(), rt_refused.size());
      }
    }
    ::execve(a[0], a.data(), env.data());
    const char* err = ::strerrorname_np(errno);  // a static name ("ENOENT"): no locale, no lock
    if (err == nullptr) err = "unknown error";
    [[maybe_unused]] auto w1 = ::write(2, exec_failed.data(), exec_failed.size());
    [[maybe_unused]] auto w2 = ::write(2, err, std::strlen(err));
    [[maybe_unused]] auto w3 = ::write(2, "\n", 1);
    ::_exit(127);
  }
  if (pid < 0) {
    c.state = ChildState::kFailed;
    say("%s: fork failed", c.spec.name);
    return;
  }
  c.pid = pid;
  c.state = ChildState::kRunning;
  c.started_at = Clock::now();
  // The child sets its scheduler before exec; set it from here too, so that it holds by the time
  // the line below says so (the child may not have run yet: under load a test read SCHED_OTHER
  // right after the line). The same policy twice is harmless; a refusal is the child's to log.
  std::string sched;
  if (c.spec.rt_priority > 0) {
    sched_param sp{};
    sp.sched_priority = c.spec.rt_priority;
    sched = ::sched_setscheduler(pid, SCHED_FIFO, &sp) == 0 ? ", SCHED_FIFO " + std::to_string(c.spec.rt_priority)
                                                            : ", SCHED_FIFO refused";
  }
  say("%s", c.spec.name + " (" + c.spec.role + ", " + c.vendor + ", host " + c.spec.host + ") started, pid " +
                std::to_string(pid) + (c.restarts ? ", restart " + std::to_string(c.restarts) : "") + sched);
}

void Supervisor::reap() {
  int st = 0;
  pid_t pid;
  while ((pid = ::waitpid(-1, &st, WNOHANG)) > 0) {
    for (auto& c : children_) {
      if (c.pid != pid) continue;
      c.pid = -1;
      c.last_status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      const bool failed = c.last_status != 0;
      if (stopping_) {
        c.state = ChildState::kStopped;
        say("%s", c.spec.name + " stopped (" + describe_status(c.last_status) + ")");
      } else if (c.last_status == 2) {
        // Its configuration is wrong (service::run_service's exit code for a ConfigError): a
        // restart gives the same, and the rest of the system would run on without it.
        c.state = ChildState::kFailed;
        config_error_ = true;
        const std::string log = opt_.log_dir + "/" + c.spec.name + ".log";
        say("%s", c.spec.name + " exited with a configuration error (exit code 2): " + last_line(log) + " (" + log +
                      "); stopping the launch");
      } else if (failed && c.spec.respawn == Respawn::kOnFailure &&
                 (Clock::now() - c.started_at >= kStableRun || c.recent_restarts < c.spec.max_restarts)) {
        if (Clock::now() - c.started_at >= kStableRun) {  // it had been running well
          c.recent_restarts = 0;
          c.next_backoff = c.spec.backoff;
        }
        c.state = ChildState::kBackoff;
        c.respawn_at = Clock::now() + c.next_backoff;
        say("%s", c.spec.name + " " + describe_status(c.last_status) + ": restart " +
                      std::to_string(c.recent_restarts + 1) + "/" + std::to_string(c.spec.max_restarts) + " in " +
                      std::to_string(c.next_backoff.count()) + " ms");
        ++c.recent_restarts;
        // Doubling, from at least 100 ms when the first restart was immediate (backoff 0).
        c.next_backoff = std::min(std::max(c.next_backoff * 2, std::chrono::milliseconds(100)), c.spec.max_backoff);
      } else {
        c.state = failed ? ChildState::kFailed : ChildState::kExited;
        say("%s", c.spec.name + " " + describe_status(c.last_status) +
                      (failed && c.spec.respawn == Respawn::kOnFailure ? " (no restarts left)" : ""));
      }
    }
  }
}

void Supervisor::stop_all() {
  stopping_ = true;
  for (auto& c : children_) {
    if (c.pid > 0) ::kill(c.pid, SIGTERM);
    if (c.state == ChildState::kBackoff) c.state = ChildState::kStopped;
  }
  bus::Waker w;
  service::StopSignal::Scoped attached(&w);
  const auto end = Clock::now() + opt_.grace;
  auto alive = [&] {
    return std::any_of(children_.begin(), children_.end(), [](const Child& c) { return c.pid > 0; });
  };
  while (alive() && Clock::now() < end) {
    reap();
    if (alive()) w.wait_until(std::min(end, Clock::now() + std::chrono::milliseconds(100)));
  }
  for (auto& c : children_) {
    if (c.pid > 0) {
      say("%s", c.spec.name + " did not stop within the grace period: SIGKILL");
      ::kill(c.pid, SIGKILL);
    }
  }
  for (auto& c : children_) {
    if (c.pid > 0) {
      int st = 0;
      ::waitpid(c.pid, &st, 0);
      c.pid = -1;
      c.last_status = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      c.state = ChildState::kStopped;
    }
  }
}

void Supervisor::print_table() const {
  std::printf("%-14s %-10s %-11s %-7s %-11s %-8s %s\n", "PROCESS", "ROLE", "VENDOR", "HOST", "STATE", "RESTARTS",
              "LAST EXIT");
  for (const auto& c : children_) {
    std::printf("%-14s %-10s %-11s %-7s %-11s %-8d %s\n", c.spec.name.c_str(), c.spec.role.c_str(), c.vendor.c_str(),
                c.spec.host.c_str(), to_string(c.state), c.restarts,
                c.state == ChildState::kRunning ? "-" : describe_status(c.last_status).c_str());
  }
  std::fflush(stdout);
}

int Supervisor::run() {
  if (!spec_.keystore.empty()) {
    // Before any thread: the children inherit it, and each one takes the identity of its own
    // --name (so a user's MARC_SECURITY_ENCLAVE must not reach them); the mission's participant
    // is "launch".
    ::setenv(bus::kKeystoreEnv, spec_.keystore.c_str(), 1);
    ::unsetenv(bus::kEnclaveEnv);
  }
  g_quiet = opt_.quiet;
  service::StopSignal::install();
  if (children_.empty()) {
    std::fprintf(stderr, "launch: %s has no process on host '%s'\n", spec_.origin.c_str(), opt_.host.c_str());
    return 2;
  }
  for (const auto& c : children_) (void)command_of(c);  // every argument resolves before anything starts
  std::filesystem::create_directories(opt_.log_dir);
  say("%s", "system " + spec_.name + " (" + spec_.origin + "), host " + opt_.host + ", clock " + spec_.clock +
                (spec_.keystore.empty() ? std::string() : ", DDS Security with keystore " + spec_.keystore) +
                ", logs in " + opt_.log_dir);
  bus::Waker waker;
  service::StopSignal::Scoped attached(&waker);
  for (auto& c : children_) start(c);

  // The mission runs on its own thread and participant; it ends the run when it is decided.
  std::atomic<bool> mission_done{false};
  service::Outcome outcome;
  std::thread mission;
  const bool has_mission = opt_.run_mission && (opt_.all_hosts || spec_.mission.host == opt_.host) &&
                           (spec_.mission.goal.has_value() || spec_.mission.track.has_value());
  if (has_mission) {
    mission = std::thread([&] {
      try {
        auto qos = std::make_shared<bus::QosFile>(
            bus::QosFile::load(spec_.qos.empty() ? bus::QosFile::default_path() : spec_.qos));
        const int domain = opt_.domain ? *opt_.domain : spec_.domain;
        bus::ParticipantConfig pc{bus::parse_vendor(opt_.dds ? *opt_.dds : spec_.dds), domain, "launch"};
        if (const auto& h = spec_.hosts.at(opt_.host); !h.iface.empty()) {
          auto ps = qos->participant();
          ps.interface = h.iface;
          pc.settings = ps;
        }
        auto part = bus::make_participant(pc, qos);
        const auto stop = [this] { return service::StopSignal::requested() || config_error_; };
        if (spec_.mission.track) {
          outcome = service::wait_for_track(*part, service::parse_clock(spec_.clock), *spec_.mission.track,
                                            plant::TrackingCriterion{}, spec_.mission.timeout, stop);
        } else {
          mission::Goal g;
          g.id(static_cast<std::uint32_t>(std::time(nullptr) & 0x7fffffff));
          g.x(spec_.mission.goal->first);
          g.y(spec_.mission.goal->second);
          g.tolerance(spec_.mission.tolerance);
          bus::Writer<mission::Goal> gw(*part, std::string(topics::kGoal.name));
          // Durable: the navigator gets it whenever it (re)joins while we run.
          if (!gw.write(g)) std::fprintf(stderr, "launch: mission: the goal was refused (out of range)\n");
          outcome = service::wait_for_goal(*part, service::parse_clock(spec_.clock), spec_.mission.goal,
                                           spec_.mission.timeout, stop);
        }
      } catch (const std::exception& e) {
        std::fprintf(stderr, "launch: mission: %s\n", e.what());
      }
      mission_done = true;
      waker.notify();
    });
  }

  while (!service::StopSignal::requested() && !mission_done && !config_error_) {
    reap();
    auto next = Clock::now() + std::chrono::seconds(5);
    for (auto& c : children_) {
      if (c.state != ChildState::kBackoff) continue;
      if (Clock::now() >= c.respawn_at) {
        ++c.restarts;
        start(c);
      } else {
        next = std::min(next, c.respawn_at);
      }
    }
    const bool any_left = std::any_of(children_.begin(), children_.end(), [](const Child& c) {
      return c.state == ChildState::kRunning || c.state == ChildState::kBackoff;
    });
    if (!any_left && !has_mission) break;
    if (opt_.on_tick) next = std::min(next, opt_.on_tick(*this));
    waker.wait_until(next);
  }
  if (mission_done && opt_.on_mission_end) opt_.on_mission_end(*this);
  if (service::StopSignal::requested()) {
    say("%s",
        std::string("signal ") + std::to_string(service::StopSignal::signal_number()) + ": stopping every process");
  }
  stop_all();
  if (mission.joinable()) mission.join();
  // Who failed for good while the system ran (no restarts left, or a failure of a process that
  // is not restarted) with nobody in its place: the mission may still be reached without it, but
  // not as planned. A primary whose hot standby runs on, or a standby whose primary does, is
  // covered (what the standby is for), though it is in the table.
  const auto alive = [&](const std::string& name) {
    return std::any_of(children_.begin(), children_.end(),
                       [&](const Child& o) { return o.spec.name == name && o.state != ChildState::kFailed; });
  };
  for (const auto& c : children_) {
    if (c.state != ChildState::kFailed) continue;
    const bool covered =
        (c.spec.standby && alive(c.spec.name + ".standby")) || (!c.spec.standby_of.empty() && alive(c.spec.standby_of));
    if (!covered || config_error_) outcome.given_up += (outcome.given_up.empty() ? "" : ", ") + c.spec.name;
  }
  outcome_ = outcome;
  if (!opt_.quiet) print_table();
  if (config_error_) return 2;
  if (has_mission) {
    if (!opt_.quiet) {
      std::printf("%s\n%s\n", service::scenario_header(outcome.tracking).c_str(),
                  service::scenario_row(outcome).c_str());
      if (!outcome.given_up.empty()) {
        std::printf("degraded: %s failed for good (see the table)\n", outcome.given_up.c_str());
      }
    }
    if (!outcome.reached) return 1;
    return outcome.given_up.empty() ? 0 : 3;
  }
  const bool clean = std::all_of(children_.begin(), children_.end(),
                                 [](const Child& c) { return c.last_status == 0 || c.last_status == 128 + SIGTERM; });
  return clean ? 0 : 1;
}

}  // namespace marc::launch
