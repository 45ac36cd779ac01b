#pragma once
// 16-state integrated extended Kalman filter (thesis §6.2.4, Tables 6.1, 6.2, 6.4).
//
// State (Table 6.2, 0-based): 0 X, 1 Y, 2 theta, 3 v_x, 4 omega | 5 dp_gpsN, 6 dp_gpsE,
// 7 dp_gpsD | 8 dp_insN, 9 dp_insE, 10 dv_insN, 11 dv_insE, 12 rho_insN, 13 rho_insE,
// 14 dp_insD, 15 dv_insD.
//
// Model: rover block discretized by Euler (eq. 6.29) with the SPEC §2 dynamics and the nominal
// motor model driven by the commanded normalized actions u; its Jacobian
// Phi_rov = I + T_s df/dx is derived analytically (eq. 6.32 has typos); GPS and INS blocks use
// the exact transitions of error_models.hpp. Phi, P0, Q block-diagonal (eq. 6.26, 6.33, 6.35).
//
// Measurement (SPEC erratum, 9 outputs):
//   z = [gps_E, gps_N, gps_U, ins_E, ins_N, ins_U, ins_heading, v_x, omega]
//   h = [X + dp_gpsE, Y + dp_gpsN, -dp_gpsD, X + dp_insE, Y + dp_insN, -dp_insD, theta, v_x, w]
// R = diag(r_gps x3, r_ins x4) for GPS/INS; for (v_x, omega) the covariance comes from the
// encoder filters: v_x = (v_L + v_R)/2, omega = (v_R - v_L)/(2c) with independent v_L, v_R.
// Because this pair's covariance is not diagonal when the sides differ, the update uses the
// equivalent decorrelated pair (v_L = v_x - c omega, v_R = v_x + c omega); a Kalman update is
// invariant to an invertible linear transform of z, so this is the same estimate.
// Updates are sequential scalar updates (R diagonal after that transform), skipping absent
// measurements. Exclusion = very large R (planner reconfiguration, §6.4.2.2).

#include <Eigen/Core>
#include <array>

#include "marc/plant/error_models.hpp"
#include "marc/plant/rover.hpp"

namespace marc::plant {

inline constexpr int kEkfStates = 16;
inline constexpr int kEkfMeasurements = 9;
using EkfVector = Eigen::Matrix<double, kEkfStates, 1>;
using EkfMatrix = Eigen::Matrix<double, kEkfStates, kEkfStates>;
using Matrix5 = Eigen::Matrix<double, 5, 5>;
using MeasVector = Eigen::Matrix<double, kEkfMeasurements, 1>;
using MeasJacobian = Eigen::Matrix<double, kEkfMeasurements, kEkfStates>;

struct EkfConfig {
  RoverParams rover{};
  MotorParams motor{};
  GpsErrorModel gps{};
  InsErrorModel ins{};
  std::array<double, 5> p0_rov{0.001, 0.001, 0.001, 0.001, 0.001};
  std::array<double, 5> q_rov{2.0, 2.0, 0.001, 2.0, 0.001};  ///< per step, Table 6.4
  std::array<double, 3> r_gps{0.1, 0.1, 0.1};                ///< [m^2]
  std::array<double, 4> r_ins{0.01, 0.01, 0.01, 0.01};       ///< [m^2, m^2, m^2, rad^2]
  double ts = kTs;
};

/// One step's measurements (absent ones flagged invalid).
struct EkfMeasurement {
  Vector3 gps = Vector3::Zero();  ///< ENU [m]
  bool gps_valid = false;
  Vector3 ins = Vector3::Zero();  ///< ENU [m]
  double ins_heading = 0.0;       ///< [rad]
  bool ins_valid = false;
  double v_left = 0.0, v_right = 0.0;      ///< encoder-filter side speeds [m/s]
  double var_left = 1.0, var_right = 1.0;  ///< their variances [(m/s)^2]
  bool enc_valid = false;
};

class IntegratedEkf {
 public:
  /// Throws std::invalid_argument for negative variances or non-positive ts.
  explicit IntegratedEkf(const EkfConfig& cfg = {});

  /// x0: initial rover state; error states start at 0 with P0 from the config.
  void reset(const RoverVector& x0);
  /// Time update with the commanded normalized motor actions u (held over T_s).
  void predict(const Motor4& u);
  /// Measurement update.
  void update(const EkfMeasurement& z);

  /// Module R settings [m^2 / rad^2]; values must be > 0 (very large = excluded).
  void set_gps_r(const Vector3& r);
  void set_ins_r(const Eigen::Vector4d& r);
  [[nodiscard]] Vector3 gps_r() const { return r_gps_; }
  [[nodiscard]] Eigen::Vector4d ins_r() const { return r_ins_; }

  [[nodiscard]] const EkfVector& x() const { return x_; }
  [[nodiscard]] const EkfMatrix& P() const { return p_; }
  [[nodiscard]] RoverVector rover() const { return x_.head<5>(); }
  [[nodiscard]] const EkfConfig& config() const { return cfg_; }

  // ---- model pieces, public for tests (finite-difference checks) ----
  /// Euler step of the rover block f(x, u) = x + T_s xdot(x, u).
  [[nodiscard]] RoverVector rover_model(const RoverVector& x, const Motor4& u) const;
  /// d f / d x of rover_model (analytic).
  [[nodiscard]] Matrix5 rover_jacobian(const RoverVector& x, const Motor4& u) const;
  /// Full 16-state transition Jacobian at x.
  [[nodiscard]] EkfMatrix transition_jacobian(const EkfVector& x, const Motor4& u) const;
  /// h(x) and H (constant).
  [[nodiscard]] static MeasVector measurement(const EkfVector& x);
  [[nodiscard]] static MeasJacobian measurement_jacobian();

 private:
  void scalar_update(int i0, double c0, int i1, double c1, double innovation, double r);

  EkfConfig cfg_;
  Vector3 gps_phi_;
  Matrix8 ins_phi_;
  EkfVector q_diag_;
  EkfVector p0_diag_;
  Vector3 r_gps_;
  Eigen::Vector4d r_ins_;
  EkfVector x_ = EkfVector::Zero();
  EkfMatrix p_ = EkfMatrix::Zero();
  EkfMatrix tmp_ = EkfMatrix::Zero();
};

}  // namespace marc::plant
