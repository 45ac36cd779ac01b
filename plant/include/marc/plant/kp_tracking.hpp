#pragma once
// "Fbl as published" (issue 18): the trajectory-tracking cascade of Kozlowski & Pazderski (2004),
// "Modeling and control of a 4-wheel skid-steering mobile robot", IJAMCS 14(4) 477-496 —
// the kinematic oscillator controller of Dixon, Dawson, Zergeroglu & Behal (2001) at the
// kinematic level, backstepping through the SPEC §2 dynamics at the dynamic level, and the static
// motor map of fbl.cpp at the motor level (our motors have no electrical dynamics to backstep
// through). The simpler baseline stays in fbl.hpp. Derivation and tuning: docs/plant.md §8b.
//
// Kinematics. The point P = (X, Y) + x_ICR [cos th, sin th] on the body x axis moves like a
// unicycle (the constraint v_y + x_ICR w = 0 gives P' = v_x [cos th, sin th], th' = w), so the
// reference (Trajectory) is P's: P_d(t), th_d, v_d, w_d and v_d', w_d'.
//
// Transformed error (Dixon et al.), with x~ = P_x - P_dx, y~ = P_y - P_dy, th~ = th - th_d:
//   z1 = th~ (wrapped),   z2 = x~ cos th + y~ sin th,   e = x~ sin th - y~ cos th,
//   w  = -z1 z2 + 2 e,
// whose dynamics are  z' = u,  w' = u^T J^T z + f,  J = [0 -1; 1 0],
//   u1 = w - w_d,  u2 = v_x - e w - v_d cos z1,   f = 2 (w_d z2 - v_d sin z1).
// Kinematic controller (oscillator): delta_d = alpha0 exp(-alpha1 t) + eps1,
//   u_c     = u_a - k2 z,   u_a = ((k1 w + f) / delta_d^2) J z_d + Omega1 z_d,
//   Omega1  = k2 + delta_d'/delta_d + w (k1 w + f) / delta_d^2,
//   z_d'    = (delta_d'/delta_d) z_d + ((k1 w + f) / delta_d^2 + w Omega1) J z_d,
//   |z_d(0)| = delta_d(0)  (so |z_d(t)| = delta_d(t)),
// giving the velocity references  w_r = w_d + u_c1,  v_r = e w_r + u_c2 + v_d cos z1.
// With V1 = w^2/2 + |z~|^2/2, z~ = z_d - z:  V1' = -k1 w^2 - k2 |z~|^2 - eta~^T T^T q,
//   eta~ = [v_r - v_x, w_r - w],  T = [0 1; 1 -e],  q = w J^T z - z~.
// Dynamic level (backstepping), V = V1 + eta~^T M eta~ / 2, M = diag(m, m x_ICR^2 + I):
//   [F; Mz] = M eta_r' + C(eta) eta + R(eta) + K eta~ - T^T q
// with eta_r' computed analytically from the state and the reference (no numeric
// differentiation), C(eta) eta = [m x_ICR w^2, -m x_ICR w v_x], R = [F_rx, M_r - x_ICR F_ry],
// K = diag(k_v, k_w), so that V' = -k1 w^2 - k2 |z~|^2 - k_v v~^2 - k_w w~^2 (nominal model, no
// saturation). Motor level: tau_L,R = r (F -+ Mz/c) / 2, half per motor, u_k = (tau_k + b_m
// omega_k) / tau_max clamped to [-1, 1], as in fbl.cpp.
//
// Tracking result (continuous time, exact model): w, z~, eta~ -> 0 exponentially, |z| -> |z_d| =
// delta_d -> eps1, so |P - P_d| <= eps1 + eps1^2 / 2 and |th~| <= eps1 in the limit
// (practical tracking: the oscillator keeps |z| = eps1; on a smooth trajectory z_d settles at
// -eps1 [w_d, v_d] / |[w_d, v_d]|, where f = 0).

#include <array>

#include "marc/plant/rover.hpp"
#include "marc/plant/trajectory.hpp"

namespace marc::plant {

/// epsilon1 for running on the EKF estimate (Simulation) instead of the true state: the
/// oscillator divides the heading and position noise of the estimate (about 0.05 rad and 0.1 m
/// per step) by delta_d^2, and at eps1 = 0.2 that drives the motors into saturation and the loop
/// diverges; 0.3 is marginal (saturation bursts), 0.5 is clean (docs/plant.md §8b).
inline constexpr double kKpEpsilonOnEstimate = 0.5;

/// How z_d(0) (|z_d(0)| = delta_d(0)) is chosen; Dixon et al. leave the direction free.
enum class OscillatorInit : int {
  /// -delta_d(0) [w_d, v_d] / |[w_d, v_d]|: the direction where f = 0 when z = z_d (the
  /// tracking equilibrium: mostly a longitudinal lag z2 < 0). Default.
  kTrackingEquilibrium = 0,
  /// delta_d(0) z / |z|: the smallest z~(0), hence the smallest V(0).
  kAlongError = 1,
};

struct KpTrackingConfig {
  // ---- kinematic level (Dixon et al. oscillator) ----
  double k1 = 0.3;  ///< [1/s] decay rate of w (the non-holonomic error)
  double k2 = 0.3;  ///< [1/s] decay rate of z~ = z_d - z
  /// delta_d(t) = alpha0 exp(-alpha1 t) + eps1: the oscillator's radius. z mixes [rad] (z1) and
  /// [m] (z2), so delta_d is "m or rad".
  double alpha0 = 3.0;     ///< initial excess radius [m|rad]
  double alpha1 = 0.3;     ///< [1/s] decay rate of the radius
  double epsilon1 = 0.05;  ///< final radius = practical tracking bound [m|rad], > 0
  OscillatorInit zd_init = OscillatorInit::kTrackingEquilibrium;
  // ---- dynamic level (backstepping) ----
  double k_v = 60.0;     ///< [N s/m] forward-speed error gain (k_v / m = 4 1/s)
  double k_omega = 9.4;  ///< [N m s/rad] yaw-rate error gain (k_w / J = 8 1/s)
  /// Friction compensation with the smoothed Coulomb model; 1 = full, 0 = none.
  double friction_compensation = 1.0;
};

/// The configuration for the EKF estimate: the defaults with epsilon1 = kKpEpsilonOnEstimate
/// (what the tracking task in-process and the Fbl-KP service run).
[[nodiscard]] inline KpTrackingConfig kp_config_on_estimate() {
  KpTrackingConfig c;
  c.epsilon1 = kKpEpsilonOnEstimate;
  return c;
}

/// Everything one control step computed (for logging and tests).
struct KpTrackingOutput {
  Motor4 u{};                                   ///< normalized motor commands, clamped to [-1, 1]
  bool saturated = false;                       ///< some |u_k| exceeded 1 before clamping
  double v_ref = 0.0, omega_ref = 0.0;          ///< kinematic level eta_r [m/s], [rad/s]
  double v_ref_dot = 0.0, omega_ref_dot = 0.0;  ///< eta_r' [m/s^2], [rad/s^2]
  double force = 0.0,
         moment = 0.0;  ///< generalized forces (tau_L+tau_R)/r [N], c(tau_R-tau_L)/r [N m]
  double w = 0.0, z1 = 0.0, z2 = 0.0;  ///< transformed error [m^2|m rad], [rad], [m]
  double zd1 = 0.0, zd2 = 0.0;         ///< oscillator state z_d [m|rad]
  double delta = 0.0;                  ///< delta_d [m|rad]
  double position_error = 0.0;         ///< |P - P_d| [m]
  double lyapunov = 0.0;               ///< V = w^2/2 + |z~|^2/2 + eta~^T M eta~ / 2
  double lyapunov_rate = 0.0;          ///< V' = -k1 w^2 - k2 |z~|^2 - eta~^T K eta~ (design value)
};

class KpTrackingController {
 public:
  /// Throws std::invalid_argument (naming the field) on non-positive or non-finite gains.
  KpTrackingController(const RoverParams& rover, const MotorParams& motor,
                       const KpTrackingConfig& cfg = {});

  /// Forget the oscillator state: the next step() restarts delta_d's clock and re-initialises
  /// z_d (config().zd_init, |z_d| = delta_d(0)).
  void reset() noexcept;

  /// One control step at time t [s] from the estimate [X, Y, th, v_x, w] and the reference of
  /// the ICR point at t (Trajectory::at(t)). The oscillator z_d is propagated from the previous
  /// call's time to t (scaling by delta_d, rotation at the previous call's rate). Never throws,
  /// never allocates.
  const KpTrackingOutput& step(double t, const RoverVector& estimate,
                               const TrajectoryPoint& ref) noexcept;

  [[nodiscard]] const KpTrackingOutput& output() const { return out_; }
  [[nodiscard]] double lyapunov() const { return out_.lyapunov; }
  [[nodiscard]] double lyapunov_rate() const { return out_.lyapunov_rate; }
  [[nodiscard]] const KpTrackingConfig& config() const { return cfg_; }

  /// P = (X, Y) + x_ICR [cos th, sin th] for a rover state.
  [[nodiscard]] static std::array<double, 2> icr_point(const RoverParams& p,
                                                       const RoverVector& s) noexcept;

 private:
  RoverParams rover_;
  MotorParams motor_;
  KpTrackingConfig cfg_;
  bool started_ = false;
  double t_start_ = 0.0;
  double t_prev_ = 0.0;
  double rate_prev_ = 0.0;  ///< rotation rate of z_d at the previous call [rad/s]
  double zd1_ = 0.0, zd2_ = 0.0;
  KpTrackingOutput out_{};
};

}  // namespace marc::plant
