// Synthetic sensor streams for tuning and testing the monitor until the real plant is wired:
// a vehicle driving at ~2 m/s with slow speed/turn-rate variation, wheel speeds from the
// skid-steer kinematics (r = 0.08 m, c = 0.2 m), noisy encoders, GPS with Gauss-Markov error
// (tau = 37 s) plus white noise, INS with a slow random-walk drift plus white noise.
// Deterministic for a given seed. Not a plant model: no dynamics, no estimator.
#pragma once

#include <cstdint>

#include "marc/brains/monitor.hpp"
#include "marc/brains/rng.hpp"

namespace marc::brains {

struct SyntheticSensorConfig {
  double v_mean = 2.0;           // m/s
  double v_amp = 0.6;            // m/s, speed variation amplitude
  double v_period = 23.0;        // s
  double omega_amp = 0.3;        // rad/s
  double omega_period = 17.0;    // s
  double encoder_noise = 0.5;    // rad/s white
  double encoder_bias = 0.2;     // rad/s random constant (eq. 6.19)
  double gps_white = 0.3;        // m
  double gps_gm_sigma = 0.5;     // m, Gauss-Markov steady-state std
  double gps_tau = 37.0;         // s
  double ins_white = 0.1;        // m
  double ins_walk = 0.002;       // m per sqrt(step)
  double heading_noise = 0.01;   // rad
  double tracking_noise = 0.05;  // m/s and rad/s white tracking error
  double ts = 0.01;              // s
};

class SyntheticSensors {
 public:
  explicit SyntheticSensors(std::uint64_t seed, const SyntheticSensorConfig& cfg = {});
  MonitorSample next();
  std::uint64_t step() const { return step_; }

  // Faults applied to subsequent samples.
  int dead_encoder = -1;       // 0..3: that encoder reads 0
  bool dead_gps = false;       // GPS reads 0 0 0
  bool dead_ins = false;       // INS reads 0 0 0 0
  double tracking_gain = 1.0;  // multiplies the tracking errors (unmodelled fault: e.g. 20)

 private:
  SyntheticSensorConfig cfg_;
  Rng rng_;
  std::uint64_t step_ = 0;
  double x_ = 0, y_ = 0, th_ = 0;
  double gps_gm_[3]{};
  double ins_drift_[3]{};
  double enc_bias_[4]{};
};

}  // namespace marc::brains
