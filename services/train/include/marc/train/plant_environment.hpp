// The real plant as a learning environment for the control agents (thesis §6.4.1, SPEC §5):
// plant::Simulation (rover, motors, faults, sensors, encoder filters, 16-state EKF, navigator)
// stepped with the 4 normalised actions of brains::AgentTeam.
//
// What the agents see is what a deployed control agent sees: the EKF estimate (v_x, omega), not
// the truth. Errors e_v = v_ref - v_x_hat, e_omega = omega_ref - omega_hat.
//
// Episodes (reset(spec), the sensor noise of each episode is seeded with spec.seed):
//   learning (spec.test == false): the rover starts at rest at the origin, the navigator holds
//     the fixed references (spec.v_ref, spec.omega_ref) (Simulation::hold_velocity);
//   test (spec.test == true): a random end position (bearing uniform in
//     [-test_bearing_max, test_bearing_max] from the initial heading, distance uniform in
//     [test_distance_min, test_distance_max], drawn from spec.seed) through the kinematic loop
//     (Navigator, §6.4.1); the episode is done when the navigator's goal flag latches.
// Actions pass through the action low-pass filter (§6.4.2.1) in learning episodes when
// `learning_action_filter` is set and in test episodes when `test_action_filter` is set.
// Learning references: reference_feasible(v, w) is true when the steady-state actions that hold
// (v, w) (the nominal model's inverse, plant::FblController with zero error) stay within
// +-max_steady_action, so the trainer never asks for what the motors cannot do.
// Faults (actuator gain loss, motor off, delays, sensor faults) persist across episodes; their
// start steps count from the start of each episode.
#pragma once

#include <cstdint>
#include <numbers>
#include <span>

#include "marc/brains/trainer.hpp"
#include "marc/plant/simulation.hpp"

namespace marc::train {

struct PlantEnvironmentConfig {
  plant::SimulationConfig sim{};                   ///< seed is replaced per episode by EpisodeSpec::seed
  bool learning_action_filter = false;             ///< §6.4.2.1 low-pass filter in learning episodes
  bool test_action_filter = true;                  ///< and in controller-test episodes
  double max_steady_action = 0.9;                  ///< feasible learning references: |u_ss| <= this
  double test_distance_min = 10.0;                 ///< [m]
  double test_distance_max = 50.0;                 ///< [m] (case 1 is 49.5 m)
  double test_bearing_max = std::numbers::pi / 2;  ///< [rad] from the initial heading
};

class PlantEnvironment final : public brains::Environment {
 public:
  /// Throws std::invalid_argument on an invalid configuration (message names the field).
  explicit PlantEnvironment(const PlantEnvironmentConfig& cfg = {});

  brains::EnvObservation reset(const brains::EpisodeSpec& spec) override;
  brains::EnvObservation step(std::span<const double, brains::kNumControlAgents> a) override;
  [[nodiscard]] bool reference_feasible(double v_ref, double omega_ref) const override;

  /// Adds a fault for every following episode (validated, does not throw).
  plant::FaultStatus inject(const plant::FaultSpec& spec) { return sim_.inject(spec); }
  void clear_faults() { sim_.faults().clear(); }

  /// End position of the current test episode [m].
  [[nodiscard]] double goal_x() const { return goal_x_; }
  [[nodiscard]] double goal_y() const { return goal_y_; }
  [[nodiscard]] const PlantEnvironmentConfig& config() const { return cfg_; }
  [[nodiscard]] plant::Simulation& simulation() { return sim_; }
  [[nodiscard]] const plant::Simulation& simulation() const { return sim_; }

 private:
  [[nodiscard]] brains::EnvObservation observe(const plant::StepOutput& out) const;

  PlantEnvironmentConfig cfg_;
  plant::Simulation sim_;
  plant::FblController steady_;  ///< inverse model for reference_feasible
  bool test_ = false;
  bool filter_ = false;
  double goal_x_ = 0.0, goal_y_ = 0.0;
};

/// The observation a control agent computes from one simulation output (estimate + references).
[[nodiscard]] brains::EnvObservation observe_estimate(const plant::StepOutput& out);

}  // namespace marc::train
