#include "marc/brains/trainer.hpp"

#include "marc/brains/online_learning.hpp"

#include <algorithm>
#include <cmath>

namespace marc::brains {

Trainer::Trainer(AgentTeam& team, Environment& env, const TrainerParams& params)
    : team_(team), env_(env), params_(params), rng_(params.seed) {}

EpisodeSpec Trainer::random_spec(bool test) {
  EpisodeSpec s;
  s.test = test;
  for (int i = 0; i < kMaxReferenceDraws; ++i) {
    s.v_ref = rng_.uniform(-params_.v_ref_max, params_.v_ref_max);
    s.omega_ref = rng_.uniform(-params_.omega_ref_max, params_.omega_ref_max);
    if (test || env_.reference_feasible(s.v_ref, s.omega_ref)) break;
  }
  if (!test && params_.zero_reference_probability > 0.0 && rng_.uniform() < params_.zero_reference_probability) {
    s.v_ref = 0.0;
    s.omega_ref = 0.0;
  }
  s.seed = rng_.next_u64();
  return s;
}

EpisodeRecord Trainer::run_episode(const EpisodeSpec& spec, bool learning, int horizon) {
  EpisodeRecord rec;
  rec.index = learning_episodes_;
  rec.test = spec.test;
  rec.v_ref = spec.v_ref;
  rec.omega_ref = spec.omega_ref;
  team_.reset_episode();
  EnvObservation o = env_.reset(spec);
  std::array<double, kNumControlAgents> a{};
  double sv = 0.0;
  double sw = 0.0;
  int n = 0;
  while (n < horizon) {
    team_.step(o.v_x, o.omega, o.e_v, o.e_omega, learning, a);
    o = env_.step(a);
    ++n;
    sv += o.e_v * o.e_v;
    sw += o.e_omega * o.e_omega;
    rec.reached = std::fabs(o.e_v) < params_.eps_v && std::fabs(o.e_omega) < params_.eps_omega;
    const bool terminate = learning && params_.terminate_on_reach && rec.reached;
    if (o.done || (terminate && n >= params_.min_steps)) break;
  }
  rec.steps = n;
  rec.mse_v = n > 0 ? sv / n : 0.0;
  rec.mse_omega = n > 0 ? sw / n : 0.0;
  return rec;
}

EpisodeRecord Trainer::test() {
  EpisodeRecord mean;
  mean.test = true;
  mean.index = learning_episodes_;
  for (int i = 0; i < params_.test_episodes; ++i) {
    const EpisodeRecord r = run_episode(random_spec(true), false, params_.test_horizon);
    mean.steps += r.steps;
    mean.mse_v += r.mse_v / params_.test_episodes;
    mean.mse_omega += r.mse_omega / params_.test_episodes;
  }
  return mean;
}

void Trainer::update_average() {
  if (params_.average_episodes <= 0) return;
  for (int k = 0; k < kNumControlAgents; ++k) {
    polyak_update(average_[static_cast<std::size_t>(k)], team_.agent(k).network().weights(), learning_episodes_,
                  params_.average_episodes);
  }
}

void Trainer::swap_average() {
  if (params_.average_episodes <= 0 || learning_episodes_ == 0) return;
  for (int k = 0; k < kNumControlAgents; ++k) {
    auto& avg = average_[static_cast<std::size_t>(k)];
    AgentNetwork& net = team_.agent(k).network();
    const AgentNetwork::Weights raw = net.weights();
    net.set_weights(avg);  // (clears the momentum state: one step without momentum per test)
    avg = raw;
  }
}

TrainingResult Trainer::train(const EpisodeCallback& on_episode) {
  TrainingResult res;
  bool averaged_loaded = false;
  while (learning_episodes_ < params_.max_episodes) {
    res.curve.push_back(run_episode(random_spec(false), true, params_.horizon));
    ++learning_episodes_;
    update_average();
    if (on_episode) on_episode(res.curve.back());
    if (learning_episodes_ % params_.test_every == 0) {
      swap_average();  // test the averaged policy
      const EpisodeRecord t = test();
      res.curve.push_back(t);
      if (on_episode) on_episode(t);
      res.test_mse_v = t.mse_v;
      res.test_mse_omega = t.mse_omega;
      if (t.mse_v < params_.xi_v && t.mse_omega < params_.xi_omega) {
        res.converged = true;
        averaged_loaded = true;
        break;
      }
      swap_average();  // back to the raw weights to keep learning
    }
  }
  if (!averaged_loaded) swap_average();  // the team holds the averaged policy on return
  res.learning_episodes = learning_episodes_;
  return res;
}

// ---- FirstOrderEnv ----------------------------------------------------------------------------

EnvObservation FirstOrderEnv::observe() const {
  EnvObservation o;
  o.v_x = v_;
  o.omega = w_;
  o.e_v = v_ref_ - v_;
  o.e_omega = w_ref_ - w_;
  return o;
}

EnvObservation FirstOrderEnv::reset(const EpisodeSpec& spec) {
  v_ = 0.0;
  w_ = 0.0;
  v_ref_ = spec.v_ref;
  w_ref_ = spec.omega_ref;
  return observe();
}

EnvObservation FirstOrderEnv::step(std::span<const double, kNumControlAgents> a) {
  const auto& g = p_.wheel_gain;
  const double u1 = g[0] * a[0], u2 = g[1] * a[1], u3 = g[2] * a[2], u4 = g[3] * a[3];
  v_ += p_.ts / p_.tau_v * (p_.k_v * (u1 + u2 + u3 + u4) / 4.0 - v_);
  w_ += p_.ts / p_.tau_w * (p_.k_w * ((u3 + u4) - (u1 + u2)) / 2.0 - w_);
  return observe();
}

}  // namespace marc::brains
