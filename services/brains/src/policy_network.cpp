#include "marc/brains/policy_network.hpp"

#include <algorithm>
#include <cmath>

namespace marc::brains {

PolicyInput normalize_state(double v_x, double omega, double e_v, double e_omega, const StateRanges& r) {
  PolicyInput s;
  s << 1.0, std::clamp(v_x / r.v_x, -1.0, 1.0), std::clamp(omega / r.omega, -1.0, 1.0),
      std::clamp(e_v / r.e_v, -1.0, 1.0), std::clamp(e_omega / r.e_omega, -1.0, 1.0);
  return s;
}

void AgentNetwork::init_random(Rng& rng, double scale) {
  for (int j = 0; j < kPolicyHidden; ++j) {
    for (int i = 0; i < kPolicyInputs; ++i) w1_(j, i) = rng.uniform(-scale, scale);
  }
  for (int j = 0; j < kPolicyHidden; ++j) w2_(j) = rng.uniform(-scale, scale);
  b2_ = 0.0;
  cached_ = false;
  reset_momentum();
}

void AgentNetwork::reset_momentum() {
  dw1_.setZero();
  dw2_.setZero();
  db2_ = 0.0;
}

double AgentNetwork::forward(const PolicyInput& s) {
  s_ = s;
  h_ = (w1_ * s).array().tanh().matrix();
  out_ = w2_.dot(h_) + b2_;
  cached_ = true;
  return out_;
}

AgentNetwork::Weights AgentNetwork::gradient(const PolicyInput& s) const {
  const Eigen::Matrix<double, kPolicyHidden, 1> h = (w1_ * s).array().tanh().matrix();
  Weights g;
  for (int j = 0; j < kPolicyHidden; ++j) {
    const double dj = w2_(j) * (1.0 - h(j) * h(j));  // d a_bar / d (W1 s)_j
    for (int i = 0; i < kPolicyInputs; ++i) g(j * kPolicyInputs + i) = dj * s(i);
  }
  for (int j = 0; j < kPolicyHidden; ++j) g(kPolicyHidden * kPolicyInputs + j) = h(j);
  g(kNumWeights - 1) = 1.0;
  return g;
}

double AgentNetwork::train_toward(const PolicyInput& s, double target, double rate, double momentum) {
  // A control agent trains at s_{t-1}, the state of its previous forward(): reuse that pass.
  const double out = (cached_ && s == s_) ? out_ : forward(s);
  const double delta_o = target - out;  // output error signal (moves a_bar toward target)
  // hidden error signals delta_j = delta_o w2_j (1 - h_j^2), computed with the old w2
  const Eigen::Matrix<double, kPolicyHidden, 1> delta_h =
      (delta_o * w2_.array() * (1.0 - h_.array().square())).matrix();
  dw2_ = rate * delta_o * h_ + momentum * dw2_;
  db2_ = rate * delta_o + momentum * db2_;
  dw1_ = rate * delta_h * s.transpose() + momentum * dw1_;
  w2_ += dw2_;
  b2_ += db2_;
  w1_ += dw1_;
  cached_ = false;
  return out;
}

AgentNetwork::Weights AgentNetwork::weights() const {
  Weights w;
  for (int j = 0; j < kPolicyHidden; ++j) {
    for (int i = 0; i < kPolicyInputs; ++i) w(j * kPolicyInputs + i) = w1_(j, i);
  }
  for (int j = 0; j < kPolicyHidden; ++j) w(kPolicyHidden * kPolicyInputs + j) = w2_(j);
  w(kNumWeights - 1) = b2_;
  return w;
}

void AgentNetwork::set_weights(const Weights& w) {
  for (int j = 0; j < kPolicyHidden; ++j) {
    for (int i = 0; i < kPolicyInputs; ++i) w1_(j, i) = w(j * kPolicyInputs + i);
  }
  for (int j = 0; j < kPolicyHidden; ++j) w2_(j) = w(kPolicyHidden * kPolicyInputs + j);
  b2_ = w(kNumWeights - 1);
  cached_ = false;
  reset_momentum();
}

}  // namespace marc::brains
