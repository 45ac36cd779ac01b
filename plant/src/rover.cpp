#include "marc/plant/rover.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace marc::plant {

Motor4 wheel_longitudinal_speeds(const RoverParams& p, double vx, double omega) {
  const double vl = vx - p.c * omega;
  const double vr = vx + p.c * omega;
  return {vl, vl, vr, vr};
}

Motor4 wheel_angular_speeds(const RoverParams& p, double vx, double omega) {
  Motor4 w = wheel_longitudinal_speeds(p, vx, omega);
  for (double& x : w) {
    x /= p.r;
  }
  return w;
}

// Per wheel i with body position (x_i, y_i): (-a, +c) RL, (b, +c) FL, (b, -c) FR, (-a, -c) RR.
// Longitudinal friction F_si = mu_s N_i s(v_ix), lateral F_li = mu_l N_i s(v_iy) with
// v_iy = (x_i - x_ICR) w. The force on the body is -(F_si, F_li) at (x_i, y_i); its resisting
// moment is x_i F_li - y_i F_si, giving
//   M_r = b (F_l2 + F_l3) - a (F_l1 + F_l4) + c (F_s3 + F_s4 - F_s1 - F_s2).
Resistive resistive_forces(const RoverParams& p, double vx, double omega) {
  const double nr = p.normal_rear();
  const double nf = p.normal_front();
  const double k = p.friction_k;
  const double sl = smooth_sign(vx - p.c * omega, k);
  const double sr = smooth_sign(vx + p.c * omega, k);
  const double sf = smooth_sign((p.b - p.x_icr) * omega, k);   // front lateral
  const double sb = smooth_sign((-p.a - p.x_icr) * omega, k);  // rear (back) lateral
  Resistive out;
  // Left wheels: RL (rear), FL (front); right wheels: FR (front), RR (rear).
  const double fs_left = p.mu_s * (nr + nf) * sl;
  const double fs_right = p.mu_s * (nf + nr) * sr;
  const double fl_front = p.mu_l * 2.0 * nf * sf;  // F_l2 + F_l3
  const double fl_rear = p.mu_l * 2.0 * nr * sb;   // F_l1 + F_l4
  out.f_rx = fs_left + fs_right;
  out.f_ry = fl_front + fl_rear;
  out.m_r = p.b * fl_front - p.a * fl_rear + p.c * (fs_right - fs_left);
  return out;
}

ResistiveJacobian resistive_jacobian(const RoverParams& p, double vx, double omega) {
  const double nr = p.normal_rear();
  const double nf = p.normal_front();
  const double k = p.friction_k;
  const double dl = smooth_sign_deriv(vx - p.c * omega, k);
  const double dr = smooth_sign_deriv(vx + p.c * omega, k);
  const double lf = p.b - p.x_icr;
  const double lb = -p.a - p.x_icr;
  const double df = smooth_sign_deriv(lf * omega, k);
  const double db = smooth_sign_deriv(lb * omega, k);
  const double ks = p.mu_s * (nr + nf);
  // F_rx = ks (s_l + s_r)
  ResistiveJacobian j;
  j.drx_dvx = ks * (dl + dr);
  j.drx_dw = ks * p.c * (dr - dl);
  // ry = M_r - x_ICR F_ry = (b - x_ICR) F_front + (-a - x_ICR) F_rear + c ks (s_r - s_l)
  const double kf = p.mu_l * 2.0 * nf;
  const double kb = p.mu_l * 2.0 * nr;
  j.dry_dvx = p.c * ks * (dr - dl);
  j.dry_dw = lf * kf * df * lf + lb * kb * db * lb + p.c * ks * p.c * (dr + dl);
  return j;
}

Motor4 motor_torques(const RoverParams& p, const MotorParams& mp, double vx, double omega,
                     const Motor4& u, const Motor4& gain) {
  const Motor4 w = wheel_angular_speeds(p, vx, omega);
  Motor4 tau{};
  for (int k = 0; k < kWheels; ++k) {
    tau[k] = gain[k] * (mp.tau_max * u[k] - mp.b_m * w[k]);
  }
  return tau;
}

RoverVector rover_derivative(const RoverParams& p, const RoverVector& s, double tau_left,
                             double tau_right) {
  const double th = s[kTheta];
  const double vx = s[kVx];
  const double w = s[kOmega];
  const double ct = std::cos(th);
  const double st = std::sin(th);
  const Resistive res = resistive_forces(p, vx, w);
  RoverVector d;
  d[kX] = vx * ct + p.x_icr * w * st;
  d[kY] = vx * st - p.x_icr * w * ct;
  d[kTheta] = w;
  d[kVx] = (-p.m * p.x_icr * w * w - res.f_rx + (tau_left + tau_right) / p.r) / p.m;
  d[kOmega] = (p.m * p.x_icr * w * vx - (res.m_r - p.x_icr * res.f_ry) +
               p.c * (tau_right - tau_left) / p.r) /
              p.yaw_inertia();
  return d;
}

RoverVector rover_derivative_motors(const RoverParams& p, const MotorParams& mp,
                                    const RoverVector& s, const Motor4& u, const Motor4& gain) {
  const Motor4 tau = motor_torques(p, mp, s[kVx], s[kOmega], u, gain);
  return rover_derivative(p, s, tau[0] + tau[1], tau[2] + tau[3]);
}

namespace {
void require_positive(double v, const char* name) {
  if (!(v > 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("marc::plant::Rover: parameter '") + name +
                                "' must be finite and > 0, got " + std::to_string(v));
  }
}
}  // namespace

Rover::Rover(const RoverParams& params, const MotorParams& motor, int substeps)
    : params_(params), motor_(motor), substeps_(substeps) {
  if (substeps < 1) {
    throw std::invalid_argument("marc::plant::Rover: substeps must be >= 1, got " +
                                std::to_string(substeps));
  }
  require_positive(params.r, "r");
  require_positive(params.a, "a");
  require_positive(params.b, "b");
  require_positive(params.c, "c");
  require_positive(params.m, "m");
  require_positive(params.inertia, "inertia");
  require_positive(params.g, "g");
  require_positive(params.friction_k, "friction_k");
  require_positive(motor.tau_max, "tau_max");
  if (!(motor.b_m >= 0.0) || params.mu_s < 0.0 || params.mu_l < 0.0) {
    throw std::invalid_argument("marc::plant::Rover: b_m, mu_s, mu_l must be >= 0");
  }
}

void Rover::reset(const RoverVector& state) { state_ = state; }

Motor4 Rover::wheel_speeds() const {
  return wheel_angular_speeds(params_, state_[kVx], state_[kOmega]);
}

void Rover::step(const Motor4& u, const Motor4& gain, double dt) {
  last_torques_ = motor_torques(params_, motor_, state_[kVx], state_[kOmega], u, gain);
  const double h = dt / substeps_;
  RoverVector s = state_;
  for (int i = 0; i < substeps_; ++i) {
    const RoverVector k1 = rover_derivative_motors(params_, motor_, s, u, gain);
    const RoverVector k2 = rover_derivative_motors(params_, motor_, s + 0.5 * h * k1, u, gain);
    const RoverVector k3 = rover_derivative_motors(params_, motor_, s + 0.5 * h * k2, u, gain);
    const RoverVector k4 = rover_derivative_motors(params_, motor_, s + h * k3, u, gain);
    s += (h / 6.0) * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
  }
  s[kTheta] = wrap_angle(s[kTheta]);
  state_ = s;
}

}  // namespace marc::plant
