#pragma once
// Time-parameterised reference trajectories for the tracking task (issue 18): a circle and a
// figure eight (lemniscate of Gerono). Each is a planar curve p(t) = (x(t), y(t)) with analytic
// derivatives up to the third, from which the unicycle reference follows:
//   theta_d = atan2(y', x')                      heading tangent to the curve [rad]
//   v_d     = sqrt(x'^2 + y'^2)                  [m/s]
//   omega_d = (x' y'' - y' x'') / v_d^2          [rad/s]
//   v_d'    = (x' x'' + y' y'') / v_d            [m/s^2]
//   omega_d' = ((x' y''' - y' x''') v_d^2 - (x' y'' - y' x'') 2 (x' x'' + y' y'')) / v_d^4
//                                                [rad/s^2]
// The curve is admissible for a unicycle (v_d > 0 everywhere on both shapes). For the
// skid-steer rover it is the path of the point P on the body x axis at x = x_ICR, whose velocity
// is along the heading (v_y + x_ICR w = 0 gives P' = v_x [cos th, sin th]); the COM's reference
// is then com_reference(), 0.2 m ahead of P for x_ICR = -0.2 m. See docs/plant.md §8b.
//
// Shapes (t in [s], phase phi = 2 pi t / period + phase0):
//   circle:      x = cx + R cos(phi - pi/2),  y = cy + R sin(phi - pi/2)   (counter-clockwise,
//                starting at (cx, cy - R) heading east), v_d = 2 pi R / period, omega_d = 2 pi /
//                period, both constant.
//   figure eight (lemniscate of Gerono): x = cx + A sin(phi),  y = cy + (A/2) sin(2 phi),
//                starting at the crossing (cx, cy) heading north-east (atan2(1, 1) = 45 deg),
//                v_d in [0.661, 1.414] * A * 2 pi / period, omega_d changing sign each lobe.

#include <cstdint>

namespace marc::plant {

enum class TrajectoryShape : std::uint8_t { kCircle, kFigureEight };

struct TrajectoryConfig {
  TrajectoryShape shape = TrajectoryShape::kFigureEight;
  double center_x = 0.0;  ///< [m]
  double center_y = 0.0;  ///< [m]
  /// Circle: radius R [m]. Figure eight: half-width A [m] (the curve spans x in [-A, A],
  /// y in [-A/2, A/2] about the centre).
  double size = 5.0;
  double period = 40.0;  ///< time for one full loop [s]
  double phase0 = 0.0;   ///< phase at t = 0 [rad]
};

/// The reference at one instant (all SI, ENU world frame, heading from east counter-clockwise).
struct TrajectoryPoint {
  double t = 0.0;                     ///< [s]
  double x = 0.0, y = 0.0;            ///< position of the reference point [m]
  double x_dot = 0.0, y_dot = 0.0;    ///< [m/s]
  double x_ddot = 0.0, y_ddot = 0.0;  ///< [m/s^2]
  double theta = 0.0;                 ///< heading, wrapped to (-pi, pi] [rad]
  double v = 0.0;                     ///< forward speed [m/s]
  double omega = 0.0;                 ///< yaw rate [rad/s]
  double v_dot = 0.0;                 ///< [m/s^2]
  double omega_dot = 0.0;             ///< [rad/s^2]
};

class Trajectory {
 public:
  /// Throws std::invalid_argument (naming the field) for size <= 0, period <= 0 or non-finite
  /// values.
  explicit Trajectory(const TrajectoryConfig& cfg = {});

  /// The reference at time t [s]. Never throws, never allocates.
  [[nodiscard]] TrajectoryPoint at(double t) const noexcept;

  [[nodiscard]] const TrajectoryConfig& config() const { return cfg_; }

 private:
  TrajectoryConfig cfg_;
};

/// The reference of the rover's centre of mass when `p` is the reference of the ICR point P
/// (body x = x_icr): COM = P - x_icr [cos th, sin th], with its velocity and acceleration.
/// theta, v, omega and their derivatives are unchanged (same rigid body).
[[nodiscard]] TrajectoryPoint com_reference(const TrajectoryPoint& p, double x_icr) noexcept;

}  // namespace marc::plant
