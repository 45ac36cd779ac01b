#pragma once
// Physical parameters of the rover and its motors (SPEC §2, thesis Table 6.4), sampling constants
// and small numeric helpers shared by the plant libraries. Units are SI throughout.

#include <array>
#include <cmath>
#include <numbers>

namespace marc::plant {

/// Base sampling period of the control loop [s] (f = 100 Hz, thesis §6.4.1).
inline constexpr double kTs = 0.01;
/// Base sampling rate [Hz].
inline constexpr double kRateHz = 100.0;

/// Rover body parameters (Table 6.4) and the friction smoothing constant.
struct RoverParams {
  double r = 0.08;         ///< effective rolling radius of a wheel [m]
  double a = 0.3;          ///< COM to rear axle [m]
  double b = 0.25;         ///< COM to front axle [m]
  double c = 0.2;          ///< half track (COM to the wheels' longitudinal plane) [m]
  double m = 15.0;         ///< mass [kg]
  double inertia = 0.578;  ///< yaw moment of inertia about the COM [kg m^2]
  double x_icr = -0.2;     ///< fixed longitudinal coordinate of the ICR in the body frame [m]
  double mu_s = 0.01;      ///< longitudinal Coulomb friction (rolling resistance) coefficient [-]
  double mu_l = 0.3;       ///< lateral Coulomb friction coefficient [-]
  double g = 9.8;          ///< gravitational acceleration [m/s^2]
  /// Smoothing of sgn(v) by (2/pi) atan(k v) [s/m]. k = 50 s/m reaches 90 % of the Coulomb
  /// force at |v| = 0.13 m/s; the stiffest friction mode (yaw at w = 0, about 2.7 k = 137 1/s)
  /// gives h lambda = 0.69 for RK4 at h = 5 ms (stable up to 2.78). See docs/plant.md.
  double friction_k = 50.0;

  /// Static normal load of each rear wheel (1, 4) [N]: N_r = b m g / (2 (a + b)).
  [[nodiscard]] double normal_rear() const { return b * m * g / (2.0 * (a + b)); }
  /// Static normal load of each front wheel (2, 3) [N]: N_f = a m g / (2 (a + b)).
  [[nodiscard]] double normal_front() const { return a * m * g / (2.0 * (a + b)); }
  /// Generalized yaw inertia m x_ICR^2 + I [kg m^2].
  [[nodiscard]] double yaw_inertia() const { return m * x_icr * x_icr + inertia; }
};

/// DC motor with back-EMF, one per wheel: tau = tau_max u - b_m omega_wheel, u in [-1, 1].
/// tau_max = 3.0 N m and b_m = 0.0792 N m s/rad give a top speed of 3.0 m/s on flat ground
/// (4 (tau_max - b_m v / r) / r = mu_s m g = 1.47 N) and a stall yaw moment
/// 4 c tau_max / r = 30 N m against a lateral friction moment of about 12.8 N m
/// (mu_l = 0.3, static loads 33.4 N rear / 40.1 N front per wheel). See docs/plant.md.
struct MotorParams {
  double tau_max = 3.0;  ///< stall torque at u = 1 [N m]
  double b_m = 0.0792;   ///< back-EMF damping [N m s/rad]
};

/// Number of wheels / motors / encoders.
inline constexpr int kWheels = 4;

/// One value per motor / wheel, thesis order (1 = RL, 2 = FL, 3 = FR, 4 = RR) at indices 0..3.
using Motor4 = std::array<double, kWheels>;

/// Wheel index (0-based) by thesis number: 1 = rear-left, 2 = front-left, 3 = front-right,
/// 4 = rear-right. Wheels 0, 1 are on the left, 2, 3 on the right.
enum class Wheel : int { kRearLeft = 0, kFrontLeft = 1, kFrontRight = 2, kRearRight = 3 };

/// True for the left-side wheels (thesis wheels 1 and 2).
[[nodiscard]] constexpr bool is_left(int wheel) { return wheel == 0 || wheel == 1; }

/// Wraps an angle to (-pi, pi] [rad].
[[nodiscard]] inline double wrap_angle(double a) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  if (a > -std::numbers::pi && a <= std::numbers::pi) {
    return a;
  }
  a = std::remainder(a, kTwoPi);
  if (a <= -std::numbers::pi) {
    a += kTwoPi;
  }
  return a;
}

/// Smooth sign (2/pi) atan(k v) in (-1, 1).
[[nodiscard]] inline double smooth_sign(double v, double k) {
  return (2.0 / std::numbers::pi) * std::atan(k * v);
}

/// d/dv of smooth_sign: (2/pi) k / (1 + (k v)^2).
[[nodiscard]] inline double smooth_sign_deriv(double v, double k) {
  const double kv = k * v;
  return (2.0 / std::numbers::pi) * k / (1.0 + kv * kv);
}

}  // namespace marc::plant
