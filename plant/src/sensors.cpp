#include "marc/plant/sensors.hpp"

#include <cmath>
#include <stdexcept>
#include <string>
#include <string_view>

namespace marc::plant {

std::uint64_t stream_seed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (index + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

double SensorSuite::normal(Rng& rng) {
  for (;;) {
    const double u = 2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0;
    const double v = 2.0 * (static_cast<double>(rng() >> 11) * 0x1.0p-53) - 1.0;
    const double s = u * u + v * v;
    if (s > 0.0 && s < 1.0) {
      return u * std::sqrt(-2.0 * std::log(s) / s);
    }
  }
}

namespace {
int period_of(double rate_hz, std::string_view module) {
  if (!(rate_hz > 0.0) || rate_hz > kRateHz || !std::isfinite(rate_hz)) {
    throw std::invalid_argument("sensor '" + std::string(module) + "': rate_hz must be in (0, " +
                                std::to_string(kRateHz) + "], got " + std::to_string(rate_hz));
  }
  const double ratio = kRateHz / rate_hz;
  const double rounded = std::round(ratio);
  if (std::abs(ratio - rounded) > 1e-9) {
    throw std::invalid_argument("sensor '" + std::string(module) + "': rate_hz " +
                                std::to_string(rate_hz) +
                                " must divide the 100 Hz base rate (100, 50, 25, 20, 10, ...)");
  }
  return static_cast<int>(rounded);
}
void require_nonneg(double v, const std::string& what) {
  if (!(v >= 0.0) || !std::isfinite(v)) {
    throw std::invalid_argument("sensor config: " + what + " must be finite and >= 0, got " +
                                std::to_string(v));
  }
}
}  // namespace

SensorSuite::SensorSuite(const SensorConfig& cfg) : cfg_(cfg) {
  for (int k = 0; k < kWheels; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const EncoderConfig& e = cfg.encoders[ks];
    const std::string_view name = to_string(static_cast<SensorModule>(k));
    period_[ks] = period_of(e.rate_hz, name);
    require_nonneg(e.noise_var, std::string(name) + ".noise_var");
    require_nonneg(e.bias_std, std::string(name) + ".bias_std");
    enc_sd_[ks] = std::sqrt(e.noise_var);
  }
  period_[4] = period_of(cfg.gps.rate_hz, "gps");
  period_[5] = period_of(cfg.ins.rate_hz, "ins");
  require_nonneg(cfg.gps.white_var, "gps.white_var");
  require_nonneg(cfg.ins.white_pos_var, "ins.white_pos_var");
  require_nonneg(cfg.ins.heading_var, "ins.heading_var");
  gps_white_sd_ = std::sqrt(cfg.gps.white_var);
  ins_pos_sd_ = std::sqrt(cfg.ins.white_pos_var);
  ins_heading_sd_ = std::sqrt(cfg.ins.heading_var);
  if (!(cfg.gps.error.tau_hor > 0.0) || !(cfg.gps.error.tau_ver > 0.0)) {
    throw std::invalid_argument("sensor config: gps.error.tau_hor/tau_ver must be > 0");
  }
  for (int i = 0; i < 3; ++i) {
    require_nonneg(cfg.gps.error.q_step[static_cast<std::size_t>(i)], "gps.error.q_step");
    require_nonneg(cfg.gps.error.p0[static_cast<std::size_t>(i)], "gps.error.p0");
    gps_q_sd_[i] = std::sqrt(cfg.gps.error.q_step[static_cast<std::size_t>(i)]);
  }
  for (int i = 0; i < 8; ++i) {
    require_nonneg(cfg.ins.error.q_step[static_cast<std::size_t>(i)], "ins.error.q_step");
    require_nonneg(cfg.ins.error.p0[static_cast<std::size_t>(i)], "ins.error.p0");
    ins_q_sd_[i] = std::sqrt(cfg.ins.error.q_step[static_cast<std::size_t>(i)]);
  }
  gps_phi_ = gps_transition(cfg.gps.error, kTs);
  ins_phi_ = ins_transition(cfg.ins.error, kTs);
  reset();
}

void SensorSuite::reset() {
  for (int i = 0; i < kSensorModules; ++i) {
    rng_[static_cast<std::size_t>(i)].seed(stream_seed(cfg_.seed, static_cast<std::uint64_t>(i)));
    burst_rng_[static_cast<std::size_t>(i)].seed(
        stream_seed(cfg_.seed, 100U + static_cast<std::uint64_t>(i)));
  }
  for (int k = 0; k < kWheels; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    enc_bias_[ks] = cfg_.encoders[ks].bias_std * normal(rng_[ks]);
  }
  for (int i = 0; i < 3; ++i) {
    gps_err_[i] = std::sqrt(cfg_.gps.error.p0[static_cast<std::size_t>(i)]) * normal(rng_[4]);
  }
  for (int i = 0; i < 8; ++i) {
    const double p0 = cfg_.ins.error.p0[static_cast<std::size_t>(i)];
    ins_err_[i] = p0 > 0.0 ? std::sqrt(p0) * normal(rng_[5]) : 0.0;
  }
  for (auto& l : last_) {
    l.fill(0.0);
  }
}

template <int N>
void SensorSuite::apply_faults(const SensorFaultState& f, Rng& burst, double* values, double* last,
                               bool& valid) {
  if (f.dropout) {
    valid = false;
    return;
  }
  valid = true;
  if (f.stuck) {
    for (int i = 0; i < N; ++i) {
      values[i] = last[i];
    }
    return;
  }
  if (f.off) {
    for (int i = 0; i < N; ++i) {
      values[i] = 0.0;
    }
  } else {
    for (int i = 0; i < N; ++i) {
      values[i] += f.bias;
      if (f.noise_std > 0.0) {
        values[i] += f.noise_std * normal(burst);
      }
    }
  }
  for (int i = 0; i < N; ++i) {
    last[i] = values[i];
  }
}

void SensorSuite::sample(std::int64_t step, const RoverParams& rp, const RoverVector& truth,
                         const ActiveFaults& faults, SensorFrame& out) {
  out.step = step;
  // Truth error states advance every base step.
  for (int i = 0; i < 3; ++i) {
    gps_err_[i] = gps_phi_[i] * gps_err_[i] + gps_q_sd_[i] * normal(rng_[4]);
  }
  ins_err_ = (ins_phi_ * ins_err_).eval();
  for (int i = 0; i < 8; ++i) {
    if (ins_q_sd_[i] > 0.0) {
      ins_err_[i] += ins_q_sd_[i] * normal(rng_[5]);
    }
  }

  const Motor4 w = wheel_angular_speeds(rp, truth[kVx], truth[kOmega]);
  for (int k = 0; k < kWheels; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    EncoderSample& e = out.enc[ks];
    if (step % period_[ks] != 0) {
      e.valid = false;
      continue;
    }
    double v = w[ks] + enc_bias_[ks] + enc_sd_[ks] * normal(rng_[ks]);
    apply_faults<1>(faults.sensor[ks], burst_rng_[ks], &v, last_[ks].data(), e.valid);
    e.omega = v;
  }

  if (step % period_[4] == 0) {
    double v[3] = {truth[kX] + gps_err_[1] + gps_white_sd_ * normal(rng_[4]),
                   truth[kY] + gps_err_[0] + gps_white_sd_ * normal(rng_[4]),
                   -gps_err_[2] + gps_white_sd_ * normal(rng_[4])};
    apply_faults<3>(faults.sensor[4], burst_rng_[4], v, last_[4].data(), out.gps.valid);
    out.gps.enu = Vector3(v[0], v[1], v[2]);
  } else {
    out.gps.valid = false;
  }

  if (step % period_[5] == 0) {
    double v[4] = {truth[kX] + ins_err_[1] + ins_pos_sd_ * normal(rng_[5]),
                   truth[kY] + ins_err_[0] + ins_pos_sd_ * normal(rng_[5]),
                   -ins_err_[6] + ins_pos_sd_ * normal(rng_[5]),
                   truth[kTheta] + ins_heading_sd_ * normal(rng_[5])};  // wrapped after faults
    apply_faults<4>(faults.sensor[5], burst_rng_[5], v, last_[5].data(), out.ins.valid);
    out.ins.enu = Vector3(v[0], v[1], v[2]);
    out.ins.heading = wrap_angle(v[3]);
  } else {
    out.ins.valid = false;
  }
}

}  // namespace marc::plant
