#pragma once
// The two halves of one control step, split so each can run in its own process (the `plant`
// and `estimator` services) and be composed in-process (Simulation):
//
//   World      truth side: commands checked at the edge -> actuator faults (delay, stuck, gain)
//              -> rover + motors (RK4) -> sensors (with sensor faults).
//   Estimator  what the rover knows: per-side encoder filters + the 16-state EKF, with R per
//              sensor module settable while running (the planner's reconfiguration).
//
// Both are deterministic, never throw from step(), and do not allocate after construction.

#include <array>
#include <cstdint>
#include <optional>

#include "marc/plant/ekf.hpp"
#include "marc/plant/encoder_filter.hpp"
#include "marc/plant/faults.hpp"
#include "marc/plant/rover.hpp"
#include "marc/plant/sensors.hpp"

namespace marc::plant {

/// R value the planner uses to exclude a sensor module ("very large", §6.4.2.2).
inline constexpr double kExcludedR = 1e12;

struct WorldConfig {
  RoverParams rover{};
  MotorParams motor{};
  int rk4_substeps = 2;  ///< h = T_s / 2 = 5 ms
  SensorConfig sensors{};
  RoverVector initial_state = RoverVector::Zero();
  std::uint64_t seed = 1;  ///< scenario seed (overrides sensors.seed)
};

struct WorldOutput {
  std::int64_t step = 0;  ///< completed steps
  double time = 0.0;      ///< [s]
  RoverVector truth = RoverVector::Zero();
  Motor4 commanded{};  ///< the sanitized commands of the last step (what the EKF predicts with)
  Motor4 applied{};    ///< what the motors applied after faults
  Motor4 torques{};    ///< motor torques at the start of the step [N m]
  SensorFrame sensors{};
};

class World {
 public:
  /// Throws std::invalid_argument on invalid configuration (message names the parameter).
  explicit World(const WorldConfig& cfg);
  /// Back to the initial state; a new seed when given. Faults are kept.
  void reset();
  void reset(std::uint64_t seed);

  /// One step: NaN/inf commands become 0 and finite ones outside [-1, 1] are clamped (both
  /// counted); faults active at this step apply; the rover advances T_s; sensors sample.
  const WorldOutput& step(const Motor4& u) noexcept;

  FaultSchedule& faults() { return faults_; }
  [[nodiscard]] const FaultSchedule& faults() const { return faults_; }
  /// Run-time injection: faults that already ended are dropped first (FaultSchedule::try_add
  /// at the next step to run).
  FaultStatus inject(const FaultSpec& spec) { return faults_.try_add(spec, out_.step); }
  [[nodiscard]] const ActiveFaults& active_faults() const { return active_; }

  [[nodiscard]] const WorldOutput& output() const { return out_; }
  [[nodiscard]] const Rover& rover() const { return rover_; }
  [[nodiscard]] const SensorSuite& sensors() const { return sensors_; }
  [[nodiscard]] const WorldConfig& config() const { return cfg_; }
  [[nodiscard]] std::int64_t invalid_action_count() const { return invalid_actions_; }
  [[nodiscard]] std::int64_t clamped_action_count() const { return clamped_actions_; }

 private:
  WorldConfig cfg_;
  Rover rover_;
  SensorSuite sensors_;
  FaultSchedule faults_;
  ActuatorChain actuators_;
  ActiveFaults active_{};
  WorldOutput out_{};
  std::int64_t invalid_actions_ = 0;
  std::int64_t clamped_actions_ = 0;
};

struct EstimatorConfig {
  RoverParams rover{};
  MotorParams motor{};
  SensorConfig sensors{};  ///< GPS/INS error models (the EKF's error states)
  EncoderFilterConfig encoder_filter{};
  EkfConfig ekf{};  ///< ekf.rover / motor / gps / ins are overwritten from the fields above
  RoverVector initial_state = RoverVector::Zero();
};

struct EstimatorOutput {
  std::int64_t step = 0;
  RoverVector estimate = RoverVector::Zero();  ///< EKF rover block
  double v_left = 0.0, v_right = 0.0;          ///< encoder-filter side speeds [m/s]
};

class Estimator {
 public:
  explicit Estimator(const EstimatorConfig& cfg);
  void reset();
  /// Restart from a pose and speeds (an estimator that joins a running system initialises from
  /// the first GPS/INS fix and the encoders); R values go back to the configured ones.
  void reset(const RoverVector& x0);
  /// x0 from one sensor frame: INS position and heading (GPS position if there is no INS fix),
  /// v_x and omega from the encoders (wheel radius, half track); nullopt without a position fix.
  [[nodiscard]] std::optional<RoverVector> pose_from(const SensorFrame& frame) const;
  /// One step: the frame sampled after the rover moved with the sanitized commands u.
  const EstimatorOutput& step(const SensorFrame& frame, const Motor4& u) noexcept;

  /// Measurement variance of a module: encoders [(rad/s)^2] in their side filter, GPS [m^2]
  /// (all 3 components), INS [m^2] positions and heading [rad^2]. r must be > 0.
  FaultStatus set_sensor_r(SensorModule m, double r);
  [[nodiscard]] double sensor_r(SensorModule m) const;
  FaultStatus exclude_sensor(SensorModule m) { return set_sensor_r(m, kExcludedR); }
  /// Restores the configured (Table 6.4) value.
  FaultStatus include_sensor(SensorModule m);
  /// The configured (Table 6.4) R of a module.
  [[nodiscard]] double default_r(SensorModule m) const;

  [[nodiscard]] const EstimatorOutput& output() const { return out_; }
  [[nodiscard]] const IntegratedEkf& ekf() const { return ekf_; }
  [[nodiscard]] const EncoderFusion& encoder_fusion() const { return enc_; }
  [[nodiscard]] const EstimatorConfig& config() const { return cfg_; }

 private:
  EstimatorConfig cfg_;
  EncoderFusion enc_;
  IntegratedEkf ekf_;
  EstimatorOutput out_{};
};

/// The EKF input of one step: the frame's GPS / INS samples and the encoder filters' side speeds
/// and variances (valid when any encoder produced a sample this step).
[[nodiscard]] EkfMeasurement ekf_measurement(const SensorFrame& frame, const EncoderFusion& enc,
                                             double wheel_radius);

}  // namespace marc::plant
