// Policy network of one control agent (thesis fig. 4.5 / 6.6, §4.3, SPEC §5).
//
// Input  s = [1, v_x/3, omega/pi, e_v/R_ev, e_omega/R_ew], clamped to [-1, 1] (StateRanges:
//        R_ev = R_ew = 1 by default, Table 6.3's 6 and 2 pi as thesis_table_6_3()).
// Hidden h = tanh(W1 s), W1 in R^{4x5} (the bias enters through s_0 = 1).
// Output a_bar = w2 . h + b2 (linear), the mean of agent k's Gaussian policy N(a_bar, sigma^2).
//
// Ownership: each control agent A_c^k owns a complete 5-4-1 network (its own hidden layer).
// The thesis draws one 5-4-4 net with a shared hidden layer; keeping that consistent across 4
// processes would need every agent to apply the other three agents' backprop contributions in
// the same order each step (their actions and output weights broadcast every 10 ms, any lost
// or reordered sample silently forks the hidden layers). With independent 5-4-1 nets the
// agents share only what the thesis already shares — the state and the reward — so an agent
// process needs no per-step coordination, and the 4 nets together have 4 x 25 = 100 weights.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstddef>
#include <numbers>
#include <span>

#include "marc/brains/rng.hpp"

namespace marc::brains {

inline constexpr int kPolicyInputs = 5;  // incl. bias
inline constexpr int kPolicyHidden = 4;
inline constexpr int kNumControlAgents = 4;

using PolicyInput = Eigen::Matrix<double, kPolicyInputs, 1>;

// Normalisation ranges. v_x and omega use Table 6.3 (+-3 m/s, +-pi rad/s). The error ranges
// default to +-1 m/s and +-1 rad/s instead of Table 6.3's +-6 and +-2 pi: with the thesis
// ranges a tracking error of 0.1 m/s is an input of 0.017, the reward-gated rule then learns
// little more than "hold the current speed" (measured on FirstOrderEnv, 40 episodes, 3 seeds:
// test MSE 1.09 -> 1.1..2.3 with Table 6.3, 1.09 -> 0.02..0.04 with +-1; docs/brains.md).
// Larger errors saturate at +-1, i.e. full authority. thesis_table_6_3() gives the printed set.
struct StateRanges {
  double v_x = 3.0;                 // m/s
  double omega = std::numbers::pi;  // rad/s
  double e_v = 1.0;                 // m/s
  double e_omega = 1.0;             // rad/s
  static StateRanges thesis_table_6_3() { return {3.0, std::numbers::pi, 6.0, 2.0 * std::numbers::pi}; }
};

// s = [1, v_x / R_v, omega / R_w, e_v / R_ev, e_omega / R_ew], each clamped to [-1, 1].
PolicyInput normalize_state(double v_x, double omega, double e_v, double e_omega, const StateRanges& ranges = {});

class AgentNetwork {
 public:
  static constexpr int kNumWeights = kPolicyHidden * kPolicyInputs + kPolicyHidden + 1;  // 25
  using Weights = Eigen::Matrix<double, kNumWeights, 1>;

  AgentNetwork() = default;
  // Uniform random weights in [-scale, scale]; momentum state cleared.
  void init_random(Rng& rng, double scale);

  // a_bar(s); caches the pass (train_toward at the same s and weights reuses it).
  double forward(const PolicyInput& s);
  // d a_bar / d theta at s, in the flat weight layout.
  Weights gradient(const PolicyInput& s) const;
  // One backprop step toward `target` at s: delta_o = target - a_bar(s) (the sign-corrected
  // eq. 4.6), dtheta = rate * delta_o * d a_bar/d theta + momentum * dtheta_prev.
  // Returns a_bar(s) before the update. No allocation.
  double train_toward(const PolicyInput& s, double target, double rate, double momentum);

  // Flat layout: W1 row-major (hidden j, input i) at j*5+i, then w2 (4), then b2.
  Weights weights() const;
  void set_weights(const Weights& w);
  void reset_momentum();

 private:
  Eigen::Matrix<double, kPolicyHidden, kPolicyInputs> w1_ = decltype(w1_)::Zero();
  Eigen::Matrix<double, kPolicyHidden, 1> w2_ = decltype(w2_)::Zero();
  double b2_ = 0.0;
  Eigen::Matrix<double, kPolicyHidden, kPolicyInputs> dw1_ = decltype(dw1_)::Zero();
  Eigen::Matrix<double, kPolicyHidden, 1> dw2_ = decltype(dw2_)::Zero();
  double db2_ = 0.0;
  // Last forward pass (input, hidden activations, output); valid until the weights change.
  PolicyInput s_ = PolicyInput::Zero();
  Eigen::Matrix<double, kPolicyHidden, 1> h_ = decltype(h_)::Zero();
  double out_ = 0.0;
  bool cached_ = false;
};

}  // namespace marc::brains
