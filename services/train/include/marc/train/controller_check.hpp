// The simulated test a controller passes before it drives (issue 23 §2): its 4 agents' networks
// run test episodes of marc train (PlantEnvironment: the nominal rover, sensors, EKF, the
// navigator's kinematic loop to a random goal) with no exploration and no learning, and its mean
// test MSE of v and omega must stay within the stated bounds. The weights bound
// (brains::kMaxControllerWeight) is checked first, by load_controller.
//
// The bounds are a sanity gate, not a quality target: they refuse what cannot drive the rover
// (zero, random, sign-flipped or saturated weights, a wheel driving backwards) and pass every
// controller learned so far, on the nominal rover or online under a fault (docs/attacks.md,
// "The simulated test", the figures). Deterministic: the same controller and options give the
// same figures.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "marc/brains/controller.hpp"
#include "marc/plant/faults.hpp"

namespace marc::train {

struct ControllerCheckOptions {
  int episodes = 3;            ///< test episodes, as marc train's test (random goals 10..50 m)
  int horizon = 3000;          ///< steps per episode (30 s), as marc train's test
  double max_mse_v = 0.15;     ///< (m/s)^2
  double max_mse_omega = 1.0;  ///< (rad/s)^2
  std::uint64_t seed = 1;      ///< of the goals and the sensor noise
  /// The rover's faults in every test episode, start steps counted from each episode's first
  /// step (empty: the nominal rover, the planner's gate). The fault sweep (fault_sweep.hpp)
  /// measures a controller on a faulted rover so; a fault the plant refuses is a failed check
  /// with the plant's reason.
  std::vector<plant::FaultSpec> faults;
};

struct ControllerCheck {
  bool passed = false;
  double mse_v = 0.0;      ///< mean test MSE, (m/s)^2 (0 when the weights were refused)
  double mse_omega = 0.0;  ///< (rad/s)^2
  int steps = 0;           ///< simulated
  std::string message;     ///< why it failed (names the controller, the figure and the bound)
};

/// Runs the simulated test of `c`. Does not throw: a controller refused by load_controller
/// (topology, a weight out of bounds) is a failed check with that message.
[[nodiscard]] ControllerCheck check_controller(const brains::Controller& c, const ControllerCheckOptions& o = {});

}  // namespace marc::train
