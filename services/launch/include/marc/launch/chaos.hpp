// marc chaos SYSTEM.yaml: a seeded nemesis during a mission, and a checker over what happened.
//
// The nemesis kills processes of the system with SIGKILL (by PID, from the supervisor's thread)
// at seeded times, cycling through a seeded shuffle of the eligible processes (respawn
// on-failure, not the plant: the simulated world is not an agent) so that every one gets a
// kill before any gets a second. An observer participant on the system's domain watches each
// process's output (control k: its wheel commands; estimator: the estimate; navigator: the
// reference; monitor: the fault vector; others: their status) and the statuses.
//
// Checked (each an invariant; the run fails when one does not hold):
//   mission   goal reached (or, with allow_shutdown — a case with an unlearnable fault —, a safe
//             shutdown the planner ordered);
//   recovered every killed process came back: the first output from a new writer after the kill
//             (the recovery time reported per kill and per role: p50 / p99 / max);
//   agents    at the mission's end every eligible process has a live status, and the control
//             agents agree on mode and active controller;
//   memory    the planner's SQLite memory (M_r, M_s) passes its integrity check, no controller id
//             is stored twice, every controller published on the memory topic is stored;
//   exclusions no sensor excluded in M_r unless a sensor fault was injected (plant presets seen
//             in the ground truth, `marc inject` on the injection topic);
//   shm       no shared-memory file left in /dev/shm that was not there before;
//   network   (with --net) every network fault was switched on and off and did something (frames
//             lost, delayed, cut off at the hub).
#pragma once

#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "marc/launch/netlab.hpp"
#include "marc/launch/supervisor.hpp"

namespace marc::launch {

struct ChaosOptions {
  std::uint64_t seed = 1;
  std::chrono::milliseconds duration{20000};  // kills are spread over [warmup, duration]
  std::chrono::milliseconds warmup{3000};     // from the start of the mission
  int kills = 4;
  std::vector<std::string> only;              // process names to kill (empty: all eligible)
  bool allow_shutdown = false;                // a safe shutdown is a correct end of this mission
  // Network faults (marc chaos --net): the system runs with its hosts as network namespaces on
  // a hub that applies them (NetLab; a one-host system gets one namespace per process). Loss
  // and delay hold over [warmup, duration]; a partition starts at a seeded time in it.
  std::vector<NetFault> net;
  SupervisorOptions supervisor;
};

struct KillRecord {
  std::string process;
  std::string role;
  int pid = -1;
  double at_s = 0;          // since the start
  double recovery_ms = -1;  // kill -> first output of the new instance (-1: never)
  // The monitor only: kill -> the new instance's first fault vector of a window not published
  // before (its first output is the restored vector re-published; -1: never or another role).
  double new_window_ms = -1;
};

struct NetRecord {
  std::string fault;  // as given
  double from_s = -1, to_s = -1;  // when it was on (since the start); -1: never
  // A partition: each process of the host, and how long after the heal the observer had its
  // output again (ms; -1: never).
  std::vector<std::pair<std::string, double>> back;
};

struct InvariantResult {
  std::string name;
  bool ok = true;
  std::string detail;
};

struct ChaosReport {
  std::uint64_t seed = 0;
  std::vector<KillRecord> kills;
  std::vector<InvariantResult> invariants;
  service::Outcome outcome;
  int planned_kills = 0;
  std::vector<NetRecord> net;
  std::optional<NetLab::Counters> hub;  // with network faults
  bool ok() const;
  std::string text() const;  // the printed report
  std::string json() const;
};

// The first moment the nemesis left one side of the rover without torque: every instance of the
// control agents of wheels 1 + 2 (left) or 3 + 4 (right) — a hot standby too — killed and not yet
// back (from its kill to its new instance's first output). Then the planner's safe shutdown
// ("control agents of one side lost", thesis case 3c) is a correct end of the run.
struct SideDown {
  double at_s = 0;    // since the start
  std::string side;   // "left" | "right"
  std::string who;    // the kills that did it, e.g. "control.4 killed at 15.62 s, control.3 killed at 21.01 s"
};
std::optional<SideDown> side_without_torque(const std::vector<KillRecord>& kills, const SystemSpec& spec);

// Runs the system once under the nemesis. Throws bus::ConfigError on bad options.
ChaosReport run_chaos(SystemSpec spec, const ChaosOptions& opt);

}  // namespace marc::launch
