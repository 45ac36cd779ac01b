#include "marc/brains/control_agent.hpp"

#include <algorithm>

namespace marc::brains {

ControlAgent::ControlAgent(int index, const LearnerParams& params, std::uint64_t seed)
    : index_(index), params_(params), rng_(seed) {
  net_.init_random(rng_, params.init_scale);
}

double ControlAgent::step(const PolicyInput& s, double reward, bool learning) {
  if (learning && has_prev_) {
    const double delta_r = reward - r_prev_;
    if (delta_r >= 0.0) {
      const double rate = params_.scale_by_reward_delta ? params_.rate * delta_r : params_.rate;
      net_.train_toward(s_prev_, a_prev_, rate, params_.momentum);
      ++updates_;
    }
  }
  a_bar_ = net_.forward(s);
  double a = a_bar_;
  if (learning) a += params_.sigma * rng_.gaussian();
  a = std::clamp(a, -1.0, 1.0);
  s_prev_ = s;
  a_prev_ = a;
  r_prev_ = reward;
  has_prev_ = true;
  return a;
}

namespace {
std::array<ControlAgent, kNumControlAgents> make_agents(const LearnerParams& p, std::uint64_t seed) {
  // distinct, reproducible streams per agent
  return {ControlAgent(0, p, seed * 4 + 1), ControlAgent(1, p, seed * 4 + 2), ControlAgent(2, p, seed * 4 + 3),
          ControlAgent(3, p, seed * 4 + 4)};
}
}  // namespace

AgentTeam::AgentTeam(const LearnerParams& params, std::uint64_t seed) : agents_(make_agents(params, seed)) {}

void AgentTeam::step(double v_x, double omega, double e_v, double e_omega, bool learning,
                     std::span<double, kNumControlAgents> actions) {
  const PolicyInput s = normalize_state(v_x, omega, e_v, e_omega, ranges);
  const double r = shared_reward(e_v, e_omega);
  for (std::size_t k = 0; k < agents_.size(); ++k) actions[k] = agents_[k].step(s, r, learning);
}

void AgentTeam::reset_episode() {
  for (auto& a : agents_) a.reset_episode();
}

}  // namespace marc::brains
