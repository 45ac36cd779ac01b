#include "marc/plant/ekf.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace marc::plant {

namespace {
// `what` is a literal: set_gps_r/set_ins_r run at run time and must not build strings on success.
void check_var(double v, const char* what, bool strictly_positive) {
  const bool ok = strictly_positive ? (v > 0.0) : (v >= 0.0);  // false for NaN
  if (!ok) {
    throw std::invalid_argument(std::string("EKF config: ") + what + " must be " +
                                (strictly_positive ? "> 0" : ">= 0") + ", got " +
                                std::to_string(v));
  }
}
}  // namespace

IntegratedEkf::IntegratedEkf(const EkfConfig& cfg) : cfg_(cfg) {
  check_var(cfg.ts, "ts", true);
  for (int i = 0; i < 5; ++i) {
    check_var(cfg.p0_rov[static_cast<std::size_t>(i)], "p0_rov", false);
    check_var(cfg.q_rov[static_cast<std::size_t>(i)], "q_rov", false);
    p0_diag_[i] = cfg.p0_rov[static_cast<std::size_t>(i)];
    q_diag_[i] = cfg.q_rov[static_cast<std::size_t>(i)];
  }
  const double scale = cfg.ts / kTs;  // table q values are per T_s = 0.01 s
  for (int i = 0; i < 3; ++i) {
    check_var(cfg.gps.p0[static_cast<std::size_t>(i)], "gps.p0", false);
    check_var(cfg.gps.q_step[static_cast<std::size_t>(i)], "gps.q_step", false);
    check_var(cfg.r_gps[static_cast<std::size_t>(i)], "r_gps", true);
    p0_diag_[5 + i] = cfg.gps.p0[static_cast<std::size_t>(i)];
    q_diag_[5 + i] = cfg.gps.q_step[static_cast<std::size_t>(i)] * scale;
    r_gps_[i] = cfg.r_gps[static_cast<std::size_t>(i)];
  }
  for (int i = 0; i < 8; ++i) {
    check_var(cfg.ins.p0[static_cast<std::size_t>(i)], "ins.p0", false);
    check_var(cfg.ins.q_step[static_cast<std::size_t>(i)], "ins.q_step", false);
    p0_diag_[8 + i] = cfg.ins.p0[static_cast<std::size_t>(i)];
    q_diag_[8 + i] = cfg.ins.q_step[static_cast<std::size_t>(i)] * scale;
  }
  for (int i = 0; i < 4; ++i) {
    check_var(cfg.r_ins[static_cast<std::size_t>(i)], "r_ins", true);
    r_ins_[i] = cfg.r_ins[static_cast<std::size_t>(i)];
  }
  gps_phi_ = gps_transition(cfg.gps, cfg.ts);
  ins_phi_ = ins_transition(cfg.ins, cfg.ts);
  // predict() relies on Phi_ins = blockdiag(6x6 horizontal, 2x2 vertical).
  if (ins_phi_.block<6, 2>(0, 6).cwiseAbs().maxCoeff() != 0.0 ||
      ins_phi_.block<2, 6>(6, 0).cwiseAbs().maxCoeff() != 0.0) {
    throw std::logic_error(
        "EKF: INS transition couples horizontal and vertical channels; "
        "predict() assumes they are decoupled");
  }
  reset(RoverVector::Zero());
}

void IntegratedEkf::reset(const RoverVector& x0) {
  x_.setZero();
  x_.head<5>() = x0;
  p_ = p0_diag_.asDiagonal();
}

void IntegratedEkf::set_gps_r(const Vector3& r) {
  for (int i = 0; i < 3; ++i) {
    check_var(r[i], "gps R", true);
  }
  r_gps_ = r;
}

void IntegratedEkf::set_ins_r(const Eigen::Vector4d& r) {
  for (int i = 0; i < 4; ++i) {
    check_var(r[i], "ins R", true);
  }
  r_ins_ = r;
}

RoverVector IntegratedEkf::rover_model(const RoverVector& x, const Motor4& u) const {
  static constexpr Motor4 kUnit{1.0, 1.0, 1.0, 1.0};
  RoverVector next = x + cfg_.ts * rover_derivative_motors(cfg_.rover, cfg_.motor, x, u, kUnit);
  return next;
}

// xdot = f(x, u) with tau_k = tau_max u_k - b_m omega_k (nominal gains):
//   tau_L + tau_R = tau_max (u1+u2+u3+u4) - 4 b_m v_x / r
//   tau_R - tau_L = tau_max (u3+u4-u1-u2) - 4 b_m c w / r
// so d(v_x')/d v_x gets -4 b_m / (m r^2) and d(w')/d w gets -4 b_m c^2 / (J r^2).
Matrix5 IntegratedEkf::rover_jacobian(const RoverVector& x, const Motor4& /*u*/) const {
  const RoverParams& p = cfg_.rover;
  const double bm = cfg_.motor.b_m;
  const double th = x[kTheta];
  const double vx = x[kVx];
  const double w = x[kOmega];
  const double ct = std::cos(th);
  const double st = std::sin(th);
  const ResistiveJacobian rj = resistive_jacobian(p, vx, w);
  const double jy = p.yaw_inertia();
  Matrix5 a = Matrix5::Zero();
  a(kX, kTheta) = -vx * st + p.x_icr * w * ct;
  a(kX, kVx) = ct;
  a(kX, kOmega) = p.x_icr * st;
  a(kY, kTheta) = vx * ct + p.x_icr * w * st;
  a(kY, kVx) = st;
  a(kY, kOmega) = -p.x_icr * ct;
  a(kTheta, kOmega) = 1.0;
  a(kVx, kVx) = (-rj.drx_dvx - 4.0 * bm / (p.r * p.r)) / p.m;
  a(kVx, kOmega) = (-2.0 * p.m * p.x_icr * w - rj.drx_dw) / p.m;
  a(kOmega, kVx) = (p.m * p.x_icr * w - rj.dry_dvx) / jy;
  a(kOmega, kOmega) = (p.m * p.x_icr * vx - rj.dry_dw - 4.0 * bm * p.c * p.c / (p.r * p.r)) / jy;
  return Matrix5::Identity() + cfg_.ts * a;
}

EkfMatrix IntegratedEkf::transition_jacobian(const EkfVector& x, const Motor4& u) const {
  EkfMatrix f = EkfMatrix::Zero();
  f.topLeftCorner<5, 5>() = rover_jacobian(x.head<5>(), u);
  f.block<3, 3>(5, 5) = gps_phi_.asDiagonal();
  f.bottomRightCorner<8, 8>() = ins_phi_;
  return f;
}

MeasVector IntegratedEkf::measurement(const EkfVector& x) {
  MeasVector z;
  z << x[0] + x[6], x[1] + x[5], -x[7], x[0] + x[9], x[1] + x[8], -x[14], x[2], x[3], x[4];
  return z;
}

MeasJacobian IntegratedEkf::measurement_jacobian() {
  MeasJacobian h = MeasJacobian::Zero();
  h(0, 0) = 1.0;
  h(0, 6) = 1.0;
  h(1, 1) = 1.0;
  h(1, 5) = 1.0;
  h(2, 7) = -1.0;
  h(3, 0) = 1.0;
  h(3, 9) = 1.0;
  h(4, 1) = 1.0;
  h(4, 8) = 1.0;
  h(5, 14) = -1.0;
  h(6, 2) = 1.0;
  h(7, 3) = 1.0;
  h(8, 4) = 1.0;
  return h;
}

void IntegratedEkf::predict(const Motor4& u) {
  // Jacobian at the prior estimate, then the nonlinear state prediction.
  const Matrix5 phi_rov = rover_jacobian(x_.head<5>(), u);
  x_.head<5>() = rover_model(x_.head<5>(), u);
  x_[kTheta] = wrap_angle(x_[kTheta]);
  x_.segment<3>(5) = gps_phi_.cwiseProduct(x_.segment<3>(5));
  const Eigen::Matrix<double, 8, 1> xi = ins_phi_ * x_.tail<8>();
  x_.tail<8>() = xi;

  // P = Phi P Phi^T + Q exploiting the block-diagonal Phi (rover 5x5, GPS diagonal, INS
  // horizontal 6x6 + vertical 2x2). Coefficient-based (lazy) products: for these small fixed
  // sizes they beat Eigen's blocked GEMM path.
  const Eigen::Matrix<double, 6, 6> ih = ins_phi_.topLeftCorner<6, 6>();
  const Eigen::Matrix2d iv = ins_phi_.bottomRightCorner<2, 2>();
  tmp_.topRows<5>() = phi_rov.lazyProduct(p_.topRows<5>());
  tmp_.middleRows<3>(5) = gps_phi_.asDiagonal() * p_.middleRows<3>(5);
  tmp_.middleRows<6>(8) = ih.lazyProduct(p_.middleRows<6>(8));
  tmp_.bottomRows<2>() = iv.lazyProduct(p_.bottomRows<2>());
  p_.leftCols<5>() = tmp_.leftCols<5>().lazyProduct(phi_rov.transpose());
  p_.middleCols<3>(5) = tmp_.middleCols<3>(5) * gps_phi_.asDiagonal();
  p_.middleCols<6>(8) = tmp_.middleCols<6>(8).lazyProduct(ih.transpose());
  p_.rightCols<2>() = tmp_.rightCols<2>().lazyProduct(iv.transpose());
  p_.diagonal() += q_diag_;
}

void IntegratedEkf::scalar_update(int i0, double c0, int i1, double c1, double innovation,
                                  double r) {
  // ph = P h^T for the sparse row h (entries c0 at i0, c1 at i1; i1 < 0: absent).
  EkfVector ph = c0 * p_.col(i0);
  if (i1 >= 0) {
    ph += c1 * p_.col(i1);
  }
  const double s = c0 * ph[i0] + (i1 >= 0 ? c1 * ph[i1] : 0.0) + r;
  if (!(s > 0.0)) {
    return;  // cannot happen with r > 0 and P PSD; guards against round-off
  }
  const double inv_s = 1.0 / s;
  x_.noalias() += (innovation * inv_s) * ph;
  p_.noalias() -= (inv_s * ph) * ph.transpose();
}

void IntegratedEkf::update(const EkfMeasurement& z) {
  if (z.gps_valid) {
    scalar_update(0, 1.0, 6, 1.0, z.gps[0] - (x_[0] + x_[6]), r_gps_[0]);
    scalar_update(1, 1.0, 5, 1.0, z.gps[1] - (x_[1] + x_[5]), r_gps_[1]);
    scalar_update(7, -1.0, -1, 0.0, z.gps[2] - (-x_[7]), r_gps_[2]);
  }
  if (z.ins_valid) {
    scalar_update(0, 1.0, 9, 1.0, z.ins[0] - (x_[0] + x_[9]), r_ins_[0]);
    scalar_update(1, 1.0, 8, 1.0, z.ins[1] - (x_[1] + x_[8]), r_ins_[1]);
    scalar_update(14, -1.0, -1, 0.0, z.ins[2] - (-x_[14]), r_ins_[2]);
    scalar_update(2, 1.0, -1, 0.0, wrap_angle(z.ins_heading - x_[2]), r_ins_[3]);
  }
  if (z.enc_valid) {
    const double c = cfg_.rover.c;
    scalar_update(3, 1.0, 4, -c, z.v_left - (x_[3] - c * x_[4]), z.var_left);
    scalar_update(3, 1.0, 4, c, z.v_right - (x_[3] + c * x_[4]), z.var_right);
  }
  x_[kTheta] = wrap_angle(x_[kTheta]);
  // Keep P exactly symmetric against round-off.
  tmp_ = 0.5 * (p_ + p_.transpose());
  p_ = tmp_;
}

}  // namespace marc::plant
