#pragma once
// Fault injection (SPEC §6): sensor and actuator faults scheduled by control step or by sim time
// (first_step_at), injectable at run time, plus presets for the thesis cases.
//
// Sensor faults (target enc1..enc4, gps, ins):
//   kSensorOff      the module reads 0 (every component)
//   kSensorStuck    the module holds the last value it produced before the fault
//   kSensorBias     adds `magnitude` to every component (units of the sample: rad/s, m, rad)
//   kSensorNoise    adds white noise of standard deviation `magnitude` (noise burst)
//   kSensorDropout  no sample is produced (valid = false)
// Actuator faults (target motor1..motor4, or all_motors):
//   kMotorOff       no torque (open circuit, gain 0)
//   kMotorStuck     the motor keeps the last command it received before the fault
//   kMotorLoss      loss of effectiveness: torque scaled by `magnitude` in [0, 1]; named
//                   "motor_gain" (to_string), as on the wire and in `marc inject`
//   kActuatorDelay  commands delayed by `delay_steps` * T_s (0 .. kMaxDelaySteps)
// A fault is active for start_step <= k < start_step + duration_steps (duration 0 = permanent).

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "marc/base/status.hpp"
#include "marc/plant/params.hpp"

namespace marc::plant {

/// Sensor modules (the monitor's six networks); index order = fault-vector order.
enum class SensorModule : std::uint8_t { kEnc1 = 0, kEnc2, kEnc3, kEnc4, kGps, kIns };
inline constexpr int kSensorModules = 6;
[[nodiscard]] std::string_view to_string(SensorModule m);

enum class FaultKind : std::uint8_t {
  kSensorOff,
  kSensorStuck,
  kSensorBias,
  kSensorNoise,
  kSensorDropout,
  kMotorOff,
  kMotorStuck,
  kMotorLoss,
  kActuatorDelay,
};
/// The names `marc inject` takes (the IDL FaultKind's short names): sensor_off .. actuator_delay.
[[nodiscard]] std::string_view to_string(FaultKind k);
[[nodiscard]] bool is_sensor_fault(FaultKind k);

/// Fault targets: sensor modules 0..5 (same order as SensorModule), motors 1..4 (thesis wheel
/// numbering 1 = RL, 2 = FL, 3 = FR, 4 = RR), or all motors.
enum class FaultTarget : std::uint8_t {
  kEnc1 = 0,
  kEnc2,
  kEnc3,
  kEnc4,
  kGps,
  kIns,
  kMotor1,
  kMotor2,
  kMotor3,
  kMotor4,
  kAllMotors,
};
[[nodiscard]] std::string_view to_string(FaultTarget t);
[[nodiscard]] bool is_sensor_target(FaultTarget t);

inline constexpr int kMaxDelaySteps = 63;
inline constexpr int kMaxFaults = 32;

struct FaultSpec {
  FaultKind kind = FaultKind::kSensorOff;
  FaultTarget target = FaultTarget::kEnc1;
  double magnitude = 0.0;           ///< bias [sample units], noise std, or LoE gain in [0, 1]
  std::int64_t start_step = 0;      ///< first control step (0-based) the fault is active
  std::int64_t duration_steps = 0;  ///< 0 = permanent
  int delay_steps = 0;              ///< for kActuatorDelay: k in T_d = k T_s

  [[nodiscard]] bool active_at(std::int64_t step) const {
    return step >= start_step && (duration_steps == 0 || step < start_step + duration_steps);
  }
  /// True when the fault ended before `step` and can never be active again.
  [[nodiscard]] bool finished_by(std::int64_t step) const {
    return duration_steps != 0 && start_step + duration_steps <= step;
  }
};

/// Latest start time first_step_at() accepts [s of sim time] (1e8 steps).
inline constexpr double kMaxStartTime = 1.0e6;

/// Scheduling by time: the first control step whose sim time (step * T_s, as the stamps compute
/// it) is >= t [s]; a fault with this start_step starts at time t. -1 when t is not finite or
/// outside [0, kMaxStartTime].
[[nodiscard]] std::int64_t first_step_at(double t);

/// Result of a run-time fault operation: the project's one Status (marc/base/status.hpp).
using FaultStatus = marc::Status;

/// Validates kind/target compatibility and ranges; message names kind, target and the range.
[[nodiscard]] FaultStatus validate(const FaultSpec& spec);

/// Per-step snapshot of what is active on each sensor module.
struct SensorFaultState {
  bool off = false;
  bool stuck = false;
  bool dropout = false;
  double bias = 0.0;
  double noise_std = 0.0;
};

/// Per-step snapshot for one motor.
struct MotorFaultState {
  bool stuck = false;
  double gain = 1.0;
  int delay_steps = 0;
};

struct ActiveFaults {
  std::array<SensorFaultState, kSensorModules> sensor{};
  std::array<MotorFaultState, kWheels> motor{};
  [[nodiscard]] bool any() const;
};

/// Fixed-capacity schedule (no allocation after construction; active() never allocates).
class FaultSchedule {
 public:
  /// Adds a fault; throws std::invalid_argument with the validate() message (configuration
  /// tier) or when full (kMaxFaults pending or active faults).
  void add(const FaultSpec& spec);
  /// Run-time injection at step `now` (the next step to run): the faults that ended before
  /// `now` are dropped first (drop_finished), so the capacity of kMaxFaults counts pending and
  /// active faults only; then the same checks as add(), reported as a status.
  FaultStatus try_add(const FaultSpec& spec, std::int64_t now = 0);
  /// Removes the faults that can no longer be active at `now` or later; returns how many.
  /// (A World/Simulation reset() replays the faults still in the schedule only.)
  int drop_finished(std::int64_t now);
  void clear() { count_ = 0; }
  /// Removes every fault on `target` (kAllMotors: every actuator fault); returns how many.
  int clear_target(FaultTarget target);
  [[nodiscard]] int size() const { return count_; }
  [[nodiscard]] const FaultSpec& at(int i) const { return specs_[static_cast<std::size_t>(i)]; }

  /// Combined state at `step`: off/stuck/dropout OR-ed, biases summed, noise std combined in
  /// quadrature, LoE gains multiplied (off = gain 0), delay = max of active delays.
  [[nodiscard]] ActiveFaults active(std::int64_t step) const;

 private:
  std::array<FaultSpec, kMaxFaults> specs_{};
  int count_ = 0;
};

/// Thesis cases (SPEC §6).
enum class ThesisCase : std::uint8_t {
  kCase1,       ///< no fault
  kCase2,       ///< encoder 1 off at step 500
  kCase3a,      ///< one motor (front-left, motor 2) off
  kCase3bFlFr,  ///< front-left + front-right off
  kCase3bFlRr,  ///< front-left + rear-right off
  kCase3c,      ///< front-right + rear-right off (no torque on the right side)
  kCase4,       ///< actuator delay delay_steps * T_s on all motors
};
/// Accepts "1", "2", "3a", "3b-flfr", "3b-flrr", "3c", "4" (also with a "case" prefix).
/// Throws std::invalid_argument listing the accepted names.
[[nodiscard]] ThesisCase parse_thesis_case(std::string_view name);
[[nodiscard]] std::string_view to_string(ThesisCase c);

/// Fault list of a thesis case. Case 2 uses step 500 (thesis); the actuator cases start at
/// `start_step` (the thesis's T_tr2 is not given; 500 by default) and are permanent. By time:
/// start_step = first_step_at(t).
[[nodiscard]] std::vector<FaultSpec> thesis_case_faults(ThesisCase c, int delay_steps = 3,
                                                        std::int64_t start_step = 500);

/// Named actuator faults beyond the thesis's cases (issue 19: faults under which the default
/// controller degrades but the rover can still be controlled; docs/agents.md, "Faults that need
/// a new controller"). Wheel numbering of the thesis: 1 = RL, 2 = FL, 3 = FR, 4 = RR.
struct NamedFault {
  std::string name;  ///< e.g. "left-gain-40": a `--case` of the plant and of `marc scenario`
  std::string what;  ///< one line for a table
  std::vector<FaultSpec> faults;
};
/// "nominal" (no fault) first, then fl-gain-40, left-gain-60/40/20, all-gain-50, fl-off, fl-stuck,
/// front-off, delay-40, delay-63; each from `start_step`, permanent.
[[nodiscard]] std::vector<NamedFault> named_faults(std::int64_t start_step = 500);
/// The named fault `name`; throws std::invalid_argument naming the known ones.
[[nodiscard]] NamedFault named_fault(std::string_view name, std::int64_t start_step = 500);
/// Whether `name` is one (without throwing).
[[nodiscard]] bool is_named_fault(std::string_view name);

/// Actuator fault chain: delay ring buffer -> stuck hold -> gain. Fixed storage, no allocation.
class ActuatorChain {
 public:
  void reset();
  /// Pushes the commanded u and returns the command each motor actually applies, with the gain
  /// to apply to its torque in `gain`.
  Motor4 apply(const Motor4& u, const ActiveFaults& faults, Motor4& gain);

 private:
  std::array<Motor4, kMaxDelaySteps + 1> ring_{};
  int head_ = 0;
  Motor4 held_{};
};

}  // namespace marc::plant
