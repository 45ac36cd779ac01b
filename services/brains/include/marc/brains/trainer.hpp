// Training driver of §6.4.1, independent of the plant: an abstract Environment is stepped with
// the 4 normalised actions and returns the velocities and tracking errors.
//
// Learning episode: random v_ref, omega_ref (uniform in +-v_ref_max, +-omega_ref_max, redrawn
// while Environment::reference_feasible says no), up to
// `horizon` steps (4000 = 40 s at 100 Hz); ends early when |e_v| < eps_v and |e_omega| < eps_omega
// (after min_steps). Every `test_every` learning episodes a test episode runs the current mean
// policy (no exploration, no learning) over `test_horizon` steps; training stops when the test
// MSE(v) < xi_v and MSE(omega) < xi_omega (eq. 6.44-6.46) or after max_episodes (failure).
#pragma once

#include <cstdint>
#include <functional>
#include <span>
#include <vector>

#include "marc/brains/control_agent.hpp"

namespace marc::brains {

struct EnvObservation {
  double v_x = 0.0;      // m/s
  double omega = 0.0;    // rad/s
  double e_v = 0.0;      // v_ref - v_x
  double e_omega = 0.0;  // omega_ref - omega
  bool done = false;     // the environment ends the episode (e.g. crash, goal)
};

struct EpisodeSpec {
  bool test = false;       // controller-test episode (the environment may run its own
                           // reference generator, e.g. the kinematic loop)
  double v_ref = 0.0;      // m/s
  double omega_ref = 0.0;  // rad/s
  std::uint64_t seed = 0;
};

class Environment {
 public:
  virtual ~Environment() = default;
  virtual EnvObservation reset(const EpisodeSpec& spec) = 0;
  virtual EnvObservation step(std::span<const double, kNumControlAgents> actions) = 0;
  // Whether a learning reference can be held in steady state (e.g. within the actuators'
  // authority). The trainer redraws infeasible references (up to kMaxReferenceDraws times).
  virtual bool reference_feasible(double /*v_ref*/, double /*omega_ref*/) const { return true; }
};
inline constexpr int kMaxReferenceDraws = 1000;

struct TrainerParams {
  int horizon = 4000;       // steps per learning episode (40 s)
  int test_horizon = 1000;  // steps per test episode
  int min_steps = 10;       // no early termination before this many steps
  bool terminate_on_reach = true;
  double eps_v = 0.02;         // m/s
  double eps_omega = 0.02;     // rad/s
  double xi_v = 0.01;          // (m/s)^2, test MSE threshold
  double xi_omega = 0.01;      // (rad/s)^2
  double v_ref_max = 1.5;      // m/s
  double omega_ref_max = 1.0;  // rad/s
  // Probability that a learning episode asks the vehicle to stand still (v_ref = omega_ref = 0):
  // the policy has to learn to stop without creeping, which uniform draws almost never ask.
  double zero_reference_probability = 0.0;
  // Iterate averaging (Polyak-Ruppert): when > 0 every agent keeps an exponential average of
  // its weights over about this many learning episodes (the plain mean over the first ones);
  // tests run the averaged policy and the team holds it when train() returns. The learner
  // itself keeps exploring from its raw weights. 0 = off (the tested policy is the raw one).
  int average_episodes = 0;
  int max_episodes = 200;  // learning episodes before giving up
  int test_every = 5;
  int test_episodes = 3;  // averaged per test
  std::uint64_t seed = 1;
};

struct EpisodeRecord {
  int index = 0;  // learning-episode count when it ran
  bool test = false;
  int steps = 0;
  double mse_v = 0.0;
  double mse_omega = 0.0;
  double v_ref = 0.0;
  double omega_ref = 0.0;
  bool reached = false;  // |e| below eps at the end
};

struct TrainingResult {
  bool converged = false;
  int learning_episodes = 0;
  double test_mse_v = 0.0;  // last test
  double test_mse_omega = 0.0;
  std::vector<EpisodeRecord> curve;  // all episodes in order (learning and test)
};

// Called after every recorded episode (learning, or the mean of a test) with the record;
// record.index is the number of learning episodes run so far.
using EpisodeCallback = std::function<void(const EpisodeRecord&)>;

class Trainer {
 public:
  Trainer(AgentTeam& team, Environment& env, const TrainerParams& params);
  EpisodeRecord run_episode(const EpisodeSpec& spec, bool learning, int horizon);
  TrainingResult train(const EpisodeCallback& on_episode = {});
  // Mean test MSE over params.test_episodes fresh random references.
  EpisodeRecord test();

 private:
  EpisodeSpec random_spec(bool test);
  void update_average();
  // Swaps the averaged and the raw weights of every agent (no-op when averaging is off).
  void swap_average();
  AgentTeam& team_;
  Environment& env_;
  TrainerParams params_;
  Rng rng_;
  int learning_episodes_ = 0;
  std::array<AgentNetwork::Weights, kNumControlAgents> average_{};
};

// Synthetic environment for tests: two first-order velocity loops driven by the 4 actions,
//   tau_v v'     = K_v (u1 + u2 + u3 + u4) / 4 - v        (K_v = 3 m/s, tau_v = 0.3 s)
//   tau_w omega' = K_w ((u3 + u4) - (u1 + u2)) / 2 - omega (K_w = pi rad/s, tau_w = 0.2 s)
// Euler at T_s = 0.01 s; optional gain loss per wheel (actuator fault).
class FirstOrderEnv final : public Environment {
 public:
  struct Params {
    double k_v = 3.0, tau_v = 0.3, k_w = 3.14159, tau_w = 0.2, ts = 0.01;
    std::array<double, kNumControlAgents> wheel_gain{1.0, 1.0, 1.0, 1.0};
  };
  FirstOrderEnv() : FirstOrderEnv(Params{}) {}
  explicit FirstOrderEnv(const Params& p) : p_(p) {}
  EnvObservation reset(const EpisodeSpec& spec) override;
  EnvObservation step(std::span<const double, kNumControlAgents> actions) override;
  Params& params() { return p_; }

 private:
  EnvObservation observe() const;
  Params p_;
  double v_ = 0, w_ = 0, v_ref_ = 0, w_ref_ = 0;
};

}  // namespace marc::brains
