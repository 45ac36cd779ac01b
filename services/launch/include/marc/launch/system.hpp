// SYSTEM.yaml: which processes make up a system, how each is started, restarted and where, and
// the mission the supervisor runs. Loaded with errors that name file:line and the key.
//
//   version: 1
//   name: fbl-lockstep
//   domain: 42                 # default of every process (MARC_DOMAIN / --domain override)
//   dds: cyclonedds            # default vendor
//   clock: lockstep            # realtime | lockstep, passed to every process
//   qos: qos/marc.qos.yaml     # optional
//   hosts:                     # optional; a host may be a network namespace (ip netns)
//     a: {netns: marc-a, iface: veth-a}   # iface: passed as --iface to its processes
//   processes:
//     - name: plant            # unique; also the agent id (--name)
//       role: plant            # -> build/bin/marc-plant (or `exec: /path/to/binary`)
//       args: [--case, "2"]
//       dds: fastdds           # per-process override
//       host: a                # default: local
//       respawn: on-failure    # never (default) | on-failure
//       backoff: 0ms           # first restart delay; then doubling (from >= 100 ms) up to
//                              # max_backoff (8s); a run of >= 10 s resets it and max_restarts
//       max_restarts: 5
//       standby: true          # control agents, planner: a hot standby "<name>.standby" (strength 50)
//       standby_host: b        # where the standby runs (default: the primary's host)
//       handback: true         # the restarted primary takes its wheel back (false: strength 25)
//   args:                      # optional: the ${NAME}s of the processes' args, declared
//     MARC_CASE: {default: "1", help: "thesis case"}   # a default makes it optional
//     MARC_RUN_DIR: {help: "run directory"}             # none: must be given
//   security:                  # optional: DDS Security (docs/security.md)
//     keystore: keys           # made by `marc security init/create`; relative: to this file
//     enabled: true            # false: run plain with the keystore kept
//   mission:
//     goal: [35, 35]           # or, instead of a goal, the trajectory-tracking task (issue 18):
//     # track: figure-eight,duration=60   # plant::parse_track; passed to every navigator as --track
//     tolerance: 0.25
//     timeout: 120s            # the supervisor stops the system after this
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "marc/plant/tracking.hpp"

namespace marc::launch {

using Millis = std::chrono::milliseconds;

enum class Respawn : std::uint8_t { kNever, kOnFailure };

struct HostSpec {
  std::string name;
  std::string netns;  // empty: this machine's own network
  std::string iface;  // the interface its processes pin (--iface); empty: the QoS file's
};

struct ProcessSpec {
  std::string name;
  std::string role;  // plant | estimator | navigator | fbl | planner | monitor | control | ...
  std::string exec;  // explicit executable (else marc-<role> beside marc)
  std::vector<std::string> args;
  std::string dds;  // "" = the system's
  std::optional<int> domain;
  std::string qos;
  std::string host = "local";
  Respawn respawn = Respawn::kNever;
  Millis backoff{0};
  Millis max_backoff{8000};
  int max_restarts = 5;
  // Hot standby (control agents and the planner; the planner pair get --peer, its standby a
  // memory file of its own, <file>.standby): `standby: true` adds a second instance "<name>.standby" whose
  // wheel commands have ownership strength 50 against the primary's 100 (EXCLUSIVE ownership:
  // the plant takes the strongest live writer); `handback: false` restarts the primary with
  // strength 25, so the standby keeps the wheel once it took over.
  bool standby = false;
  bool handback = true;
  // The standby's host (`standby_host:`, default the primary's): a standby on another machine
  // also survives the loss of the primary's host.
  std::string standby_host;
  std::string standby_of;  // set on the standby instance: the primary's name
  // `rt_priority: N` (1..99): the process runs SCHED_FIFO at priority N, set by the supervisor
  // between fork and exec, so every thread it makes (the DDS vendor's too) inherits it. For the
  // control path of a real-time system (docs/benchmarks.md); 0: the normal scheduler. A
  // standby gets its primary's.
  int rt_priority = 0;
  int line = 0;  // where it is defined (for messages)
};

struct MissionSpec {
  std::optional<std::pair<double, double>> goal;
  std::optional<plant::TrackTask> track;  // exclusive with goal
  double tolerance = 0.25;
  Millis timeout{120000};
  std::string host = "local";  // where the supervisor that runs the mission is
};

// An argument of the system: ${NAME} in a process's args takes, in this order, the value given
// with `marc launch --set NAME=VALUE`, the environment variable NAME, the default here.
struct ArgSpec {
  std::string name;
  std::optional<std::string> default_value;
  std::string help;
  std::optional<std::string> set;  // --set NAME=VALUE
  int line = 0;                    // where it is declared (0: not declared, only used)
};

struct SystemSpec {
  std::string origin;  // file name
  std::string name;
  int domain = 0;
  std::string dds = "cyclonedds";
  std::string clock = "realtime";
  std::string qos;
  // DDS Security: every process, the mission and marc's tools run with the identity of their
  // name in this keystore (absolute; empty: security off). `marc launch --keystore` overrides.
  std::string keystore;
  std::map<std::string, HostSpec> hosts;  // always has "local"
  std::vector<ProcessSpec> processes;
  MissionSpec mission;
  // Every ${NAME} used in the processes' args, declared under `args:` or not (then no default,
  // no help).
  std::map<std::string, ArgSpec> args;
};

// `--set NAME=VALUE` on a loaded system: the value its ${NAME}s take. Throws ConfigError when the
// text is not NAME=VALUE or the system has no argument NAME (naming the ones it has).
void set_argument(SystemSpec& s, const std::string& name_eq_value);
// `--goal X,Y` on a loaded system: the mission drives to (X, Y) m instead of the file's goal or
// track (timeout and tolerance stay the file's). Throws ConfigError when the text is not two
// numbers within +-1e5 or a navigator of the system tracks a trajectory of its own (--track in its
// args: it would ignore the goal).
void set_goal(SystemSpec& s, const std::string& x_comma_y);
// The value ${NAME} takes (--set, then the environment, then the default); nullopt when none.
std::optional<std::string> argument_value(const SystemSpec& s, const std::string& name);
// One line per argument: NAME, where its value comes from, its help ("marc launch --show-args").
std::string describe_arguments(const SystemSpec& s);

// Throws bus::ConfigError "<file>:<line>: key '<key>': <problem>; <fix>".
SystemSpec load_system(const std::string& path);
SystemSpec parse_system(const std::string& text, const std::string& origin);

// A shipped system name (e.g. "fbl-lockstep") or a path -> the file to load.
std::string resolve_system(const std::string& name_or_path);
std::vector<std::string> shipped_systems();

}  // namespace marc::launch
