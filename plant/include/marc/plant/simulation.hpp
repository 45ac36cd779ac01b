#pragma once
// In-process lockstep simulation: rover + motors + faults + sensors + encoder filters + EKF +
// navigator, with the action filter and the Fbl baseline available for closed-loop runs.
//
// One control step, step(u):
//   1. u is checked at the edge: a NaN/inf component is replaced by 0 and counted
//      (invalid_action_count), finite values outside [-1, 1] are clamped and counted
//      (clamped_action_count). Never throws.
//   2. active faults for step k are evaluated; the actuator chain applies delay / stuck / gain.
//   3. the rover advances T_s (RK4); k -> k+1.
//   4. sensors sample the new truth (with sensor faults); encoder filters, EKF predict (with the
//      commanded, sanitized u) and update; the navigator computes the references from the
//      estimate.
// step() and fbl_action()/filter_action() neither allocate nor throw (tested).
// Deterministic: the same config (incl. seed) and the same inputs give bit-identical results.

#include <array>
#include <cstdint>

#include "marc/plant/action_filter.hpp"
#include "marc/plant/ekf.hpp"
#include "marc/plant/encoder_filter.hpp"
#include "marc/plant/faults.hpp"
#include "marc/plant/fbl.hpp"
#include "marc/plant/navigator.hpp"
#include "marc/plant/rover.hpp"
#include "marc/plant/sensors.hpp"
#include "marc/plant/world.hpp"

namespace marc::plant {

struct SimulationConfig {
  RoverParams rover{};
  MotorParams motor{};
  int rk4_substeps = 2;  ///< h = T_s / 2 = 5 ms
  SensorConfig sensors{};
  EncoderFilterConfig encoder_filter{};
  EkfConfig ekf{};  ///< ekf.rover / ekf.motor are overwritten with rover / motor (matched model)
  NavigatorConfig navigator{};
  FblConfig fbl{};
  RoverVector initial_state = RoverVector::Zero();
  double goal_x = 35.0;    ///< [m] (case 1)
  double goal_y = 35.0;    ///< [m]
  std::uint64_t seed = 1;  ///< scenario seed (overrides sensors.seed)
};

struct StepOutput {
  std::int64_t step = 0;  ///< number of completed steps
  double time = 0.0;      ///< [s]
  RoverVector truth = RoverVector::Zero();
  RoverVector estimate = RoverVector::Zero();  ///< EKF rover block
  double v_left = 0.0, v_right = 0.0;          ///< encoder-filter side speeds [m/s]
  Motor4 applied{};  ///< commands the motors actually applied (after faults)
  Motor4 torques{};  ///< motor torques at the start of the step [N m]
  SensorFrame sensors{};
  NavigatorOutput reference{};
};

class Simulation {
 public:
  /// Throws std::invalid_argument on invalid configuration (message names the parameter).
  explicit Simulation(const SimulationConfig& cfg);

  /// Back to the initial state with the same seed (bit-identical replay); faults are kept.
  void reset();
  /// reset() with a new scenario seed: same as constructing with that seed, without allocating
  /// (for many training episodes).
  void reset(std::uint64_t seed);
  /// New goal for the navigator from the current estimate.
  void set_goal(double x, double y);
  /// Fixed velocity references instead of the goal-seeking navigator (learning episodes of
  /// §6.4.1) until the next set_goal() / reset(). Returns false for non-finite values.
  bool hold_velocity(double v_ref, double omega_ref);

  /// One control step with normalized actions u (see header comment). Never throws.
  const StepOutput& step(const Motor4& u) noexcept;

  /// Baseline Fbl command from the current estimate and references (unfiltered).
  [[nodiscard]] Motor4 fbl_action() const noexcept;
  /// Passes actions through the action low-pass filter (stateful, 4 channels).
  [[nodiscard]] Motor4 filter_action(const Motor4& u) noexcept;

  // ---- faults ----
  FaultSchedule& faults() { return world_.faults(); }
  [[nodiscard]] const FaultSchedule& faults() const { return world_.faults(); }
  /// Run-time injection (validated; does not throw).
  FaultStatus inject(const FaultSpec& spec) { return world_.inject(spec); }
  [[nodiscard]] const ActiveFaults& active_faults() const { return world_.active_faults(); }

  // ---- estimator reconfiguration (planner) ----
  /// Sets the measurement variance of a module: encoders [(rad/s)^2] in their side filter,
  /// GPS [m^2] (all 3 components), INS [m^2] positions and heading [rad^2]. r must be > 0;
  /// returns an error status otherwise.
  FaultStatus set_sensor_r(SensorModule m, double r) { return est_.set_sensor_r(m, r); }
  [[nodiscard]] double sensor_r(SensorModule m) const { return est_.sensor_r(m); }
  /// set_sensor_r(m, kExcludedR).
  FaultStatus exclude_sensor(SensorModule m) { return est_.exclude_sensor(m); }
  /// Restores the configured (Table 6.4) value.
  FaultStatus include_sensor(SensorModule m) { return est_.include_sensor(m); }

  // ---- access ----
  [[nodiscard]] const StepOutput& output() const { return out_; }
  [[nodiscard]] const World& world() const { return world_; }
  [[nodiscard]] const Estimator& estimator() const { return est_; }
  [[nodiscard]] const Rover& rover() const { return world_.rover(); }
  [[nodiscard]] const SensorSuite& sensors() const { return world_.sensors(); }
  [[nodiscard]] const IntegratedEkf& ekf() const { return est_.ekf(); }
  [[nodiscard]] const EncoderFusion& encoder_fusion() const { return est_.encoder_fusion(); }
  [[nodiscard]] const Navigator& navigator() const { return nav_; }
  [[nodiscard]] const SimulationConfig& config() const { return cfg_; }
  [[nodiscard]] std::int64_t invalid_action_count() const { return world_.invalid_action_count(); }
  [[nodiscard]] std::int64_t clamped_action_count() const { return world_.clamped_action_count(); }

  /// The World / Estimator halves of a simulation configuration (the plant and estimator
  /// services are built from the same SimulationConfig).
  [[nodiscard]] static WorldConfig world_config(const SimulationConfig& cfg);
  [[nodiscard]] static EstimatorConfig estimator_config(const SimulationConfig& cfg);

 private:
  SimulationConfig cfg_;
  World world_;
  Estimator est_;
  Navigator nav_;
  FblController fbl_;
  ActionFilter action_filter_;
  StepOutput out_{};
};

}  // namespace marc::plant
