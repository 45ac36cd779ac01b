#pragma once
// Per-side encoder fusion (thesis eq. 6.21-6.25): a 1-state Kalman filter per side whose state
// is the side's wheel angular speed [rad/s] modelled as a random walk (Phi = 1, Q = sigma_Q^2),
// observed by the side's two encoders: z = H x + w, H = [1 1]^T, R = diag(sigma_R1^2, sigma_R2^2).
//
// The 2-measurement update is computed in information form, which is algebraically identical to
// K = P H^T (H P H^T + R)^-1, P+ = (I - K H) P:
//   P+ = 1 / (1/P- + 1/r1 + 1/r2),   x+ = x- + P+ ((z1 - x-)/r1 + (z2 - x-)/r2).
// A missing sample (rate, dropout) contributes nothing. A very large r excludes that encoder.

#include <array>

#include "marc/plant/params.hpp"

namespace marc::plant {

struct EncoderFilterConfig {
  /// Process noise sigma_Q^2 per step [(rad/s)^2]. 1.0: the rover's peak wheel acceleration is
  /// about 125 rad/s^2 (10 m/s^2 at stall) = 1.25 rad/s per step; see docs/plant.md.
  double q = 1.0;
  /// Measurement variances per encoder, thesis numbering order enc1..enc4 [(rad/s)^2]
  /// (Table 6.4: r_1l = r_2l = r_1r = r_2r = 2).
  std::array<double, kWheels> r{2.0, 2.0, 2.0, 2.0};
  double p0 = 1.0;     ///< initial variance [(rad/s)^2]
  double p_max = 1e8;  ///< cap on P so an unobserved side cannot overflow [(rad/s)^2]
};

/// One side (two encoders).
class SideEncoderFilter {
 public:
  void configure(double q, double r1, double r2, double p0, double p_max);
  void reset(double x0);
  /// Predict + update with the two encoder readings [rad/s]; invalid ones are skipped.
  void step(double z1, bool valid1, double z2, bool valid2);
  void set_r(int which, double r) { r_[static_cast<std::size_t>(which)] = r; }
  [[nodiscard]] double r(int which) const { return r_[static_cast<std::size_t>(which)]; }
  [[nodiscard]] double x() const { return x_; }  ///< wheel angular speed estimate [rad/s]
  [[nodiscard]] double p() const { return p_; }  ///< its variance [(rad/s)^2]

 private:
  double q_ = 1.0;
  std::array<double, 2> r_{2.0, 2.0};
  double p0_ = 1.0;
  double p_max_ = 1e8;
  double x_ = 0.0;
  double p_ = 1.0;
};

/// Both sides; output in body terms.
class EncoderFusion {
 public:
  explicit EncoderFusion(const EncoderFilterConfig& cfg = {});
  void reset();
  /// omega[k], valid[k]: encoder k = 0..3 (thesis 1..4; 0, 1 left; 2, 3 right).
  void step(const std::array<double, kWheels>& omega, const std::array<bool, kWheels>& valid);
  /// Sets the measurement variance of encoder k (0..3) [(rad/s)^2]; must be > 0.
  void set_r(int encoder, double r);
  [[nodiscard]] double r(int encoder) const;
  [[nodiscard]] const SideEncoderFilter& left() const { return left_; }
  [[nodiscard]] const SideEncoderFilter& right() const { return right_; }
  /// Side contact speeds v_L, v_R = r_wheel * omega_side [m/s] and their variances.
  [[nodiscard]] double v_left(double wheel_radius) const { return wheel_radius * left_.x(); }
  [[nodiscard]] double v_right(double wheel_radius) const { return wheel_radius * right_.x(); }
  [[nodiscard]] double var_left(double wheel_radius) const {
    return wheel_radius * wheel_radius * left_.p();
  }
  [[nodiscard]] double var_right(double wheel_radius) const {
    return wheel_radius * wheel_radius * right_.p();
  }

 private:
  EncoderFilterConfig cfg_;
  SideEncoderFilter left_;
  SideEncoderFilter right_;
};

}  // namespace marc::plant
