// marc chaos SYSTEM.yaml: a seeded nemesis during a mission, and a checker over what happened,
// in three steps:
//   plan   make_plan: pure, from the system and the options (the seed) to the schedule: which
//          process is killed when, when each network fault is switched on and off;
//   run    run_plan: starts the supervised system, kills on schedule (SIGKILL by PID, from the
//          supervisor's thread), applies the network faults, and records what happened;
//   check  one function per invariant over the plan and the run record, each a Verdict.
// run_chaos is the three in a row; the report is the plan, the run and the verdicts.
//
// The plan's kills cycle through a seeded shuffle of the eligible processes (respawn
// on-failure, not the plant: the simulated world is not an agent) so that every one gets a
// kill before any gets a second. During the run an observer participant on the system's domain
// watches each process's output (control k: its wheel commands; estimator: the estimate;
// navigator: the reference; monitor: the fault vector; others: their status) and the statuses.
//
// Checked (each an invariant; the run fails when one does not hold):
//   mission   goal reached (or, with allow_shutdown — a case with an unlearnable fault —, a safe
//             shutdown the planner ordered; or the planner's "one side lost" shutdown when the
//             kills really left a side without torque);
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
//             lost, delayed, cut off at the hub), and after a partition every process of the cut-off
//             host was heard again.
#pragma once

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <map>
#include <optional>
#include <set>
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
  std::vector<std::string> only;  // process names to kill (empty: all eligible)
  bool allow_shutdown = false;    // a safe shutdown is a correct end of this mission
  // Network faults (marc chaos --net): the system runs with its hosts as network namespaces on
  // a hub that applies them (NetLab; a one-host system gets one namespace per process). Loss
  // and delay hold over [warmup, duration]; a partition starts at a seeded time in it.
  std::vector<NetFault> net;
  SupervisorOptions supervisor;
};

// ---- plan ----------------------------------------------------------------------------------

struct PlannedKill {
  std::chrono::nanoseconds at{0};  // since the start of the mission
  std::string process;
  std::string role;
  double at_s() const { return std::chrono::duration<double>(at).count(); }
};

struct PlannedNetEvent {
  std::chrono::nanoseconds at{0};  // since the start
  std::size_t fault = 0;           // index into ChaosPlan::faults
  bool on = true;                  // switched on (else off)
  double at_s() const { return std::chrono::duration<double>(at).count(); }
};

// What the nemesis will do, and what counts as a correct end. Same system, options and seed:
// the same plan.
struct ChaosPlan {
  std::uint64_t seed = 0;
  std::string system;  // where the system came from (its file)
  std::chrono::milliseconds warmup{0}, duration{0};
  bool allow_shutdown = false;
  std::vector<std::string> eligible;  // the processes it may kill, in the file's order
  std::vector<PlannedKill> kills;     // in time order
  std::vector<NetFault> faults;       // as given (--net)
  std::vector<PlannedNetEvent> net;   // on and off of each fault, in time order
  std::string text() const;           // the schedule, one line per event
  std::string to_json() const;
};

// The plan for opt.seed: kill i at warmup + (duration - warmup) * (i + u) / kills with u drawn in
// [0.25, 0.75], targets cycling through seeded shuffles of the eligible processes (respawn
// on-failure, not the plant, on opt.supervisor.host or on every host with --net, only those of
// opt.only if given); loss and delay on from the warm-up to the end, a partition from a seeded
// time in that span for its length (drawn after the kills: a seed's kills are the same with or
// without --net). Pure: nothing is started. Throws bus::ConfigError on options that cannot run
// (kills < 0, a duration not past the warm-up, an --only name that is no eligible process,
// nothing to kill, a partition of an unknown host or not shorter than the span).
ChaosPlan make_plan(const SystemSpec& spec, const ChaosOptions& opt);

// ---- run ---------------------------------------------------------------------------------------

struct KillRecord {
  std::string process;
  std::string role;
  int pid = -1;
  double at_s = 0;          // since the start
  double recovery_ms = -1;  // kill -> first output of the new instance (-1: never)
  // The monitor only: kill -> the new instance's first fault vector of a window not published
  // before (its first output is the restored vector re-published; -1: never or another role).
  double new_window_ms = -1;
  // The monitor: how much later than its last step the first new window's fault vector came
  // (a window whose end passed during the outage comes when the restarted monitor has it), and
  // the windows between the last one before the kill and that one that never came.
  double new_window_late_ms = -1;
  int windows_lost = -1;
};

struct NetRecord {
  std::string fault;              // as given
  double from_s = -1, to_s = -1;  // when it was on (since the start); -1: never
  // A partition: each process of the host, and how long after the heal the observer had its
  // output again (ms; -1: never).
  std::vector<std::pair<std::string, double>> back;
};

// The first moment the nemesis left one side of the rover without torque: every instance of the
// control agents of wheels 1 + 2 (left) or 3 + 4 (right) — a hot standby too — killed and not yet
// back (from its kill to its new instance's first output). Then the planner's safe shutdown
// ("control agents of one side lost", thesis case 3c) is a correct end of the run.
struct SideDown {
  double at_s = 0;   // since the start
  std::string side;  // "left" | "right"
  std::string who;   // the kills that did it, e.g. "control.4 killed at 15.62 s, control.3 killed at 21.01 s"
};
std::optional<SideDown> side_without_torque(const std::vector<KillRecord>& kills, const SystemSpec& spec);

// An agent the run expects alive at the mission's end (every process of this host, or of every
// host with --net, but the plant) and its latest status as the observer saw it.
struct AgentAtEnd {
  std::string process;
  std::string role;
  bool seen = false;        // a status was received at all
  double status_age_s = 0;  // its latest status -> the end of the run
  agents::AgentMode mode = agents::AgentMode::MODE_STARTING;
  std::uint32_t active_controller = 0;
};

// The planner's memory (its --memory file), read after the run.
struct MemoryAtEnd {
  std::string path;
  std::string error;                // opening or reading it failed (then nothing below is known)
  bool integrity_ok = true;         // PRAGMA integrity_check
  std::vector<std::string> stored;  // controller ids in M_s as listed (one stored twice: twice)
  std::vector<bool> excluded;       // M_r's sensor exclusions: enc1..enc4, gps, ins
};

// What happened in one run of a plan: everything the invariants judge.
struct ChaosRun {
  std::vector<KillRecord> kills;        // done, in order (a kill waits while its target is in backoff)
  std::map<std::string, int> restarts;  // per process: the supervisor's count at the mission's end
  service::Outcome outcome;
  std::optional<SideDown> side_down;  // side_without_torque(kills, spec)
  std::vector<AgentAtEnd> agents;
  std::optional<MemoryAtEnd> memory;              // none: no planner started with --memory
  std::set<std::uint32_t> published_controllers;  // ids seen on the controller memory topic
  std::uint32_t injected_kinds = 0;               // bit (1 << mission::FaultKind): plant presets + marc inject
  std::set<std::string> shm_before, shm_after;    // DDS files in /dev/shm
  std::vector<NetRecord> net;                     // one per ChaosPlan::faults
  std::optional<NetLab::Counters> hub;            // with network faults
};

// Runs the system once under the plan (make_plan's of the same spec and options): starts it
// supervised, kills on schedule, switches the network faults, waits for the mission's end and
// stops everything. Throws bus::ConfigError on bad options, std::runtime_error when the network
// lab cannot be set up.
ChaosRun run_plan(SystemSpec spec, const ChaosOptions& opt, const ChaosPlan& plan);

// ---- check -------------------------------------------------------------------------------------

struct Verdict {
  std::string name;
  bool ok = true;
  std::string detail;
};

Verdict check_mission(const ChaosPlan& plan, const ChaosRun& run);
Verdict check_recovered(const ChaosRun& run);
Verdict check_agents(const ChaosRun& run);
std::optional<Verdict> check_memory(const ChaosRun& run);      // none without a planner memory
std::optional<Verdict> check_exclusions(const ChaosRun& run);  // none without a memory read
Verdict check_shm(const ChaosRun& run);
std::optional<Verdict> check_network(const ChaosPlan& plan, const ChaosRun& run);  // none without --net
// Every check that applies, in the order above.
std::vector<Verdict> check(const ChaosPlan& plan, const ChaosRun& run);

struct ChaosReport {
  ChaosPlan plan;
  ChaosRun run;
  std::vector<Verdict> verdicts;
  bool ok() const;
  std::string text() const;     // the printed report
  std::string to_json() const;  // the plan, the run and the verdicts ("invariants")
};

// make_plan, run_plan, check. Throws bus::ConfigError on bad options.
ChaosReport run_chaos(SystemSpec spec, const ChaosOptions& opt);

}  // namespace marc::launch
