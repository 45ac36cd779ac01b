#pragma once
// Baseline "Fbl" (thesis §6.4.3): model-based cascade in the spirit of Kozlowski & Pazderski
// (2004). The kinematic tracking law is the Navigator's (v_ref, w_ref); this class linearizes the
// dynamic level by feedback and maps the result through the motor model:
//   desired accelerations      a_v = k_v (v_ref - v_x),   a_w = k_w (w_ref - w)
//   computed generalized force (inverse of the SPEC §2 dynamics, nominal parameters)
//     F  = (tau_L + tau_R)/r    = m a_v - (-m x_ICR w^2 - F_rx)
//     Mz = c (tau_R - tau_L)/r  = J a_w - (m x_ICR w v_x - (M_r - x_ICR F_ry))
//   tau_L = r (F - Mz/c) / 2,   tau_R = r (F + Mz/c) / 2, split evenly over the two motors of a
//   side, and u_k = (tau_k + b_m omega_k) / tau_max (back-EMF compensation), clamped to [-1, 1].
// With exact model and no saturation the closed loop is e_v' = -k_v e_v, e_w' = -k_w e_w.

#include "marc/plant/rover.hpp"

namespace marc::plant {

struct FblConfig {
  double k_v = 4.0;      ///< [1/s] linear velocity error gain
  double k_omega = 8.0;  ///< [1/s] angular velocity error gain
  /// Friction compensation uses the smoothed Coulomb model; 1 = full, 0 = none.
  double friction_compensation = 1.0;
};

class FblController {
 public:
  FblController(const RoverParams& rover, const MotorParams& motor, const FblConfig& cfg = {});

  /// Normalized motor commands from the estimated (v_x [m/s], w [rad/s]) and the references.
  [[nodiscard]] Motor4 command(double vx, double omega, double v_ref, double omega_ref) const;
  /// Can (v_ref, omega_ref) be held in steady state: the nominal model's inverse (the command at
  /// zero tracking error) stays within +-max_action on every motor.
  [[nodiscard]] bool can_hold(double v_ref, double omega_ref, double max_action) const;

  [[nodiscard]] const FblConfig& config() const { return cfg_; }

 private:
  RoverParams rover_;
  MotorParams motor_;
  FblConfig cfg_;
};

}  // namespace marc::plant
