#pragma once
// Reduced skid-steer dynamics of Kozlowski & Pazderski (2004) as written in SPEC §2 (NOT the
// garbled thesis eq. 6.1), four DC motors with back-EMF, fixed-step RK4.
//
//   X'                 = v_x cos(th) + x_ICR w sin(th)
//   Y'                 = v_x sin(th) - x_ICR w cos(th)
//   th'                = w
//   m v_x'             = -m x_ICR w^2      - F_rx                + (tau_L + tau_R) / r
//   (m x_ICR^2 + I) w' =  m x_ICR w v_x    - (M_r - x_ICR F_ry)  + c (tau_R - tau_L) / r
//
// tau_L = tau_1 + tau_2, tau_R = tau_3 + tau_4 (1 = RL, 2 = FL, 3 = FR, 4 = RR).

#include <Eigen/Core>
#include <array>

#include "marc/plant/params.hpp"

namespace marc::plant {

/// Rover state vector [X, Y, theta, v_x, omega] (ENU world frame: X east [m], Y north [m],
/// theta heading from east, counter-clockwise [rad], v_x body forward speed [m/s], omega yaw
/// rate [rad/s]).
using RoverVector = Eigen::Matrix<double, 5, 1>;

/// Indices into RoverVector.
enum RoverIndex : int { kX = 0, kY = 1, kTheta = 2, kVx = 3, kOmega = 4 };

/// Resistive (friction) forces in the body frame. All are "resisting" quantities: they enter
/// the dynamics with a minus sign.
struct Resistive {
  double f_rx = 0.0;  ///< sum of longitudinal friction forces [N]
  double f_ry = 0.0;  ///< sum of lateral friction forces [N]
  double m_r = 0.0;   ///< resistive yaw moment about the COM [N m]
};

/// Longitudinal speed of each wheel contact point v_ix [m/s] (v_L = v_x - c w, v_R = v_x + c w).
[[nodiscard]] Motor4 wheel_longitudinal_speeds(const RoverParams& p, double vx, double omega);

/// Wheel angular speeds omega_k = v_ix / r [rad/s].
[[nodiscard]] Motor4 wheel_angular_speeds(const RoverParams& p, double vx, double omega);

/// Smoothed Coulomb friction F_rx, F_ry, M_r for body velocities (v_x, w).
[[nodiscard]] Resistive resistive_forces(const RoverParams& p, double vx, double omega);

/// Partial derivatives of the resistive terms of the two dynamic equations:
/// rx = F_rx, ry = M_r - x_ICR F_ry, with d/dv_x and d/dw.
struct ResistiveJacobian {
  double drx_dvx = 0.0, drx_dw = 0.0, dry_dvx = 0.0, dry_dw = 0.0;
};
[[nodiscard]] ResistiveJacobian resistive_jacobian(const RoverParams& p, double vx, double omega);

/// Motor torques tau_k = gain_k (tau_max u_k - b_m omega_k) [N m] at body velocities (v_x, w).
/// gain_k = 1 nominal, 0 for a dead (open-circuit) motor, in (0, 1) for loss of effectiveness.
[[nodiscard]] Motor4 motor_torques(const RoverParams& p, const MotorParams& mp, double vx,
                                   double omega, const Motor4& u, const Motor4& gain);

/// Continuous-time state derivative for given side torques tau_L, tau_R [N m].
[[nodiscard]] RoverVector rover_derivative(const RoverParams& p, const RoverVector& s,
                                           double tau_left, double tau_right);

/// Continuous-time derivative with the motor model in the loop (torques depend on the state
/// through back-EMF).
[[nodiscard]] RoverVector rover_derivative_motors(const RoverParams& p, const MotorParams& mp,
                                                  const RoverVector& s, const Motor4& u,
                                                  const Motor4& gain);

/// The simulated rover: state + fixed-step RK4 with zero-order-hold motor commands.
class Rover {
 public:
  /// substeps: RK4 steps per call of step() (h = dt / substeps). Throws std::invalid_argument
  /// on non-positive substeps or non-physical parameters.
  Rover(const RoverParams& params, const MotorParams& motor, int substeps = 2);

  void reset(const RoverVector& state);

  /// Advance by dt [s] with commands u (assumed finite, in [-1, 1]) and per-motor gains.
  void step(const Motor4& u, const Motor4& gain, double dt);

  [[nodiscard]] const RoverVector& state() const { return state_; }
  [[nodiscard]] const RoverParams& params() const { return params_; }
  [[nodiscard]] const MotorParams& motor() const { return motor_; }
  /// Wheel angular speeds at the current state [rad/s].
  [[nodiscard]] Motor4 wheel_speeds() const;
  /// Motor torques at the start of the last step [N m].
  [[nodiscard]] const Motor4& last_torques() const { return last_torques_; }

 private:
  RoverParams params_;
  MotorParams motor_;
  int substeps_;
  RoverVector state_ = RoverVector::Zero();
  Motor4 last_torques_{};
};

}  // namespace marc::plant
