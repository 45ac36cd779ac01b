#include "marc/plant/world.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace marc::plant {

namespace {
SensorConfig seeded(SensorConfig s, std::uint64_t seed) {
  s.seed = seed;
  return s;
}
EkfConfig ekf_cfg(const EstimatorConfig& c) {
  EkfConfig e = c.ekf;
  e.rover = c.rover;
  e.motor = c.motor;
  e.gps = c.sensors.gps.error;
  e.ins = c.sensors.ins.error;
  return e;
}
}  // namespace

EkfMeasurement ekf_measurement(const SensorFrame& f, const EncoderFusion& enc,
                               double wheel_radius) {
  EkfMeasurement z;
  z.gps = f.gps.enu;
  z.gps_valid = f.gps.valid;
  z.ins = f.ins.enu;
  z.ins_heading = f.ins.heading;
  z.ins_valid = f.ins.valid;
  z.v_left = enc.v_left(wheel_radius);
  z.v_right = enc.v_right(wheel_radius);
  z.var_left = enc.var_left(wheel_radius);
  z.var_right = enc.var_right(wheel_radius);
  z.enc_valid =
      std::any_of(f.enc.begin(), f.enc.end(), [](const EncoderSample& e) { return e.valid; });
  return z;
}

// ---- World ---------------------------------------------------------------------------------
World::World(const WorldConfig& cfg)
    : cfg_(cfg),
      rover_(cfg.rover, cfg.motor, cfg.rk4_substeps),
      sensors_(seeded(cfg.sensors, cfg.seed)) {
  if (!cfg.initial_state.allFinite()) {
    throw std::invalid_argument("world: initial_state must be finite");
  }
  reset();
}

void World::reset() {
  rover_.reset(cfg_.initial_state);
  sensors_.reset(cfg_.seed);
  actuators_.reset();
  active_ = ActiveFaults{};
  invalid_actions_ = 0;
  clamped_actions_ = 0;
  out_ = WorldOutput{};
  out_.truth = cfg_.initial_state;
}

void World::reset(std::uint64_t seed) {
  cfg_.seed = seed;
  cfg_.sensors.seed = seed;
  reset();
}

const WorldOutput& World::step(const Motor4& u_in) noexcept {
  Motor4 u{};
  for (std::size_t i = 0; i < u.size(); ++i) {
    double v = u_in[i];
    if (!std::isfinite(v)) {
      v = 0.0;
      ++invalid_actions_;
    } else if (v > 1.0 || v < -1.0) {
      v = std::clamp(v, -1.0, 1.0);
      ++clamped_actions_;
    }
    u[i] = v;
  }
  const std::int64_t k = out_.step;
  active_ = faults_.active(k);
  Motor4 gain{};
  const Motor4 applied = actuators_.apply(u, active_, gain);
  rover_.step(applied, gain, kTs);

  out_.step = k + 1;
  out_.time = static_cast<double>(out_.step) * kTs;
  out_.truth = rover_.state();
  out_.commanded = u;
  out_.applied = applied;
  out_.torques = rover_.last_torques();
  // Sensors see the post-step truth; sensor faults are those active for this step.
  sensors_.sample(k + 1, cfg_.rover, out_.truth, active_, out_.sensors);
  return out_;
}

// ---- Estimator -----------------------------------------------------------------------------
Estimator::Estimator(const EstimatorConfig& cfg)
    : cfg_(cfg), enc_(cfg.encoder_filter), ekf_(ekf_cfg(cfg)) {
  if (!cfg.initial_state.allFinite()) {
    throw std::invalid_argument("estimator: initial_state must be finite");
  }
  reset();
}

void Estimator::reset() { reset(cfg_.initial_state); }

void Estimator::reset(const RoverVector& x0) {
  enc_.reset();
  ekf_.reset(x0);
  out_ = EstimatorOutput{};
  out_.estimate = x0;
  for (int m = 0; m < kSensorModules; ++m) {
    (void)include_sensor(static_cast<SensorModule>(m));
  }
}

std::optional<RoverVector> Estimator::pose_from(const SensorFrame& f) const {
  if (!f.ins.valid && !f.gps.valid) return std::nullopt;
  RoverVector x = RoverVector::Zero();
  const Vector3& p = f.ins.valid ? f.ins.enu : f.gps.enu;
  x[kX] = p[0];
  x[kY] = p[1];
  x[kTheta] = f.ins.valid ? f.ins.heading : 0.0;
  double left = 0, right = 0;
  int nl = 0, nr = 0;
  for (std::size_t i = 0; i < f.enc.size(); ++i) {
    if (!f.enc[i].valid) continue;
    (i < 2 ? left : right) += f.enc[i].omega;
    ++(i < 2 ? nl : nr);
  }
  if (nl && nr) {
    const double vl = cfg_.rover.r * left / nl, vr = cfg_.rover.r * right / nr;
    x[kVx] = 0.5 * (vl + vr);
    x[kOmega] = (vr - vl) / (2.0 * cfg_.rover.c);
  }
  return x;
}

const EstimatorOutput& Estimator::step(const SensorFrame& frame, const Motor4& u) noexcept {
  std::array<double, kWheels> omega{};
  std::array<bool, kWheels> valid{};
  for (std::size_t i = 0; i < omega.size(); ++i) {
    omega[i] = frame.enc[i].omega;
    valid[i] = frame.enc[i].valid;
  }
  enc_.step(omega, valid);
  const EkfMeasurement z = ekf_measurement(frame, enc_, cfg_.rover.r);
  ekf_.predict(u);
  ekf_.update(z);
  out_.step = frame.step;
  out_.estimate = ekf_.rover();
  out_.v_left = z.v_left;
  out_.v_right = z.v_right;
  return out_;
}

FaultStatus Estimator::set_sensor_r(SensorModule m, double r) {
  if (!(r > 0.0) || !std::isfinite(r)) {  // also rejects NaN
    return {false, "set_sensor_r(" + std::string(to_string(m)) +
                       "): R must be finite and > 0 (use kExcludedR to exclude), got " +
                       std::to_string(r)};
  }
  const int mi = static_cast<int>(m);
  if (mi < 4) {
    enc_.set_r(mi, r);
  } else if (m == SensorModule::kGps) {
    ekf_.set_gps_r(Vector3::Constant(r));
  } else {
    ekf_.set_ins_r(Eigen::Vector4d::Constant(r));
  }
  return {};
}

double Estimator::sensor_r(SensorModule m) const {
  const int mi = static_cast<int>(m);
  if (mi < 4) {
    return enc_.r(mi);
  }
  return m == SensorModule::kGps ? ekf_.gps_r()[0] : ekf_.ins_r()[0];
}

double Estimator::default_r(SensorModule m) const {
  const int mi = static_cast<int>(m);
  if (mi < 4) {
    return cfg_.encoder_filter.r[static_cast<std::size_t>(mi)];
  }
  return m == SensorModule::kGps ? cfg_.ekf.r_gps[0] : cfg_.ekf.r_ins[0];
}

FaultStatus Estimator::include_sensor(SensorModule m) {
  const int mi = static_cast<int>(m);
  if (mi < 4) {
    enc_.set_r(mi, cfg_.encoder_filter.r[static_cast<std::size_t>(mi)]);
  } else if (m == SensorModule::kGps) {
    ekf_.set_gps_r(Vector3(cfg_.ekf.r_gps[0], cfg_.ekf.r_gps[1], cfg_.ekf.r_gps[2]));
  } else {
    ekf_.set_ins_r(Eigen::Vector4d(cfg_.ekf.r_ins[0], cfg_.ekf.r_ins[1], cfg_.ekf.r_ins[2],
                                   cfg_.ekf.r_ins[3]));
  }
  return {};
}

}  // namespace marc::plant
