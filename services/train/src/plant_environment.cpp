#include "marc/train/plant_environment.hpp"

#include <cmath>
#include <stdexcept>

#include "marc/brains/rng.hpp"

namespace marc::train {

brains::EnvObservation observe_estimate(const plant::StepOutput& out) {
  brains::EnvObservation o;
  o.v_x = out.estimate[plant::kVx];
  o.omega = out.estimate[plant::kOmega];
  o.e_v = out.reference.v_ref - o.v_x;
  o.e_omega = out.reference.omega_ref - o.omega;
  return o;
}

PlantEnvironment::PlantEnvironment(const PlantEnvironmentConfig& cfg)
    : cfg_(cfg), sim_(cfg.sim), steady_(cfg.sim.rover, cfg.sim.motor, cfg.sim.fbl) {
  if (!(cfg.max_steady_action > 0.0) || cfg.max_steady_action > 1.0) {
    throw std::invalid_argument("plant environment: max_steady_action must be in (0, 1]");
  }
  if (!(cfg.test_distance_min > 0.0) || !(cfg.test_distance_max >= cfg.test_distance_min)) {
    throw std::invalid_argument(
        "plant environment: test_distance_min must be > 0 and test_distance_max >= "
        "test_distance_min");
  }
  if (!(cfg.test_bearing_max >= 0.0) || cfg.test_bearing_max > std::numbers::pi) {
    throw std::invalid_argument("plant environment: test_bearing_max must be in [0, pi]");
  }
}

brains::EnvObservation PlantEnvironment::observe(const plant::StepOutput& out) const {
  brains::EnvObservation o = observe_estimate(out);
  o.done = test_ && out.reference.goal_reached;
  return o;
}

brains::EnvObservation PlantEnvironment::reset(const brains::EpisodeSpec& spec) {
  sim_.reset(spec.seed);
  test_ = spec.test;
  filter_ = spec.test ? cfg_.test_action_filter : cfg_.learning_action_filter;
  if (spec.test) {
    // End position from the episode seed (own stream: independent of the sensor noise).
    brains::Rng rng(spec.seed ^ 0x5445535445504953ULL);
    const double bearing =
        cfg_.sim.initial_state[plant::kTheta] + rng.uniform(-cfg_.test_bearing_max, cfg_.test_bearing_max);
    const double dist = rng.uniform(cfg_.test_distance_min, cfg_.test_distance_max);
    goal_x_ = cfg_.sim.initial_state[plant::kX] + dist * std::cos(bearing);
    goal_y_ = cfg_.sim.initial_state[plant::kY] + dist * std::sin(bearing);
    sim_.set_goal(goal_x_, goal_y_);
  } else {
    goal_x_ = cfg_.sim.goal_x;
    goal_y_ = cfg_.sim.goal_y;
    (void)sim_.hold_velocity(spec.v_ref, spec.omega_ref);
  }
  return observe(sim_.output());
}

brains::EnvObservation PlantEnvironment::step(std::span<const double, brains::kNumControlAgents> a) {
  plant::Motor4 u{a[0], a[1], a[2], a[3]};
  if (filter_) u = sim_.filter_action(u);
  return observe(sim_.step(u));
}

bool PlantEnvironment::reference_feasible(double v_ref, double omega_ref) const {
  return steady_.can_hold(v_ref, omega_ref, cfg_.max_steady_action);
}

}  // namespace marc::train
