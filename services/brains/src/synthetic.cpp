#include "marc/brains/synthetic.hpp"

#include <cmath>

namespace marc::brains {

SyntheticSensors::SyntheticSensors(std::uint64_t seed, const SyntheticSensorConfig& cfg) : cfg_(cfg), rng_(seed) {
  for (double& b : enc_bias_) b = rng_.gaussian(0.0, cfg_.encoder_bias);
  for (double& g : gps_gm_) g = rng_.gaussian(0.0, cfg_.gps_gm_sigma);
  th_ = rng_.uniform(-3.0, 3.0);
}

MonitorSample SyntheticSensors::next() {
  constexpr double kTwoPi = 6.283185307179586;
  constexpr double kR = 0.08;
  constexpr double kC = 0.2;
  const double t = static_cast<double>(step_) * cfg_.ts;
  const double v = cfg_.v_mean + cfg_.v_amp * std::sin(kTwoPi * t / cfg_.v_period);
  const double w = cfg_.omega_amp * std::sin(kTwoPi * t / cfg_.omega_period);
  x_ += cfg_.ts * v * std::cos(th_);
  y_ += cfg_.ts * v * std::sin(th_);
  th_ += cfg_.ts * w;

  MonitorSample s;
  const double wl = (v - kC * w) / kR;
  const double wr = (v + kC * w) / kR;
  const double wheel[4] = {wl, wl, wr, wr};  // 1 RL, 2 FL, 3 FR, 4 RR
  for (int k = 0; k < 4; ++k) {
    s.encoder[static_cast<std::size_t>(k)] =
        dead_encoder == k ? 0.0 : wheel[k] + enc_bias_[k] + rng_.gaussian(0.0, cfg_.encoder_noise);
  }
  // first-order Gauss-Markov: g <- phi g + sqrt(1 - phi^2) sigma n
  const double phi = std::exp(-cfg_.ts / cfg_.gps_tau);
  const double q = std::sqrt(1.0 - phi * phi) * cfg_.gps_gm_sigma;
  const double pos[3] = {x_, y_, 0.0};
  for (std::size_t i = 0; i < 3; ++i) {
    gps_gm_[i] = phi * gps_gm_[i] + q * rng_.gaussian();
    ins_drift_[i] += cfg_.ins_walk * rng_.gaussian();
    s.gps[i] = dead_gps ? 0.0 : pos[i] + gps_gm_[i] + rng_.gaussian(0.0, cfg_.gps_white);
    s.ins[i] = dead_ins ? 0.0 : pos[i] + ins_drift_[i] + rng_.gaussian(0.0, cfg_.ins_white);
  }
  s.ins[3] = dead_ins ? 0.0 : th_ + rng_.gaussian(0.0, cfg_.heading_noise);
  s.e_v = tracking_gain * rng_.gaussian(0.0, cfg_.tracking_noise);
  s.e_omega = tracking_gain * rng_.gaussian(0.0, cfg_.tracking_noise);
  ++step_;
  return s;
}

}  // namespace marc::brains
