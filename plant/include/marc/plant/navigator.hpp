#pragma once
// Outer kinematic loop (thesis §6.4.1, corrected eq. 6.41-6.43, SPEC §5):
//   dX = |X_end - X_0| / m,  dY = |Y_end - Y_0| / m            (m = `increments`)
//   X_ref_n = X_ref_{n-1} + sgn(X_end - X_ref_{n-1}) dX, clamped so it stops at X_end; same for Y
//   theta_ref = atan2(Y_ref - Y, X_ref - X)                    (wrapped)
// Proportional kinematic controller with gains K_X, K_Y, K_theta:
//   v_ref = K_X (X_ref - X) cos(theta) + K_Y (Y_ref - Y) sin(theta)   (error along the heading)
//   w_ref = K_theta wrap(theta_ref - theta)
// both saturated to the Table 6.3 ranges. Goal reached (latched) when the reference is at the
// end point and the rover is within `goal_tolerance`; then v_ref = w_ref = 0 (the rover stops).
//
// Velocity hold (learning episodes of §6.4.1): hold(v_ref, w_ref) replaces the goal-seeking law
// by fixed references until the next start(); update() then returns them unchanged (no
// saturation, no goal flag) and only refreshes distance_to_goal.

#include <numbers>

#include "marc/plant/rover.hpp"

namespace marc::plant {

struct NavigatorConfig {
  double k_x = 1.0;      ///< [1/s]
  double k_y = 1.0;      ///< [1/s]
  double k_theta = 2.0;  ///< [1/s]
  /// m in dX = X_end / m: the reference needs m steps to reach the end point. 2000 steps (20 s)
  /// gives 2.47 m/s along the case-1 diagonal, inside the 3 m/s top speed.
  int increments = 2000;
  double goal_tolerance = 0.25;         ///< [m]
  double heading_deadband = 0.05;       ///< below this distance to the reference, w_ref = 0 [m]
  double v_max = 3.0;                   ///< |v_ref| limit [m/s] (Table 6.3)
  double omega_max = std::numbers::pi;  ///< |w_ref| limit [rad/s] (Table 6.3)
};

struct NavigatorOutput {
  double x_ref = 0.0, y_ref = 0.0;  ///< [m]
  double theta_ref = 0.0;           ///< [rad]
  double v_ref = 0.0;               ///< [m/s]
  double omega_ref = 0.0;           ///< [rad/s]
  bool reference_at_end = false;
  bool goal_reached = false;
  bool holding = false;           ///< velocity hold (fixed v_ref, w_ref), see Navigator::hold
  double distance_to_goal = 0.0;  ///< [m]
};

/// Everything a task's progress is (a restarted navigator resumes from it).
struct NavigatorState {
  double x_end = 0.0, y_end = 0.0;  ///< [m]
  double dx = 0.0, dy = 0.0;        ///< reference increments per step [m]
  NavigatorOutput out{};
};

class Navigator {
 public:
  /// Throws std::invalid_argument for increments < 1 or non-positive gains/limits.
  explicit Navigator(const NavigatorConfig& cfg = {});

  /// Starts a task from (x0, y0) to (x_end, y_end) [m].
  void start(double x0, double y0, double x_end, double y_end);
  /// Fixed velocity references [m/s], [rad/s] until the next start() (learning episodes).
  /// Returns false (and changes nothing) if a value is not finite.
  bool hold(double v_ref, double omega_ref);
  /// One step with the current pose estimate; returns the references for the dynamic loop.
  const NavigatorOutput& update(double x, double y, double theta);

  [[nodiscard]] const NavigatorOutput& output() const { return out_; }
  [[nodiscard]] const NavigatorConfig& config() const { return cfg_; }
  [[nodiscard]] double x_end() const { return x_end_; }
  [[nodiscard]] double y_end() const { return y_end_; }
  [[nodiscard]] NavigatorState state() const { return {x_end_, y_end_, dx_, dy_, out_}; }
  /// Resumes a task where state() was taken (the next update() continues it bit for bit).
  void restore(const NavigatorState& s) {
    x_end_ = s.x_end;
    y_end_ = s.y_end;
    dx_ = s.dx;
    dy_ = s.dy;
    out_ = s.out;
  }

 private:
  NavigatorConfig cfg_;
  double x_end_ = 0.0, y_end_ = 0.0;
  double dx_ = 0.0, dy_ = 0.0;
  NavigatorOutput out_{};
};

}  // namespace marc::plant
