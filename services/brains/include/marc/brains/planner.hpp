// Planner agent A_p (thesis §4.2, §4.5, §6.3.1; SPEC §1): a reactive rule table.
//   Decision decide(const PlannerState&, const PlannerEvent&)  — pure: next state + actions,
//   every action with a reason string. The Planner class only holds the state.
//
// Modes (SPEC §1):
//   1 default      fault vector all 1 (or only latched sensors): keep the strategy.
//   2 fault        any new fault: g3 (control agents save their parameters and stop).
//   3 sensor       sensor module m faulty: R_m <- kExcludedR in M_r and latch the exclusion
//                  (a later all-1 vector does not re-enable it; only an operator reset does),
//                  then g2 (resume with the saved parameters).
//   4 unmodelled   f_unc != 1 (actuator or unmodelled fault): disable the monitor, send the
//                  closest stored controller as the starting point (or none), order learning;
//                  learned -> store in M_s, send it, re-enable the monitor, g2;
//                  unlearnable (learning failed / attempts exhausted / an agent failed) ->
//                  safe shutdown (zero torque, brakes), wait for an operator reset.
// "Closest" controller: the stored one whose fault signature differs from the current fault
// vector in the fewest entries (Hamming distance on the raw fault-vector values, latched
// sensors counted as faulty); ties go to the most recently stored.
#pragma once

#include <array>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "marc/brains/controller.hpp"

namespace marc::brains {

inline constexpr std::size_t kNumSensorModules = 6;  // enc1..4, gps, ins (then f_unc)

// Resource memory M_r = {b_gps, b_ins, b_lenc, b_renc}: the measurement noise R of each sensor
// module (enc1, enc2 -> R_lenc(1,1), R_lenc(2,2); enc3, enc4 -> R_renc(1,1), R_renc(2,2);
// gps -> R_gps; ins -> R_ins) and the exclusion latches.
struct ResourceMemory {
  static constexpr double kExcludedR = 1.0e8;  // "very large": the estimator ignores the sensor
  std::array<double, kNumSensorModules> r_nominal{2.0, 2.0, 2.0, 2.0, 0.1, 0.01};  // Table 6.4
  std::array<double, kNumSensorModules> r{2.0, 2.0, 2.0, 2.0, 0.1, 0.01};
  std::array<bool, kNumSensorModules> excluded{};
  friend bool operator==(const ResourceMemory&, const ResourceMemory&) = default;
};

struct ControllerSummary {
  std::string id;
  FaultSignature fault_signature = kNoFaults;
  friend bool operator==(const ControllerSummary&, const ControllerSummary&) = default;
};

enum class PlannerMode : std::uint8_t {
  kIdle,      // no task running
  kRunning,   // task running with active_controller
  kLearning,  // control agents learning, monitor disabled
  kShutdown,  // safe shutdown, waiting for an operator reset
};

enum class AgentStatus : std::uint8_t { kIdle, kRunning, kLearning, kLearned, kFailed, kStopped };

struct PlannerState {
  PlannerMode mode = PlannerMode::kIdle;
  ResourceMemory resources;
  std::vector<ControllerSummary> solutions;   // M_s index, oldest first
  std::string active_controller;              // "" = none
  FaultSignature current_faults = kNoFaults;  // what learning was ordered for
  int learning_attempts = 0;                  // for the current fault
  int max_learning_attempts = 1;
  // Relearn guard: a learned controller that the unmodelled network rejects within
  // kRelearnWindows windows of being put in did not solve the fault. After max_relearns such
  // controllers in a row the fault is unlearnable: safe shutdown (instead of a relearn loop,
  // seen once in a chaos soak: each resumed controller raised f_unc again).
  int relearns = 0;  // learned controllers in a row rejected soon after
  int max_relearns = 2;
  int windows_on_learned = -1;  // windows since the latest learned controller went in (-1: none)
  std::array<AgentStatus, kNumControlAgents> agents{};
  // Failure detector (liveliness of the agents' status writers): which control agents are
  // lost now, and whether fault detection (the monitor) is there.
  std::array<bool, kNumControlAgents> lost{};
  bool fdd_available = true;
  // Steps disturbed by the latest agent outage (lost .. back + settle): alarms of windows that
  // overlap them are explained by the outage, not acted on (0, 0: none).
  std::uint64_t outage_from = 0, outage_to = 0;
  friend bool operator==(const PlannerState&, const PlannerState&) = default;
};

// ---- events -----------------------------------------------------------------------------------
struct StartTask {};       // operator: run the task
struct FaultVectorEvent {  // monitor output
  FaultSignature f = kNoFaults;
  std::uint64_t window_index = 0;
  std::uint64_t end_step = 0;  // last step of the window (0: unknown)
};
struct LearningResult {  // from the control agents (g1 + controller)
  bool success = false;
  std::optional<Controller> controller;
  std::string detail;
};
struct AgentStatusEvent {  // g1 learning_status of one agent
  int agent = 0;
  AgentStatus status = AgentStatus::kIdle;
};
struct OperatorReset {};  // operator: clear latches, leave shutdown
struct LearnRequest {     // operator: learn a controller for the current state now
  std::string why;
};
// The liveliness of an agent changed (its status writer's lease expired, or it is back).
// kControl: agent = wheel index 0..3. A lost control agent is its motor gone (the plant's
// watchdog zeroes a wheel whose commands stop): one motor is tolerated (thesis case 3a), no
// motor on one side is not (case 3c) -> safe shutdown. A lost monitor: the system runs on
// without fault detection until it is back.
struct LivenessEvent {
  enum class Who : std::uint8_t { kControl, kMonitor, kOther };  // kOther: estimator, navigator
  Who who = Who::kControl;
  int agent = 0;
  bool alive = false;
  std::uint64_t step = 0;  // when it was noticed
  std::string name;        // for the reasons
};
// An outage disturbs the steps from kOutageBefore before it was noticed (the liveliness lease)
// to kOutageSettle after the agent is back (its outputs settle; the monitor's windows are 64).
inline constexpr std::uint64_t kOutageBefore = 32;
inline constexpr std::uint64_t kOutageSettle = 128;
// A learned controller whose first kRelearnWindows windows (5.1 s) raise f_unc again did not
// solve the fault it was learned for (PlannerState::relearns).
inline constexpr int kRelearnWindows = 8;
// The planner's mode as it is kept across a restart (MemoryStore, beside M_r: DESIGN.md's state
// table, "mode"). Written before the decision that changes it is acted on, so a planner killed
// at any moment comes back in the mode it had decided on: running with its controller (a learned
// one too, not the default), learning with the order in force, or shut down.
struct ModeRecord {
  PlannerMode mode = PlannerMode::kIdle;
  FaultSignature faults = kNoFaults;  // PlannerState::current_faults
  std::string active_controller;      // "" = none
  int learning_attempts = 0;
  int relearns = 0;
  int windows_on_learned = -1;
  // The learning order in force (mode learning). order_seq 0: decided, not yet sent.
  std::uint64_t order_seq = 0;
  std::uint64_t order_step = 0;  // the step it was sent at: learned parts stamped before are older sessions'
  double order_budget = 0.0;     // s of sim time
  std::string launch;            // the launch it was written in (MARC_LAUNCH_ID; "": none)
  friend bool operator==(const ModeRecord&, const ModeRecord&) = default;
};
// The record of state `s`, in `order`'s launch. The order fields are `order`'s while `s` is
// learning and `order` was too, else zero.
ModeRecord mode_record(const PlannerState& s, const ModeRecord& order = {});
// A restarted planner's stored mode (instead of StartTask): taken in mode idle only.
//   running   -> its controller again (if still in M_s; else as StartTask), monitor on, g2;
//   learning  -> monitor off, the starting point and the learning order again: the caller sends
//                it with the stored sequence number, a duplicate for every agent that has it;
//   shutdown  -> the shutdown again (a restarted control agent is told too), await the operator;
//   idle      -> (an operator reset before the restart) stays idle until an operator start.
struct Resume {
  ModeRecord record;
};
using PlannerEvent = std::variant<StartTask, FaultVectorEvent, LearningResult, AgentStatusEvent, OperatorReset,
                                  LearnRequest, LivenessEvent, Resume>;

// ---- actions ----------------------------------------------------------------------------------
enum class ActionKind : std::uint8_t {
  kSendController,  // controller_id to the control agents ("" = start from scratch)
  kTaskEnable,      // g2: (re)start / resume the task
  kTaskDisable,     // g3: save parameters and stop the task
  kSetSensorR,      // module, value: estimator measurement noise R of a sensor module
  kEnableMonitor,
  kDisableMonitor,
  kStartLearning,    // controller_id = starting point ("" = none)
  kStoreController,  // controller_id: put the learned controller into M_s
  kSafeShutdown,     // zero torque, brakes
  kAwaitOperator,
};

struct Action {
  ActionKind kind = ActionKind::kAwaitOperator;
  std::string reason;
  std::string controller_id;
  int module = -1;
  double value = 0.0;
};

struct Decision {
  PlannerState next;
  std::vector<Action> actions;
  std::string reason;  // one line for the log: which rule fired
};

[[nodiscard]] Decision decide(const PlannerState& state, const PlannerEvent& event);

// Closest stored controller to the fault vector f (see the file comment); nullopt when M_s is
// empty.
std::optional<ControllerSummary> closest_controller(const std::vector<ControllerSummary>& ms, const FaultSignature& f);

const char* to_string(ActionKind k);
const char* to_string(PlannerMode m);

class Planner {
 public:
  explicit Planner(PlannerState initial = {}) : state_(std::move(initial)) {}
  // Applies the rule table; returns the actions to execute.
  std::vector<Action> handle(const PlannerEvent& e) {
    Decision d = decide(state_, e);
    state_ = std::move(d.next);
    last_reason_ = std::move(d.reason);
    return std::move(d.actions);
  }
  const PlannerState& state() const { return state_; }
  const std::string& last_reason() const { return last_reason_; }

 private:
  PlannerState state_;
  std::string last_reason_;
};

// The loss of a control agent whose partner on the same side is already lost is the rule that
// shuts the rover down (case 3c). A planner that was itself starved of the CPU for longer than
// the status lease sees every lease expire at once and every agent come back a moment later
// (seen in a chaos run on an overloaded machine: eight losses within 130 ms, all back within
// 460 ms, one side "gone" for 120 ms, a needless safe shutdown). So such a loss is held before
// the rules see it: it is dropped when the agent is back within the hold (the motor was zeroed
// by the plant's watchdog meanwhile, as for one lost agent), and given to the rules when the
// hold is over. The hold is `hold`, or longer after the planner knows it did not run
// (stretch()): its DDS then still has a backlog to catch up on. Any other liveliness event goes
// to the rules at once.
class LossHold {
 public:
  using Time = std::chrono::steady_clock::time_point;
  struct Held {
    LivenessEvent loss;
    Time since;           // noticed
    Time due;             // given to the rules then, unless the agent is back
    bool driven = false;  // held again at least once because its side was still driven
  };
  // Which wheels still get commands at the plant, wheel index 0..3 (the caller's evidence: a
  // hot standby drives a dead primary's wheel, and a live agent whose status lease lapsed under
  // loss still drives its own).
  using Driven = std::array<bool, kNumControlAgents>;
  explicit LossHold(std::chrono::milliseconds hold) : hold_(hold) {}
  // True when `e` (a loss, noticed at `now`) is held; then the rules must not see it yet.
  bool hold(const PlannerState& state, const LivenessEvent& e, Time now);
  // Losses held now and those noticed before `until` are due no earlier than `until`.
  void stretch(Time until);
  // Control agent `agent` is back: the held loss this ends (the rules never saw it), if any.
  std::optional<Held> cancel(int agent);
  // The losses due at `now`, oldest first: the rules see them now. A due loss whose side still
  // has a driven wheel (its own, or its partner's) is no side without torque: it is held again
  // for another `hold` instead, and handed out once, the first time, in `held_again`.
  std::vector<Held> due(Time now, const Driven& driven = {}, std::vector<Held>* held_again = nullptr);
  // When the next held loss falls due.
  std::optional<Time> next_due() const;

 private:
  std::chrono::milliseconds hold_;
  Time stretched_{};
  std::array<std::optional<Held>, kNumControlAgents> held_{};
};

}  // namespace marc::brains
