#pragma once
// GPS and INS error models (thesis §6.2.1, §6.2.2, Table 6.4), shared by the sensor simulation
// (truth) and the integrated EKF (model). Both use the same discrete transition and process
// noise, so the filter is matched to the simulated sensors.
//
// GPS (eq. 6.15): exponentially correlated (first-order Gauss-Markov) position error
//   d/dt [dp_N, dp_E, dp_D] = -diag(1/tau_hor, 1/tau_hor, 1/tau_ver) [dp] + w.
//
// INS: "random-walk tilt" model. Eq. 6.18 is missing from the thesis text; reconstructed from
// Grewal, Weill & Andrews (2007), ch. on INS error models (horizontal Schuler loop with Coriolis
// coupling, tilts driven only by white noise, unstable vertical channel). State order
// [dp_N, dp_E, dv_N, dv_E, rho_N, rho_E, dp_D, dv_D]:
//   dp_N' = dv_N
//   dp_E' = dv_E
//   dv_N' = -W_s^2 dp_N - 2 W_e s dv_E + g rho_E
//   dv_E' = -W_s^2 dp_E + 2 W_e s dv_N - g rho_N
//   rho_N' = w_N,  rho_E' = w_E                      (random-walk tilt)
//   dp_D' = dv_D
//   dv_D' = 2 W_s^2 dp_D                              (vertical channel, unstable)
// W_s = 0.00124 rad/s (Schuler), W_e = 7.3e-5 rad/s (Earth rate), s = sin(latitude),
// g = 9.8 m/s^2. Signs of the tilt and Coriolis couplings follow the NED error equations
// dv' = f x psi - 2 W_ie x dv with f = [0, 0, -g]. See docs/plant.md.

#include <Eigen/Core>
#include <array>

namespace marc::plant {

using Vector3 = Eigen::Vector3d;
using Matrix8 = Eigen::Matrix<double, 8, 8>;

/// GPS Gauss-Markov position error; Table 6.4 values. q_step is the discrete process noise
/// variance per base step T_s = 0.01 s (scaled linearly with dt for other sample periods).
struct GpsErrorModel {
  double tau_hor = 37.0;                                 ///< horizontal correlation time [s]
  double tau_ver = 32.0;                                 ///< vertical correlation time [s]
  std::array<double, 3> q_step{0.0520, 0.0425, 0.0012};  ///< [m^2] per T_s, order N, E, D
  std::array<double, 3> p0{101.435, 82.863, 2.355};      ///< initial variance [m^2], N, E, D
};

/// INS error model (reconstructed, see above); Table 6.4 values for q and P0.
struct InsErrorModel {
  double schuler = 0.00124;    ///< Schuler frequency W_s [rad/s]
  double earth_rate = 7.3e-5;  ///< Earth rotation rate W_e [rad/s]
  double g = 9.8;              ///< [m/s^2]
  double latitude = 0.8884;    ///< [rad] (50.9 deg N, Southampton); enters as s = sin(lat)
  /// Discrete process noise variance per T_s, INS state order (see header comment).
  std::array<double, 8> q_step{0, 0, 0, 0, 4.558e-16, 4.558e-16, 0, 0};
  /// Initial variance (Table 6.4 p_1ins..p_8ins): only dp_D is uncertain (1 m^2).
  std::array<double, 8> p0{0, 0, 0, 0, 0, 0, 1, 0};
};

/// Continuous-time dynamic coefficient matrix F of the INS error model.
[[nodiscard]] Matrix8 ins_dynamics(const InsErrorModel& m);
/// Phi_ins = exp(F dt) (scaling and squaring of a Taylor series; exact to round-off for the
/// small |F dt| here).
[[nodiscard]] Matrix8 ins_transition(const InsErrorModel& m, double dt);
/// Phi_gps = exp(-dt diag(1/tau)) as its diagonal (N, E, D) (eq. 6.27).
[[nodiscard]] Vector3 gps_transition(const GpsErrorModel& m, double dt);

/// Matrix exponential of a small fixed-size matrix (scaling and squaring, 20-term Taylor).
[[nodiscard]] Matrix8 expm8(const Matrix8& a);

}  // namespace marc::plant
