// Online learning on the running vehicle (SPEC §1 mode 4, §5; thesis §4.3, §6.4): the schedule
// of a learning session that the distributed system runs while the mission is suspended, and
// the per-agent side of it. No plant, no DDS.
//
// Offline (`marc train`, brains::Trainer) every episode starts from a reset plant. A deployed
// rover cannot be reset, so a session here runs its episodes back to back from wherever the
// vehicle is:
//   learning episode: hold random references (v_ref, omega_ref) (Table 6.3 ranges, redrawn while
//     infeasible, with probability zero_reference_probability stand still) for `horizon` steps;
//     the agents explore (Gaussian, sigma) and update (eq. 4.6, sign-corrected);
//   test episode: the averaged policy, no exploration, through the kinematic loop to an end
//     position drawn relative to the current pose (bearing within +-test_bearing_max of the
//     heading, distance in [test_distance_min, test_distance_max]); ends at the goal or after
//     test_horizon steps. MSE(v), MSE(omega) of the episode (eq. 6.44-6.46).
// The session converges when a test is below (xi_v, xi_omega) and fails when the time budget
// (sim time since the start; the thesis's case 4 with 10 T_s shuts down after 100 s) or
// max_episodes learning episodes are used up. With test_first the starting controller is
// tested before anything is explored: a stored controller that still meets the thresholds under
// the new fault is kept as it is.
//
// Who runs what (docs/agents.md): the navigator owns the references, so it runs OnlineSession
// and announces each step's session, episode and phase in the reference; every control agent
// runs OnlineLearner for its own wheel from those announcements and computes the same episode
// MSEs from the same estimate + reference stream (in lockstep bit for bit), which the planner
// checks when it assembles the 4 agents' weights into one controller.
#pragma once

#include <cstdint>
#include <functional>
#include <numbers>
#include <optional>
#include <string>

#include "marc/brains/control_agent.hpp"
#include "marc/brains/rng.hpp"

namespace marc::brains {

// The learner settings `marc train` converges with (docs/brains.md): also the online default.
LearnerParams trained_learner_params();

// Polyak-Ruppert iterate averaging as brains::Trainer does it: the plain mean over the first
// `window` learning episodes, then an exponential average with weight 1/window.
// episode: 1-based count of learning episodes so far (1: avg = w).
void polyak_update(AgentNetwork::Weights& avg, const AgentNetwork::Weights& w, int episode, int window);

struct OnlineLearningParams {
  int horizon = 1000;          // steps per learning episode (10 s)
  int test_horizon = 3000;     // at most this many steps per test episode
  int test_every = 2;          // learning episodes between tests
  bool test_first = true;      // test the starting controller before exploring
  double xi_v = 0.04;          // (m/s)^2 test MSE thresholds (marc train's)
  double xi_omega = 0.16;      // (rad/s)^2
  double time_budget = 100.0;  // s of sim time for the whole session
  int max_episodes = 1000;     // learning episodes
  double v_ref_max = 3.0;      // m/s (Table 6.3)
  double omega_ref_max = std::numbers::pi;
  double zero_reference_probability = 0.2;
  double test_distance_min = 5.0;   // m
  double test_distance_max = 15.0;  // m
  double test_bearing_max = std::numbers::pi / 2;
  int average_episodes = 100;
  double ts = 0.01;  // s per step
  std::uint64_t seed = 1;
};

// Throws std::invalid_argument naming the bad field.
void validate(const OnlineLearningParams& p);

enum class OnlinePhase : std::uint8_t { kLearn, kTest, kConverged, kFailed };
const char* to_string(OnlinePhase p);

struct OnlineEpisode {
  OnlinePhase phase = OnlinePhase::kLearn;
  int index = 0;          // 1-based, learning and test episodes together
  int learning_done = 0;  // learning episodes finished before this one
  double v_ref = 0.0;     // learning: held references
  double omega_ref = 0.0;
  double goal_x = 0.0;  // test: end position [m]
  double goal_y = 0.0;
};

struct OnlineEpisodeResult {
  OnlineEpisode episode;
  int steps = 0;
  double mse_v = 0.0;
  double mse_omega = 0.0;
  bool goal_reached = false;
};

class OnlineSession {
 public:
  using Feasible = std::function<bool(double v_ref, double omega_ref)>;
  // feasible: can (v_ref, omega_ref) be held in steady state (empty: always).
  OnlineSession(const OnlineLearningParams& p, Feasible feasible = {});

  // The first episode, with the vehicle at (x, y) heading theta.
  const OnlineEpisode& start(double x, double y, double theta);
  // One step of the current episode: tracking errors of this step's reference against this
  // step's estimate, the kinematic loop's goal flag (test episodes) and the pose. True when the
  // episode ended with this step: episode() is then the next one (or the end: converged or
  // failed); last_result() is the one that ended.
  bool record(double e_v, double e_omega, bool goal_reached, double x, double y, double theta);

  const OnlineEpisode& episode() const { return ep_; }
  bool finished() const { return ep_.phase == OnlinePhase::kConverged || ep_.phase == OnlinePhase::kFailed; }
  const std::optional<OnlineEpisodeResult>& last_result() const { return last_; }
  const std::optional<OnlineEpisodeResult>& last_test() const { return last_test_; }
  int learning_episodes() const { return learning_done_; }
  double elapsed() const { return steps_ * p_.ts; }
  const std::string& why() const { return why_; }  // why it finished
  const OnlineLearningParams& params() const { return p_; }

 private:
  void begin(OnlinePhase phase, double x, double y, double theta);
  void finish(OnlinePhase phase, std::string why);

  OnlineLearningParams p_;
  Feasible feasible_;
  Rng rng_;
  OnlineEpisode ep_;
  std::optional<OnlineEpisodeResult> last_, last_test_;
  int learning_done_ = 0;
  long steps_ = 0;  // steps of the whole session
  int ep_steps_ = 0;
  double sv_ = 0.0, sw_ = 0.0;
  std::string why_;
};

// The per-agent side: agent k's learner, its averaged weights and the policy it executes, driven
// by the announced (session, episode, phase) of each step. Every agent computes the episode
// MSEs from what it sees, as the session does. No allocation per step.
class OnlineLearner {
 public:
  OnlineLearner(int index, const LearnerParams& params, std::uint64_t seed);

  // Starts a session from these weights (a stored controller) or, without, from random ones.
  void begin(std::uint32_t session, const std::optional<AgentNetwork::Weights>& start, int average_episodes);
  std::uint32_t session() const { return session_; }

  // One step: the announced episode/phase of this step's reference, the raw state and errors.
  // Returns the action a_t (unfiltered). kConverged / kFailed: the session's end (executes the
  // result, or 0 on failure). Episode changes reset the learner's step memory and, after a
  // learning episode, update the average.
  double step(std::uint32_t episode, OnlinePhase phase, double v_x, double omega, double e_v, double e_omega,
              const StateRanges& ranges = {});

  // The result: the averaged weights (the starting ones when nothing was explored).
  AgentNetwork::Weights result() const;
  int learning_episodes() const { return learning_done_; }
  // MSEs of the last finished test episode as this agent saw them.
  double last_test_mse_v() const { return test_mse_v_; }
  double last_test_mse_omega() const { return test_mse_w_; }
  OnlinePhase phase() const { return phase_; }
  bool filter_wanted() const { return phase_ != OnlinePhase::kLearn; }  // §6.4.2.1: tests + execution

 private:
  void end_episode();

  ControlAgent learner_;  // raw weights, explores in learning episodes
  ControlAgent exec_;     // averaged weights, tests and the result
  AgentNetwork::Weights avg_ = AgentNetwork::Weights::Zero();
  std::uint32_t session_ = 0;
  std::uint32_t episode_ = 0;
  OnlinePhase phase_ = OnlinePhase::kConverged;
  int average_episodes_ = 100;
  int learning_done_ = 0;
  int ep_steps_ = 0;
  double sv_ = 0.0, sw_ = 0.0;
  double test_mse_v_ = 0.0, test_mse_w_ = 0.0;
};

}  // namespace marc::brains
