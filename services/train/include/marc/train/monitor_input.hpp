// Plant -> monitor glue: one simulation step (or one sensor frame with the control loop's
// tracking errors) as a brains::MonitorSample, in the channel order of the monitor
// (encoders 1-4 [rad/s], GPS E/N/U [m], INS E/N/U [m] + heading [rad], e_v, e_omega).
//
//  - A module without a sample this step (rate below 100 Hz, dropout fault: valid = false) keeps
//    the previous step's value: to the monitor a missing sensor looks like a constant one, which
//    its liveliness feature flags.
//  - The INS heading is unwrapped against the previous value (theta_prev + wrap(theta -
//    theta_prev)), so crossing +-pi is not a 2 pi step in the window.
//  - e_v = v_ref - v_x_hat, e_omega = omega_ref - omega_hat: the errors of the estimate the
//    control agents track (SPEC §4, unmodelled-fault network); standstill_asked: the reference
//    is v_ref = omega_ref = 0 (brains::kRestSpeedError).
// No allocation, no exceptions (runs in the monitor agent's cyclic path).
#pragma once

#include "marc/brains/monitor.hpp"
#include "marc/plant/sensors.hpp"
#include "marc/plant/simulation.hpp"

namespace marc::train {

[[nodiscard]] brains::MonitorSample monitor_input(const plant::SensorFrame& frame, double e_v, double e_omega,
                                                  bool standstill_asked,
                                                  const brains::MonitorSample& previous) noexcept;

/// From a simulation step: its sensor frame and the tracking errors of the estimate.
[[nodiscard]] brains::MonitorSample monitor_input(const plant::StepOutput& out,
                                                  const brains::MonitorSample& previous) noexcept;

/// Keeps the previous sample for monitor_input and pushes into a monitor.
class MonitorFeed {
 public:
  /// Maps the step and pushes it; returns Monitor::push's result (true: a window was analysed).
  bool push(brains::Monitor& monitor, const plant::StepOutput& out) noexcept;
  [[nodiscard]] const brains::MonitorSample& last() const { return last_; }
  void reset() { last_ = {}; }

 private:
  brains::MonitorSample last_{};
};

}  // namespace marc::train
