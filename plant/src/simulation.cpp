#include "marc/plant/simulation.hpp"

#include <cmath>
#include <stdexcept>

namespace marc::plant {

WorldConfig Simulation::world_config(const SimulationConfig& c) {
  WorldConfig w;
  w.rover = c.rover;
  w.motor = c.motor;
  w.rk4_substeps = c.rk4_substeps;
  w.sensors = c.sensors;
  w.initial_state = c.initial_state;
  w.seed = c.seed;
  return w;
}

EstimatorConfig Simulation::estimator_config(const SimulationConfig& c) {
  EstimatorConfig e;
  e.rover = c.rover;
  e.motor = c.motor;
  e.sensors = c.sensors;
  e.encoder_filter = c.encoder_filter;
  e.ekf = c.ekf;
  e.initial_state = c.initial_state;
  return e;
}

Simulation::Simulation(const SimulationConfig& cfg)
    : cfg_(cfg),
      world_(world_config(cfg)),
      est_(estimator_config(cfg)),
      nav_(cfg.navigator),
      fbl_(cfg.rover, cfg.motor, cfg.fbl) {
  if (!std::isfinite(cfg.goal_x) || !std::isfinite(cfg.goal_y)) {
    throw std::invalid_argument("simulation: goal must be finite");
  }
  reset();
}

void Simulation::reset() {
  world_.reset(cfg_.seed);
  est_.reset();  // also restores the configured (Table 6.4) R values
  nav_.start(cfg_.initial_state[kX], cfg_.initial_state[kY], cfg_.goal_x, cfg_.goal_y);
  action_filter_.reset();
  out_ = StepOutput{};
  out_.truth = cfg_.initial_state;
  out_.estimate = cfg_.initial_state;
  out_.reference = nav_.output();
}

void Simulation::reset(std::uint64_t seed) {
  cfg_.seed = seed;
  cfg_.sensors.seed = seed;
  reset();
}

void Simulation::set_goal(double x, double y) {
  const RoverVector e = est_.ekf().rover();
  nav_.start(e[kX], e[kY], x, y);
  out_.reference = nav_.output();
}

bool Simulation::hold_velocity(double v_ref, double omega_ref) {
  if (!nav_.hold(v_ref, omega_ref)) {
    return false;
  }
  out_.reference = nav_.output();
  return true;
}

const StepOutput& Simulation::step(const Motor4& u) noexcept {
  const WorldOutput& w = world_.step(u);
  const EstimatorOutput& e = est_.step(w.sensors, w.commanded);
  out_.step = w.step;
  out_.time = w.time;
  out_.truth = w.truth;
  out_.applied = w.applied;
  out_.torques = w.torques;
  out_.sensors = w.sensors;
  out_.estimate = e.estimate;
  out_.v_left = e.v_left;
  out_.v_right = e.v_right;
  out_.reference = nav_.update(out_.estimate[kX], out_.estimate[kY], out_.estimate[kTheta]);
  return out_;
}

Motor4 Simulation::fbl_action() const noexcept {
  return fbl_.command(out_.estimate[kVx], out_.estimate[kOmega], out_.reference.v_ref,
                      out_.reference.omega_ref);
}

Motor4 Simulation::filter_action(const Motor4& u) noexcept { return action_filter_.filter(u); }

}  // namespace marc::plant
