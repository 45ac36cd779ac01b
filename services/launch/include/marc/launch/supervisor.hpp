// The supervisor of `marc launch`: starts the processes of a SYSTEM.yaml (this host's share),
// restarts the ones with respawn: on-failure (backoff doubling up to max_backoff, at most
// max_restarts), prints every state change, runs the mission, forwards SIGINT/SIGTERM, and stops
// everything it started by PID (SIGTERM, then SIGKILL after the grace period).
#pragma once

#include <sys/types.h>

#include <atomic>
#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "marc/launch/system.hpp"
#include "marc/service/mission.hpp"

namespace marc::launch {

class Supervisor;

struct SupervisorOptions {
  std::string bin_dir;             // where marc-<role> live (beside `marc`)
  std::string host = "local";      // start only this host's processes (--host)
  bool all_hosts = false;          // start every host's processes (marc chaos --net: hosts are namespaces here)
  std::string log_dir;             // one <name>.log per process
  std::optional<std::string> dds;  // override every process's vendor
  std::optional<int> domain;       // override the system's domain
  std::chrono::milliseconds grace{10000};
  bool run_mission = true;
  bool quiet = false;  // no state lines, no tables (marc scenario prints its own)
  // Called on the supervisor's thread after every reap (children are safe to read and signal
  // there); returns when it wants to be called again (marc chaos's nemesis).
  std::function<std::chrono::steady_clock::time_point(Supervisor&)> on_tick;
  // Called once on the supervisor's thread when the mission is decided, before anything stops.
  std::function<void(Supervisor&)> on_mission_end;
};

enum class ChildState : std::uint8_t { kRunning, kBackoff, kExited, kFailed, kStopped };
const char* to_string(ChildState s);

struct Child {
  ProcessSpec spec;
  std::string vendor;
  int domain = 0;
  pid_t pid = -1;
  ChildState state = ChildState::kExited;
  int restarts = 0;         // all restarts (shown)
  int recent_restarts = 0;  // since it last ran stably (>= kStableRun): what max_restarts limits
  int last_status = 0;      // exit code, or 128 + signal
  std::chrono::steady_clock::time_point started_at{};
  std::chrono::steady_clock::time_point respawn_at{};
  std::chrono::milliseconds next_backoff{0};
};

// A child that ran this long before failing counts as stable: its backoff and its budget of
// max_restarts start again (a crash loop is stopped, a chaos test's kills minutes apart are not).
inline constexpr std::chrono::seconds kStableRun{10};

class Supervisor {
 public:
  Supervisor(SystemSpec spec, SupervisorOptions opt);
  // Runs until the mission ends (exit code 0 reached, 1 not reached, 3 reached degraded: a
  // process failed for good, named in the table and in outcome().given_up), or until a signal
  // (0 when every process stopped cleanly), then stops everything. 2: nothing to start, or a
  // process exited with a configuration error (its exit code 2): the launch stops at once.
  int run();
  const std::vector<Child>& children() const { return children_; }
  const SystemSpec& spec() const { return spec_; }
  int domain() const { return opt_.domain ? *opt_.domain : spec_.domain; }
  const service::Outcome& outcome() const { return outcome_; }  // after run()
  // argv a process is started with (for tests and --dry-run).
  std::vector<std::string> command_of(const Child& c) const;

 private:
  std::string expand(const std::string& arg, const Child& c) const;
  void start(Child& c);
  void reap();
  void stop_all();
  void print_table() const;
  SystemSpec spec_;
  SupervisorOptions opt_;
  std::vector<Child> children_;
  // What this launch's processes get as MARC_LAUNCH_ID, the same across their restarts: the
  // environment's MARC_LAUNCH_ID when set (one id for the supervisors of several hosts), else
  // made here. A planner resumes its stored mode only within one launch (docs/fault-tolerance.md).
  std::string launch_id_;
  bool stopping_ = false;
  std::atomic<bool> config_error_{false};  // a process exited 2: the launch stops
  service::Outcome outcome_;
};

}  // namespace marc::launch
