#include "marc/plant/fbl.hpp"

#include <cmath>

#include <algorithm>
#include <stdexcept>

namespace marc::plant {

FblController::FblController(const RoverParams& rover, const MotorParams& motor,
                             const FblConfig& cfg)
    : rover_(rover), motor_(motor), cfg_(cfg) {
  if (!(cfg.k_v > 0.0) || !(cfg.k_omega > 0.0)) {
    throw std::invalid_argument("Fbl: gains k_v and k_omega must be > 0");
  }
}

bool FblController::can_hold(double v_ref, double omega_ref, double max_action) const {
  for (double u : command(v_ref, omega_ref, v_ref, omega_ref)) {
    if (std::abs(u) > max_action) return false;
  }
  return true;
}

Motor4 FblController::command(double vx, double omega, double v_ref, double omega_ref) const {
  const RoverParams& p = rover_;
  const Resistive res = resistive_forces(p, vx, omega);
  const double fc = cfg_.friction_compensation;
  const double a_v = cfg_.k_v * (v_ref - vx);
  const double a_w = cfg_.k_omega * (omega_ref - omega);
  const double force = p.m * a_v + p.m * p.x_icr * omega * omega + fc * res.f_rx;
  const double moment =
      p.yaw_inertia() * a_w - p.m * p.x_icr * omega * vx + fc * (res.m_r - p.x_icr * res.f_ry);
  const double tau_l = 0.5 * p.r * (force - moment / p.c);
  const double tau_r = 0.5 * p.r * (force + moment / p.c);
  const Motor4 w = wheel_angular_speeds(p, vx, omega);
  Motor4 u{};
  for (int k = 0; k < kWheels; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const double tau_k = 0.5 * (is_left(k) ? tau_l : tau_r);
    u[ks] = std::clamp((tau_k + motor_.b_m * w[ks]) / motor_.tau_max, -1.0, 1.0);
  }
  return u;
}

}  // namespace marc::plant
