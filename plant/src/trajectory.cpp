#include "marc/plant/trajectory.hpp"

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

namespace marc::plant {

namespace {

void require_finite_positive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("marc::plant::Trajectory: '") + name +
                                "' must be finite and > 0, got " + std::to_string(v));
  }
}

void require_finite(double v, const char* name) {
  if (!std::isfinite(v)) {
    throw std::invalid_argument(std::string("marc::plant::Trajectory: '") + name +
                                "' must be finite");
  }
}

/// Curve derivatives d^k p / dt^k for k = 0..3.
struct Curve {
  double x[4] = {0.0, 0.0, 0.0, 0.0};
  double y[4] = {0.0, 0.0, 0.0, 0.0};
};

}  // namespace

Trajectory::Trajectory(const TrajectoryConfig& cfg) : cfg_(cfg) {
  require_finite_positive(cfg.size, "size");
  require_finite_positive(cfg.period, "period");
  require_finite(cfg.center_x, "center_x");
  require_finite(cfg.center_y, "center_y");
  require_finite(cfg.phase0, "phase0");
}

TrajectoryPoint Trajectory::at(double t) const noexcept {
  const double w = 2.0 * std::numbers::pi / cfg_.period;  // phase rate [rad/s]
  const double phi = w * t + cfg_.phase0;
  const double s = cfg_.size;
  Curve c;
  if (cfg_.shape == TrajectoryShape::kCircle) {
    // x = cx + R cos(phi - pi/2) = cx + R sin(phi), y = cy + R sin(phi - pi/2) = cy - R cos(phi)
    const double sp = std::sin(phi);
    const double cp = std::cos(phi);
    c.x[0] = cfg_.center_x + s * sp;
    c.y[0] = cfg_.center_y - s * cp;
    c.x[1] = s * w * cp;
    c.y[1] = s * w * sp;
    c.x[2] = -s * w * w * sp;
    c.y[2] = s * w * w * cp;
    c.x[3] = -s * w * w * w * cp;
    c.y[3] = -s * w * w * w * sp;
  } else {
    // Lemniscate of Gerono: x = cx + A sin(phi), y = cy + (A/2) sin(2 phi).
    const double sp = std::sin(phi);
    const double cp = std::cos(phi);
    const double s2 = std::sin(2.0 * phi);
    const double c2 = std::cos(2.0 * phi);
    c.x[0] = cfg_.center_x + s * sp;
    c.y[0] = cfg_.center_y + 0.5 * s * s2;
    c.x[1] = s * w * cp;
    c.y[1] = s * w * c2;
    c.x[2] = -s * w * w * sp;
    c.y[2] = -2.0 * s * w * w * s2;
    c.x[3] = -s * w * w * w * cp;
    c.y[3] = -4.0 * s * w * w * w * c2;
  }
  TrajectoryPoint p;
  p.t = t;
  p.x = c.x[0];
  p.y = c.y[0];
  p.x_dot = c.x[1];
  p.y_dot = c.y[1];
  p.x_ddot = c.x[2];
  p.y_ddot = c.y[2];
  const double v2 = c.x[1] * c.x[1] + c.y[1] * c.y[1];  // > 0 on both shapes
  const double v = std::sqrt(v2);
  const double cross = c.x[1] * c.y[2] - c.y[1] * c.x[2];      // x' y'' - y' x''
  const double dot = c.x[1] * c.x[2] + c.y[1] * c.y[2];        // x' x'' + y' y''
  const double cross_dot = c.x[1] * c.y[3] - c.y[1] * c.x[3];  // d/dt of cross
  p.theta = std::atan2(c.y[1], c.x[1]);
  p.v = v;
  p.omega = cross / v2;
  p.v_dot = dot / v;
  p.omega_dot = (cross_dot * v2 - cross * 2.0 * dot) / (v2 * v2);
  return p;
}

TrajectoryPoint com_reference(const TrajectoryPoint& p, double x_icr) noexcept {
  // COM = P - x_icr e,  e = [cos th, sin th],  e' = w n,  n = [-sin th, cos th],  n' = -w e.
  const double ct = std::cos(p.theta);
  const double st = std::sin(p.theta);
  TrajectoryPoint c = p;
  c.x = p.x - x_icr * ct;
  c.y = p.y - x_icr * st;
  c.x_dot = p.x_dot + x_icr * p.omega * st;
  c.y_dot = p.y_dot - x_icr * p.omega * ct;
  // COM'' = P'' - x_icr (w' n - w^2 e)
  c.x_ddot = p.x_ddot - x_icr * (-p.omega_dot * st - p.omega * p.omega * ct);
  c.y_ddot = p.y_ddot - x_icr * (p.omega_dot * ct - p.omega * p.omega * st);
  return c;
}

}  // namespace marc::plant
