#include "marc/plant/navigator.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace marc::plant {

namespace {
double advance(double ref, double end, double step) {
  const double diff = end - ref;
  if (std::abs(diff) <= step) {
    return end;  // stop at the end point (no overshoot / chatter)
  }
  return ref + (diff > 0.0 ? step : -step);
}
}  // namespace

Navigator::Navigator(const NavigatorConfig& cfg) : cfg_(cfg) {
  if (cfg.increments < 1) {
    throw std::invalid_argument("navigator: increments (m in dX = X_end/m) must be >= 1");
  }
  if (!(cfg.k_x > 0.0) || !(cfg.k_y > 0.0) || !(cfg.k_theta > 0.0) || !(cfg.v_max > 0.0) ||
      !(cfg.omega_max > 0.0) || !(cfg.goal_tolerance > 0.0) || cfg.heading_deadband < 0.0) {
    throw std::invalid_argument(
        "navigator: gains k_x, k_y, k_theta, limits v_max, omega_max and goal_tolerance must be "
        "> 0, heading_deadband >= 0");
  }
}

void Navigator::start(double x0, double y0, double x_end, double y_end) {
  x_end_ = x_end;
  y_end_ = y_end;
  dx_ = std::abs(x_end - x0) / cfg_.increments;
  dy_ = std::abs(y_end - y0) / cfg_.increments;
  out_ = NavigatorOutput{};
  out_.x_ref = x0;
  out_.y_ref = y0;
  out_.distance_to_goal = std::hypot(x_end - x0, y_end - y0);
}

bool Navigator::hold(double v_ref, double omega_ref) {
  if (!std::isfinite(v_ref) || !std::isfinite(omega_ref)) {
    return false;
  }
  out_.holding = true;
  out_.goal_reached = false;
  out_.reference_at_end = false;
  out_.v_ref = v_ref;
  out_.omega_ref = omega_ref;
  return true;
}

const NavigatorOutput& Navigator::update(double x, double y, double theta) {
  if (out_.holding) {
    out_.distance_to_goal = std::hypot(x_end_ - x, y_end_ - y);
    return out_;
  }
  out_.x_ref = advance(out_.x_ref, x_end_, dx_);
  out_.y_ref = advance(out_.y_ref, y_end_, dy_);
  out_.reference_at_end = out_.x_ref == x_end_ && out_.y_ref == y_end_;
  out_.distance_to_goal = std::hypot(x_end_ - x, y_end_ - y);
  if (out_.reference_at_end && out_.distance_to_goal < cfg_.goal_tolerance) {
    out_.goal_reached = true;  // latched until the next start()
  }
  const double ex = out_.x_ref - x;
  const double ey = out_.y_ref - y;
  const double dist = std::hypot(ex, ey);
  if (dist > cfg_.heading_deadband) {
    out_.theta_ref = wrap_angle(std::atan2(ey, ex));
  }
  if (out_.goal_reached) {
    out_.v_ref = 0.0;
    out_.omega_ref = 0.0;
    return out_;
  }
  const double v = cfg_.k_x * ex * std::cos(theta) + cfg_.k_y * ey * std::sin(theta);
  const double w =
      dist > cfg_.heading_deadband ? cfg_.k_theta * wrap_angle(out_.theta_ref - theta) : 0.0;
  out_.v_ref = std::clamp(v, -cfg_.v_max, cfg_.v_max);
  out_.omega_ref = std::clamp(w, -cfg_.omega_max, cfg_.omega_max);
  return out_;
}

}  // namespace marc::plant
