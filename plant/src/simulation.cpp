#include "marc/plant/simulation.hpp"

#include <algorithm>
#include <cmath>
#include <string>

namespace marc::plant {

namespace {
SensorConfig sensor_cfg(const SimulationConfig& c) {
  SensorConfig s = c.sensors;
  s.seed = c.seed;
  return s;
}
EkfConfig ekf_cfg(const SimulationConfig& c) {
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

Simulation::Simulation(const SimulationConfig& cfg)
    : cfg_(cfg),
      rover_(cfg.rover, cfg.motor, cfg.rk4_substeps),
      sensors_(sensor_cfg(cfg)),
      enc_(cfg.encoder_filter),
      ekf_(ekf_cfg(cfg)),
      nav_(cfg.navigator),
      fbl_(cfg.rover, cfg.motor, cfg.fbl) {
  if (!cfg.initial_state.allFinite() || !std::isfinite(cfg.goal_x) || !std::isfinite(cfg.goal_y)) {
    throw std::invalid_argument("simulation: initial_state and goal must be finite");
  }
  reset();
}

void Simulation::reset() {
  rover_.reset(cfg_.initial_state);
  sensors_.reset(cfg_.seed);
  enc_.reset();
  ekf_.reset(cfg_.initial_state);
  nav_.start(cfg_.initial_state[kX], cfg_.initial_state[kY], cfg_.goal_x, cfg_.goal_y);
  action_filter_.reset();
  actuators_.reset();
  active_ = ActiveFaults{};
  invalid_actions_ = 0;
  clamped_actions_ = 0;
  out_ = StepOutput{};
  out_.truth = cfg_.initial_state;
  out_.estimate = cfg_.initial_state;
  out_.reference = nav_.output();
  // The configured R values (Table 6.4) come back with reset().
  for (int m = 0; m < kSensorModules; ++m) {
    (void)include_sensor(static_cast<SensorModule>(m));
  }
}

void Simulation::reset(std::uint64_t seed) {
  cfg_.seed = seed;
  cfg_.sensors.seed = seed;
  reset();
}

void Simulation::set_goal(double x, double y) {
  const RoverVector e = ekf_.rover();
  nav_.start(e[kX], e[kY], x, y);
  out_.reference = nav_.output();
}

const StepOutput& Simulation::step(const Motor4& u_in) noexcept {
  Motor4 u{};
  for (int k = 0; k < kWheels; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    double v = u_in[ks];
    if (!std::isfinite(v)) {
      v = 0.0;
      ++invalid_actions_;
    } else if (v > 1.0 || v < -1.0) {
      v = std::clamp(v, -1.0, 1.0);
      ++clamped_actions_;
    }
    u[ks] = v;
  }

  const std::int64_t k = out_.step;
  active_ = faults_.active(k);
  Motor4 gain{};
  const Motor4 applied = actuators_.apply(u, active_, gain);
  rover_.step(applied, gain, kTs);

  out_.step = k + 1;
  out_.time = static_cast<double>(out_.step) * kTs;
  out_.truth = rover_.state();
  out_.applied = applied;
  out_.torques = rover_.last_torques();

  // Sensors see the post-step truth; sensor faults are those active for this step.
  sensors_.sample(k + 1, cfg_.rover, out_.truth, active_, out_.sensors);

  std::array<double, kWheels> omega{};
  std::array<bool, kWheels> valid{};
  for (int i = 0; i < kWheels; ++i) {
    const auto is = static_cast<std::size_t>(i);
    omega[is] = out_.sensors.enc[is].omega;
    valid[is] = out_.sensors.enc[is].valid;
  }
  enc_.step(omega, valid);

  const EkfMeasurement z = ekf_measurement(out_.sensors, enc_, cfg_.rover.r);
  ekf_.predict(u);
  ekf_.update(z);

  out_.estimate = ekf_.rover();
  out_.v_left = z.v_left;
  out_.v_right = z.v_right;
  out_.reference = nav_.update(out_.estimate[kX], out_.estimate[kY], out_.estimate[kTheta]);
  return out_;
}

Motor4 Simulation::fbl_action() const noexcept {
  return fbl_.command(out_.estimate[kVx], out_.estimate[kOmega], out_.reference.v_ref,
                      out_.reference.omega_ref);
}

Motor4 Simulation::filter_action(const Motor4& u) noexcept { return action_filter_.filter(u); }

FaultStatus Simulation::set_sensor_r(SensorModule m, double r) {
  if (!(r > 0.0)) {  // also rejects NaN
    return {false, "set_sensor_r(" + std::string(to_string(m)) +
                       "): R must be > 0 (use kExcludedR to exclude), got " + std::to_string(r)};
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

double Simulation::sensor_r(SensorModule m) const {
  const int mi = static_cast<int>(m);
  if (mi < 4) {
    return enc_.r(mi);
  }
  return m == SensorModule::kGps ? ekf_.gps_r()[0] : ekf_.ins_r()[0];
}

FaultStatus Simulation::include_sensor(SensorModule m) {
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
