#include "marc/plant/kp_tracking.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace marc::plant {

namespace {

void require_positive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("marc::plant::KpTrackingController: '") + name +
                                "' must be finite and > 0, got " + std::to_string(v));
  }
}

}  // namespace

KpTrackingController::KpTrackingController(const RoverParams& rover, const MotorParams& motor,
                                           const KpTrackingConfig& cfg)
    : rover_(rover), motor_(motor), cfg_(cfg) {
  require_positive(cfg.k1, "k1");
  require_positive(cfg.k2, "k2");
  require_positive(cfg.epsilon1, "epsilon1");
  require_positive(cfg.k_v, "k_v");
  require_positive(cfg.k_omega, "k_omega");
  if (!(cfg.alpha0 >= 0.0) || !std::isfinite(cfg.alpha0)) {
    throw std::invalid_argument(
        "marc::plant::KpTrackingController: 'alpha0' must be finite and >= 0");
  }
  if (!(cfg.alpha1 >= 0.0) || !std::isfinite(cfg.alpha1)) {
    throw std::invalid_argument(
        "marc::plant::KpTrackingController: 'alpha1' must be finite and >= 0");
  }
  if (!(cfg.friction_compensation >= 0.0) || !(cfg.friction_compensation <= 1.0)) {
    throw std::invalid_argument(
        "marc::plant::KpTrackingController: 'friction_compensation' must be in [0, 1]");
  }
  require_positive(rover.r, "rover.r");
  require_positive(rover.c, "rover.c");
  require_positive(rover.m, "rover.m");
  require_positive(motor.tau_max, "motor.tau_max");
}

void KpTrackingController::reset() noexcept {
  started_ = false;
  out_ = KpTrackingOutput{};
}

std::array<double, 2> KpTrackingController::icr_point(const RoverParams& p,
                                                      const RoverVector& s) noexcept {
  return {s[kX] + p.x_icr * std::cos(s[kTheta]), s[kY] + p.x_icr * std::sin(s[kTheta])};
}

const KpTrackingOutput& KpTrackingController::step(double t, const RoverVector& s,
                                                   const TrajectoryPoint& ref) noexcept {
  const RoverParams& p = rover_;
  const KpTrackingConfig& c = cfg_;
  const double th = s[kTheta];
  const double v = s[kVx];
  const double om = s[kOmega];
  const double ct = std::cos(th);
  const double st = std::sin(th);

  // ---- transformed tracking error (Dixon et al.) on the ICR point ----
  const double xt = s[kX] + p.x_icr * ct - ref.x;
  const double yt = s[kY] + p.x_icr * st - ref.y;
  const double z1 = wrap_angle(th - ref.theta);
  const double z2 = xt * ct + yt * st;
  const double e = xt * st - yt * ct;
  const double w = -z1 * z2 + 2.0 * e;

  // ---- oscillator radius delta_d and its derivatives ----
  if (!started_) {
    t_start_ = t;
  }
  const double decay = c.alpha0 * std::exp(-c.alpha1 * (t - t_start_));
  const double delta = decay + c.epsilon1;
  const double delta_dot = -c.alpha1 * decay;
  const double delta_ddot = c.alpha1 * c.alpha1 * decay;
  const double d2 = delta * delta;

  // ---- oscillator state z_d at t ----
  if (!started_) {
    const double nz = std::hypot(z1, z2);
    const double nr = std::hypot(ref.omega, ref.v);
    if (c.zd_init == OscillatorInit::kAlongError && nz > 1e-9) {
      zd1_ = delta * z1 / nz;
      zd2_ = delta * z2 / nz;
    } else if (nr > 1e-9) {  // f = 0 at z = z_d
      zd1_ = -delta * ref.omega / nr;
      zd2_ = -delta * ref.v / nr;
    } else {  // regulation (v_d = w_d = 0): any direction
      zd1_ = delta;
      zd2_ = 0.0;
    }
    started_ = true;
  } else {
    // z_d' = (delta'/delta) z_d + rate J z_d: scaling plus rotation; over [t_prev, t] the
    // rotation rate is held at the previous call's value and the radius taken exactly.
    const double ang = rate_prev_ * (t - t_prev_);
    const double ca = std::cos(ang);
    const double sa = std::sin(ang);
    const double r1 = ca * zd1_ - sa * zd2_;
    const double r2 = sa * zd1_ + ca * zd2_;
    const double nr = std::hypot(r1, r2);
    const double scale = nr > 0.0 ? delta / nr : 0.0;  // |z_d| = delta_d exactly
    zd1_ = r1 * scale;
    zd2_ = r2 * scale;
  }

  // ---- kinematic controller ----
  const double vd = ref.v;
  const double wd = ref.omega;
  const double cz1 = std::cos(z1);
  const double sz1 = std::sin(z1);
  const double f = 2.0 * (wd * z2 - vd * sz1);
  const double g = c.k1 * w + f;
  const double alpha = g / d2;
  const double omega1 = c.k2 + delta_dot / delta + w * alpha;
  // J z_d = [-zd2, zd1]
  const double uc1 = -alpha * zd2_ + omega1 * zd1_ - c.k2 * z1;
  const double uc2 = alpha * zd1_ + omega1 * zd2_ - c.k2 * z2;
  const double omega_r = wd + uc1;
  const double v_r = e * omega_r + uc2 + vd * cz1;

  // ---- the error's actual derivatives (from the estimated velocities) ----
  const double u1 = om - wd;                // z1'
  const double u2 = v - e * om - vd * cz1;  // z2'
  const double w_dot = u1 * z2 - u2 * z1 + f;
  const double e_dot = -vd * sz1 + om * z2;
  const double rate = alpha + w * omega1;
  const double zd1_dot = (delta_dot / delta) * zd1_ - rate * zd2_;
  const double zd2_dot = (delta_dot / delta) * zd2_ + rate * zd1_;
  const double f_dot = 2.0 * (ref.omega_dot * z2 + wd * u2 - ref.v_dot * sz1 - vd * cz1 * u1);
  const double g_dot = c.k1 * w_dot + f_dot;
  const double alpha_dot = g_dot / d2 - 2.0 * g * delta_dot / (d2 * delta);
  const double omega1_dot =
      (delta_ddot * delta - delta_dot * delta_dot) / d2 + w_dot * alpha + w * alpha_dot;
  const double uc1_dot =
      -alpha_dot * zd2_ - alpha * zd2_dot + omega1_dot * zd1_ + omega1 * zd1_dot - c.k2 * u1;
  const double uc2_dot =
      alpha_dot * zd1_ + alpha * zd1_dot + omega1_dot * zd2_ + omega1 * zd2_dot - c.k2 * u2;
  const double omega_r_dot = ref.omega_dot + uc1_dot;
  const double v_r_dot =
      e_dot * omega_r + e * omega_r_dot + uc2_dot + ref.v_dot * cz1 - vd * sz1 * u1;

  // ---- dynamic level: backstepping ----
  const double vt = v_r - v;
  const double omt = omega_r - om;
  const double zt1 = zd1_ - z1;
  const double zt2 = zd2_ - z2;
  const double q1 = w * z2 - zt1;  // q = w J^T z - z~,  J^T z = [z2, -z1]
  const double q2 = -w * z1 - zt2;
  const double tq1 = q2;  // T^T q,  T = T^T = [0 1; 1 -e]
  const double tq2 = q1 - e * q2;
  const double jz = p.yaw_inertia();
  const Resistive res = resistive_forces(p, v, om);
  const double fc = c.friction_compensation;
  const double force = p.m * v_r_dot + p.m * p.x_icr * om * om + fc * res.f_rx + c.k_v * vt - tq1;
  const double moment = jz * omega_r_dot - p.m * p.x_icr * om * v +
                        fc * (res.m_r - p.x_icr * res.f_ry) + c.k_omega * omt - tq2;

  // ---- motor level (static motor model, as fbl.cpp) ----
  const double tau_l = 0.5 * p.r * (force - moment / p.c);
  const double tau_r = 0.5 * p.r * (force + moment / p.c);
  const Motor4 wheel = wheel_angular_speeds(p, v, om);
  bool saturated = false;
  for (int k = 0; k < kWheels; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const double tau_k = 0.5 * (is_left(k) ? tau_l : tau_r);
    const double raw = (tau_k + motor_.b_m * wheel[ks]) / motor_.tau_max;
    saturated = saturated || std::abs(raw) > 1.0 || !std::isfinite(raw);
    out_.u[ks] = std::isfinite(raw) ? std::clamp(raw, -1.0, 1.0) : 0.0;
  }

  out_.saturated = saturated;
  out_.v_ref = v_r;
  out_.omega_ref = omega_r;
  out_.v_ref_dot = v_r_dot;
  out_.omega_ref_dot = omega_r_dot;
  out_.force = force;
  out_.moment = moment;
  out_.w = w;
  out_.z1 = z1;
  out_.z2 = z2;
  out_.zd1 = zd1_;
  out_.zd2 = zd2_;
  out_.delta = delta;
  out_.position_error = std::hypot(xt, yt);
  out_.lyapunov =
      0.5 * w * w + 0.5 * (zt1 * zt1 + zt2 * zt2) + 0.5 * (p.m * vt * vt + jz * omt * omt);
  out_.lyapunov_rate =
      -c.k1 * w * w - c.k2 * (zt1 * zt1 + zt2 * zt2) - c.k_v * vt * vt - c.k_omega * omt * omt;

  t_prev_ = t;
  rate_prev_ = rate;
  return out_;
}

}  // namespace marc::plant
