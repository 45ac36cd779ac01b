// Control agent A_c^k: multiagent direct policy search (thesis §4.3, §5.2, SPEC §5).
//
// Each step t (T_s = 10 ms) with the shared state s_t and shared reward r_t:
//   1. learning and a previous step exists: delta_r = r_t - r_{t-1}; if delta_r >= 0 the action
//      a_{t-1} taken in s_{t-1} was at least as good as the current policy and the net takes one
//      backprop step moving a_bar(s_{t-1}) toward a_{t-1} (eq. 4.6 with the sign erratum fixed:
//      the CACLA actor rule). Optionally the step is scaled by delta_r as printed in eq. 4.6.
//   2. a_bar_t = net(s_t); learning: a_t = clip(a_bar_t + sigma n, -1, 1), n ~ N(0, 1) from the
//      agent's own seeded generator; executing: a_t = clip(a_bar_t, -1, 1).
// Shared reward (fully cooperative, §4.3.2): r_t = -(e_v^2 + e_omega^2) [m^2/s^2 + rad^2/s^2].
// No allocation, no exceptions on this path.
#pragma once

#include <array>
#include <cstdint>
#include <span>

#include "marc/brains/policy_network.hpp"
#include "marc/brains/rng.hpp"

namespace marc::brains {

struct LearnerParams {
  double rate = 0.05;                  // alpha, backprop learning rate
  double momentum = 0.5;               // momentum on the weight increments (§5.2)
  double sigma = 0.2;                  // exploration std of the Gaussian policy (normalised torque)
  double init_scale = 0.1;             // initial weights uniform in [-init_scale, init_scale]
  bool scale_by_reward_delta = false;  // multiply the step by delta_r (literal eq. 4.6)
};

// r_t = -(e_v^2 + e_omega^2)
inline double shared_reward(double e_v, double e_omega) { return -(e_v * e_v + e_omega * e_omega); }

class ControlAgent {
 public:
  // index 0..3 (wheel 1 = rear-left .. 4 = rear-right); seed for exploration and init.
  ControlAgent(int index, const LearnerParams& params, std::uint64_t seed);

  // One control step; returns the executed normalised torque a_t in [-1, 1].
  double step(const PolicyInput& s, double reward, bool learning);
  // Forget s_{t-1}, a_{t-1}, r_{t-1}: no update across an episode boundary or a stop.
  void reset_episode() { has_prev_ = false; }

  int index() const { return index_; }
  double mean_action() const { return a_bar_; }
  std::uint64_t updates() const { return updates_; }
  AgentNetwork& network() { return net_; }
  const AgentNetwork& network() const { return net_; }
  const LearnerParams& params() const { return params_; }
  void set_params(const LearnerParams& p) { params_ = p; }
  void reseed(std::uint64_t seed) { rng_.reseed(seed); }

 private:
  int index_;
  LearnerParams params_;
  Rng rng_;
  AgentNetwork net_;
  PolicyInput s_prev_ = PolicyInput::Zero();
  double a_prev_ = 0.0;
  double r_prev_ = 0.0;
  bool has_prev_ = false;
  double a_bar_ = 0.0;
  std::uint64_t updates_ = 0;
};

// The 4 agents in one process (trainer, tests, benchmarks). In the distributed system each
// process holds one ControlAgent; the team is only a convenience.
class AgentTeam {
 public:
  explicit AgentTeam(const LearnerParams& params, std::uint64_t seed);

  // Normalises the raw state, computes the shared reward and steps all 4 agents.
  // actions receives a_t for wheels 1..4. No allocation.
  void step(double v_x, double omega, double e_v, double e_omega, bool learning,
            std::span<double, kNumControlAgents> actions);
  void reset_episode();
  ControlAgent& agent(int k) { return agents_[static_cast<std::size_t>(k)]; }
  const ControlAgent& agent(int k) const { return agents_[static_cast<std::size_t>(k)]; }
  StateRanges ranges;

 private:
  std::array<ControlAgent, kNumControlAgents> agents_;
};

}  // namespace marc::brains
