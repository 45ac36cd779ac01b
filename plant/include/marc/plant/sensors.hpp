#pragma once
// Sensor simulation (thesis §6.2): 4 wheel encoders, GPS, INS; each module with its own seeded
// RNG streams, configurable rate, and the fault effects of faults.hpp.
//
// Frames: ENU world frame, X east, Y north, Z up; heading theta from east, CCW.
// - Encoder k: z = omega_k + b_k + w, omega_k the true wheel angular speed [rad/s], b_k a random
//   constant drawn once per run from N(0, bias_std^2) (default 0, i.e. the thesis's "scalar random
//   constant" is the measured speed itself, eq. 6.19-6.20), w ~ N(0, noise_var).
// - GPS: z = [X + dp_E, Y + dp_N, 0 - dp_D] + v, dp Gauss-Markov (eq. 6.15), v ~ N(0, white_var).
// - INS: z = [X + dp_E, Y + dp_N, 0 - dp_D, theta + v_h] + v, dp from the INS error model
//   (error_models.hpp); the heading error is white (the 16-state filter has no azimuth state).

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <random>

#include "marc/plant/error_models.hpp"
#include "marc/plant/faults.hpp"
#include "marc/plant/rover.hpp"

namespace marc::plant {

struct EncoderConfig {
  double noise_var = 2.0;  ///< white-noise variance [(rad/s)^2] (Table 6.4 encoder r = 2)
  double bias_std = 0.0;   ///< std of the per-run random constant offset [rad/s]
  double rate_hz = kRateHz;
};

struct GpsConfig {
  GpsErrorModel error;
  double white_var = 0.1;  ///< white position noise variance [m^2] (Table 6.4 r_gps)
  double rate_hz = kRateHz;
};

struct InsConfig {
  InsErrorModel error;
  double white_pos_var = 0.01;  ///< [m^2] (Table 6.4 r_ins)
  double heading_var = 0.01;    ///< [rad^2] (Table 6.4 r_4ins)
  double rate_hz = kRateHz;
};

struct SensorConfig {
  std::array<EncoderConfig, kWheels> encoders{};
  GpsConfig gps{};
  InsConfig ins{};
  std::uint64_t seed = 1;  ///< scenario seed; module i uses a stream derived from (seed, i)
};

struct EncoderSample {
  double omega = 0.0;  ///< wheel angular speed [rad/s]
  bool valid = false;  ///< false: no sample this step (rate or dropout)
};
struct GpsSample {
  Vector3 enu = Vector3::Zero();  ///< [m] east, north, up
  bool valid = false;
};
struct InsSample {
  Vector3 enu = Vector3::Zero();  ///< [m]
  double heading = 0.0;           ///< [rad], wrapped
  bool valid = false;
};

/// Everything the sensors produced at one control step.
struct SensorFrame {
  std::int64_t step = 0;
  std::array<EncoderSample, kWheels> enc{};
  GpsSample gps{};
  InsSample ins{};
};

/// Derives a 64-bit stream seed from (scenario seed, stream index) (splitmix64 finalizer).
[[nodiscard]] std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t index);

/// The sensor suite. Truth error states (GPS/INS) advance every base step T_s; samples are
/// produced at each module's rate. No allocation after construction.
class SensorSuite {
 public:
  /// Throws std::invalid_argument if a rate does not divide 100 Hz or a variance is negative.
  explicit SensorSuite(const SensorConfig& cfg);

  /// Re-draws initial error states and biases from the seed (deterministic).
  void reset();
  /// reset() with a new scenario seed (no allocation).
  void reset(std::uint64_t seed) {
    cfg_.seed = seed;
    reset();
  }

  /// Advances the error states by T_s and produces the samples for `step` from the true rover
  /// state, applying the active sensor faults.
  void sample(std::int64_t step, const RoverParams& rp, const RoverVector& truth,
              const ActiveFaults& faults, SensorFrame& out);

  [[nodiscard]] const SensorConfig& config() const { return cfg_; }
  /// Current truth of the error states (for consistency tests): GPS [N, E, D], INS 8 states.
  [[nodiscard]] const Vector3& gps_error() const { return gps_err_; }
  [[nodiscard]] const Eigen::Matrix<double, 8, 1>& ins_error() const { return ins_err_; }
  [[nodiscard]] const std::array<double, kWheels>& encoder_bias() const { return enc_bias_; }

 private:
  using Rng = std::mt19937_64;
  /// Standard normal from the raw 64-bit stream (Marsaglia polar method, no cached second
  /// value, so each stream is independent and results do not depend on the C++ library).
  static double normal(Rng& rng);
  template <int N>
  void apply_faults(const SensorFaultState& f, Rng& burst, double* values, double* last,
                    bool& valid);

  SensorConfig cfg_;
  std::array<int, kSensorModules> period_{};
  // streams 0..3 encoders, 4 gps, 5 ins; 100 + i: the fault-noise (burst) stream of module i
  std::array<Rng, kSensorModules> rng_{};
  std::array<Rng, kSensorModules> burst_rng_{};
  std::array<double, kWheels> enc_bias_{};
  // Standard deviations, square roots of the configured variances (taken once, not per step).
  std::array<double, kWheels> enc_sd_{};
  double gps_white_sd_ = 0.0;
  double ins_pos_sd_ = 0.0;
  double ins_heading_sd_ = 0.0;
  Vector3 gps_phi_ = Vector3::Ones();
  Vector3 gps_q_sd_ = Vector3::Zero();
  Vector3 gps_err_ = Vector3::Zero();
  Matrix8 ins_phi_ = Matrix8::Identity();
  Eigen::Matrix<double, 8, 1> ins_q_sd_ = Eigen::Matrix<double, 8, 1>::Zero();
  Eigen::Matrix<double, 8, 1> ins_err_ = Eigen::Matrix<double, 8, 1>::Zero();
  // Last output of each module (for the stuck fault): enc 1 value each, gps 3, ins 4.
  std::array<std::array<double, 4>, kSensorModules> last_{};
};

}  // namespace marc::plant
