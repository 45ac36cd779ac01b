#include "marc/brains/online_learning.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "marc/brains/trainer.hpp"  // kMaxReferenceDraws

namespace marc::brains {

LearnerParams trained_learner_params() {
  LearnerParams p;
  p.rate = 0.003;
  p.momentum = 0.0;
  p.sigma = 0.1;
  return p;
}

void polyak_update(AgentNetwork::Weights& avg, const AgentNetwork::Weights& w, int episode, int window) {
  if (episode <= 1) {
    avg = w;
    return;
  }
  const double lambda = 1.0 / std::min(episode, std::max(window, 1));
  avg += lambda * (w - avg);
}

void validate(const OnlineLearningParams& p) {
  auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("online learning: ") + what);
  };
  need(p.horizon >= 1, "horizon must be >= 1 step");
  need(p.test_horizon >= 1, "test_horizon must be >= 1 step");
  need(p.test_every >= 1, "test_every must be >= 1");
  need(p.xi_v > 0.0 && p.xi_omega > 0.0, "xi_v and xi_omega must be > 0");
  need(p.time_budget > 0.0, "time_budget must be > 0 s");
  need(p.max_episodes >= 0, "max_episodes must be >= 0");
  need(p.v_ref_max >= 0.0 && p.omega_ref_max >= 0.0, "v_ref_max and omega_ref_max must be >= 0");
  need(p.zero_reference_probability >= 0.0 && p.zero_reference_probability <= 1.0,
       "zero_reference_probability must be in [0, 1]");
  need(p.test_distance_min > 0.0 && p.test_distance_max >= p.test_distance_min,
       "test distances must satisfy 0 < test_distance_min <= test_distance_max");
  need(p.test_bearing_max >= 0.0 && p.test_bearing_max <= std::numbers::pi, "test_bearing_max must be in [0, pi]");
  need(p.ts > 0.0, "ts must be > 0 s");
}

const char* to_string(OnlinePhase p) {
  switch (p) {
    case OnlinePhase::kLearn:
      return "learn";
    case OnlinePhase::kTest:
      return "test";
    case OnlinePhase::kConverged:
      return "converged";
    case OnlinePhase::kFailed:
      return "failed";
  }
  return "?";
}

// ---- OnlineSession ----------------------------------------------------------------------------

OnlineSession::OnlineSession(const OnlineLearningParams& p, Feasible feasible)
    : p_(p), feasible_(std::move(feasible)), rng_(p.seed) {
  validate(p_);
}

const OnlineEpisode& OnlineSession::start(double x, double y, double theta) {
  learning_done_ = 0;
  steps_ = 0;
  ep_ = OnlineEpisode{};
  last_.reset();
  last_test_.reset();
  why_.clear();
  begin(p_.test_first ? OnlinePhase::kTest : OnlinePhase::kLearn, x, y, theta);
  return ep_;
}

void OnlineSession::begin(OnlinePhase phase, double x, double y, double theta) {
  if (phase == OnlinePhase::kLearn && learning_done_ >= p_.max_episodes) {
    finish(OnlinePhase::kFailed,
           "no test below the thresholds after " + std::to_string(learning_done_) + " learning episodes");
    return;
  }
  OnlineEpisode e;
  e.phase = phase;
  e.index = ep_.index + 1;
  e.learning_done = learning_done_;
  if (phase == OnlinePhase::kLearn) {
    // As brains::Trainer draws them (Table 6.3 ranges, infeasible ones redrawn).
    for (int i = 0; i < kMaxReferenceDraws; ++i) {
      e.v_ref = rng_.uniform(-p_.v_ref_max, p_.v_ref_max);
      e.omega_ref = rng_.uniform(-p_.omega_ref_max, p_.omega_ref_max);
      if (!feasible_ || feasible_(e.v_ref, e.omega_ref)) break;
    }
    if (p_.zero_reference_probability > 0.0 && rng_.uniform() < p_.zero_reference_probability) {
      e.v_ref = 0.0;
      e.omega_ref = 0.0;
    }
  } else {
    const double bearing = theta + rng_.uniform(-p_.test_bearing_max, p_.test_bearing_max);
    const double dist = rng_.uniform(p_.test_distance_min, p_.test_distance_max);
    e.goal_x = x + dist * std::cos(bearing);
    e.goal_y = y + dist * std::sin(bearing);
  }
  ep_ = e;
  ep_steps_ = 0;
  sv_ = 0.0;
  sw_ = 0.0;
}

void OnlineSession::finish(OnlinePhase phase, std::string why) {
  OnlineEpisode e;
  e.phase = phase;
  e.index = ep_.index + 1;
  e.learning_done = learning_done_;
  ep_ = e;
  why_ = std::move(why);
}

bool OnlineSession::record(double e_v, double e_omega, bool goal_reached, double x, double y, double theta) {
  if (finished()) return false;
  ++steps_;
  ++ep_steps_;
  sv_ += e_v * e_v;
  sw_ += e_omega * e_omega;
  const bool is_test = ep_.phase == OnlinePhase::kTest;
  const bool over = is_test ? (goal_reached || ep_steps_ >= p_.test_horizon) : ep_steps_ >= p_.horizon;
  const bool out_of_time = elapsed() >= p_.time_budget - 1e-9;
  if (!over && !out_of_time) return false;

  OnlineEpisodeResult r;
  r.episode = ep_;
  r.steps = ep_steps_;
  r.mse_v = sv_ / ep_steps_;
  r.mse_omega = sw_ / ep_steps_;
  r.goal_reached = is_test && goal_reached;
  last_ = r;
  if (is_test && over) {
    last_test_ = r;
    if (r.mse_v < p_.xi_v && r.mse_omega < p_.xi_omega) {
      finish(OnlinePhase::kConverged,
             "test MSE below the thresholds after " + std::to_string(learning_done_) + " learning episodes");
      return true;
    }
  }
  if (!is_test) ++learning_done_;  // (one cut by the budget too: the agents count it as they saw it)
  if (out_of_time) {
    char budget[32];
    (void)std::snprintf(budget, sizeof budget, "%.1f", p_.time_budget);
    finish(OnlinePhase::kFailed, std::string("time budget of ") + budget + " s used up after " +
                                     std::to_string(learning_done_) + " learning episodes");
    return true;
  }
  const bool test_next = !is_test && learning_done_ % p_.test_every == 0;
  begin(test_next ? OnlinePhase::kTest : OnlinePhase::kLearn, x, y, theta);
  return true;
}

// ---- OnlineLearner ----------------------------------------------------------------------------

OnlineLearner::OnlineLearner(int index, const LearnerParams& params, std::uint64_t seed)
    : learner_(index, params, seed), exec_(index, params, seed ^ 0x6f6e6c696e65ULL) {}

void OnlineLearner::begin(std::uint32_t session, const std::optional<AgentNetwork::Weights>& start,
                          int average_episodes) {
  if (start) learner_.network().set_weights(*start);
  // (without: the learner keeps the random weights it was built with)
  avg_ = learner_.network().weights();
  exec_.network().set_weights(avg_);
  learner_.reset_episode();
  exec_.reset_episode();
  session_ = session;
  episode_ = 0;
  phase_ = OnlinePhase::kLearn;
  average_episodes_ = average_episodes;
  learning_done_ = 0;
  ep_steps_ = 0;
  sv_ = sw_ = 0.0;
  test_mse_v_ = test_mse_w_ = 0.0;
}

void OnlineLearner::end_episode() {
  if (ep_steps_ == 0) return;
  if (phase_ == OnlinePhase::kLearn) {
    ++learning_done_;
    polyak_update(avg_, learner_.network().weights(), learning_done_, average_episodes_);
  } else if (phase_ == OnlinePhase::kTest) {
    test_mse_v_ = sv_ / ep_steps_;
    test_mse_w_ = sw_ / ep_steps_;
  }
}

double OnlineLearner::step(std::uint32_t episode, OnlinePhase phase, double v_x, double omega, double e_v,
                           double e_omega, const StateRanges& ranges) {
  if (episode != episode_) {
    end_episode();
    episode_ = episode;
    phase_ = phase;
    ep_steps_ = 0;
    sv_ = sw_ = 0.0;
    learner_.reset_episode();
    exec_.reset_episode();
    // Tests and the result run the averaged policy (as brains::Trainer tests it).
    if (phase != OnlinePhase::kLearn) exec_.network().set_weights(result());
  }
  const PolicyInput s = normalize_state(v_x, omega, e_v, e_omega, ranges);
  double a = 0.0;
  switch (phase_) {
    case OnlinePhase::kLearn:
      a = learner_.step(s, shared_reward(e_v, e_omega), true);
      break;
    case OnlinePhase::kTest:
    case OnlinePhase::kConverged:
      a = exec_.step(s, 0.0, false);
      break;
    case OnlinePhase::kFailed:
      a = 0.0;
      break;
  }
  if (phase_ == OnlinePhase::kLearn || phase_ == OnlinePhase::kTest) {
    ++ep_steps_;
    sv_ += e_v * e_v;
    sw_ += e_omega * e_omega;
  }
  return a;
}

AgentNetwork::Weights OnlineLearner::result() const { return avg_; }

}  // namespace marc::brains
