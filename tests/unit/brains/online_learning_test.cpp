// Online learning sessions (brains::OnlineSession + brains::OnlineLearner) on the synthetic
// first-order vehicle, run the way the distributed system runs them: one schedule (the
// navigator's) announcing episode and phase each step, four learners that only see those
// announcements and the shared estimate/reference stream, the vehicle never reset.
#include "marc/brains/online_learning.hpp"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <functional>
#include <numbers>

#include "marc/brains/trainer.hpp"

namespace marc::brains {
namespace {

// FirstOrderEnv's velocities integrated into a pose, with the references the navigator would
// give: held (v_ref, omega_ref) in learning episodes, a pursuit law to the goal in tests.
struct Harness {
  FirstOrderEnv env;
  EnvObservation o;  // v_x, omega of the current step
  double x = 0, y = 0, theta = 0;
  std::array<OnlineLearner, kNumControlAgents> agents;
  int steps = 0;
  std::array<double, 4> last_action{};

  explicit Harness(const LearnerParams& lp, std::uint64_t seed = 7)
      : agents{OnlineLearner(0, lp, seed + 1), OnlineLearner(1, lp, seed + 2), OnlineLearner(2, lp, seed + 3),
               OnlineLearner(3, lp, seed + 4)} {
    o = env.reset(EpisodeSpec{});
  }

  struct Ref {
    double v = 0, w = 0;
    bool reached = false;
  };
  Ref reference(const OnlineEpisode& ep) const {
    Ref r;
    if (ep.phase == OnlinePhase::kLearn) return {ep.v_ref, ep.omega_ref, false};
    if (ep.phase != OnlinePhase::kTest) return r;
    const double dx = ep.goal_x - x, dy = ep.goal_y - y;
    const double d = std::hypot(dx, dy);
    double e = std::atan2(dy, dx) - theta;
    e = std::atan2(std::sin(e), std::cos(e));
    r.v = std::min(1.5, 0.5 * d) * std::max(0.0, std::cos(e));
    r.w = std::clamp(2.0 * e, -2.0, 2.0);
    r.reached = d < 0.5;
    return r;
  }

  // Runs the session to its end (bounded); returns the number of steps. on_end: called with the
  // session after each episode that ends.
  int run(OnlineSession& s, std::uint32_t session, const std::optional<AgentNetwork::Weights>& start, int max_steps,
          int average_episodes = 100, const std::function<void(const OnlineSession&)>& on_end = {}) {
    for (auto& a : agents) a.begin(session, start, average_episodes);
    s.start(x, y, theta);
    int n = 0;
    while (!s.finished() && n < max_steps) {
      const OnlineEpisode ep = s.episode();
      const Ref r = reference(ep);
      const double e_v = r.v - o.v_x, e_w = r.w - o.omega;
      std::array<double, kNumControlAgents> a{};
      for (int k = 0; k < kNumControlAgents; ++k) {
        a[static_cast<std::size_t>(k)] = agents[static_cast<std::size_t>(k)].step(static_cast<std::uint32_t>(ep.index),
                                                                                  ep.phase, o.v_x, o.omega, e_v, e_w);
      }
      if (s.record(e_v, e_w, r.reached, x, y, theta) && on_end) on_end(s);
      o = env.step(a);
      theta += o.omega * 0.01;
      x += o.v_x * std::cos(theta) * 0.01;
      y += o.v_x * std::sin(theta) * 0.01;
      ++n;
    }
    // The announcement of the end reaches the agents with the next step.
    for (auto& ag : agents)
      (void)ag.step(static_cast<std::uint32_t>(s.episode().index), s.episode().phase, o.v_x, o.omega, 0, 0);
    return n;
  }
};

AgentNetwork::Weights weights_of(const OnlineLearner& l) { return l.result(); }

TEST(OnlineSession, ParametersAreValidatedByName) {
  OnlineLearningParams p;
  p.horizon = 0;
  EXPECT_THROW({ OnlineSession s(p); }, std::invalid_argument);
  p = {};
  p.time_budget = 0;
  try {
    OnlineSession s(p);
    FAIL() << "accepted a zero budget";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("time_budget"), std::string::npos) << e.what();
  }
  p = {};
  p.test_distance_max = 1.0;  // < min
  EXPECT_THROW({ OnlineSession s(p); }, std::invalid_argument);
}

TEST(OnlineSession, AStartingControllerThatMeetsTheThresholdsIsKeptWithoutExploring) {
  OnlineLearningParams p;
  p.xi_v = 1.0;  // generous: the test passes
  p.xi_omega = 1.0;
  OnlineSession s(p);
  const auto& first = s.start(0, 0, 0);
  EXPECT_EQ(first.phase, OnlinePhase::kTest);
  EXPECT_EQ(first.index, 1);
  int n = 0;
  while (!s.record(0.1, 0.1, n == 99, 0, 0, 0)) ++n;
  EXPECT_EQ(n, 99);  // the test ended at the goal flag
  EXPECT_EQ(s.episode().phase, OnlinePhase::kConverged);
  EXPECT_EQ(s.learning_episodes(), 0);
  ASSERT_TRUE(s.last_test());
  EXPECT_DOUBLE_EQ(s.last_test()->mse_v, 0.01);
  EXPECT_EQ(s.last_test()->steps, 100);
}

TEST(OnlineSession, LearningEpisodesAlternateWithTestsUntilTheBudgetIsUsedUp) {
  OnlineLearningParams p;
  p.test_first = false;
  p.horizon = 100;
  p.test_every = 2;
  p.test_horizon = 50;
  p.time_budget = 5.0;  // 500 steps
  OnlineSession s(p);
  s.start(0, 0, 0);
  std::vector<OnlinePhase> seen{s.episode().phase};
  long steps = 0;
  while (!s.finished() && steps < 10000) {
    ++steps;
    if (s.record(1.0, 1.0, false, 0, 0, 0)) seen.push_back(s.episode().phase);
  }
  EXPECT_EQ(steps, 500);
  EXPECT_DOUBLE_EQ(s.elapsed(), 5.0);
  EXPECT_EQ(s.episode().phase, OnlinePhase::kFailed);
  EXPECT_NE(s.why().find("time budget"), std::string::npos) << s.why();
  // 100 + 100 learn, 50 test, 100 + 100 learn, 50 test: the budget ends exactly there.
  const std::vector<OnlinePhase> expect{OnlinePhase::kLearn, OnlinePhase::kLearn, OnlinePhase::kTest,
                                        OnlinePhase::kLearn, OnlinePhase::kLearn, OnlinePhase::kTest,
                                        OnlinePhase::kFailed};
  EXPECT_EQ(seen, expect);
  EXPECT_EQ(s.learning_episodes(), 4);
}

TEST(OnlineSession, MaxEpisodesEndsTheSessionAsFailed) {
  OnlineLearningParams p;
  p.test_first = false;
  p.horizon = 10;
  p.test_every = 1;
  p.test_horizon = 10;
  p.max_episodes = 3;
  OnlineSession s(p);
  s.start(0, 0, 0);
  int steps = 0;
  while (!s.finished() && steps < 1000) {
    ++steps;
    (void)s.record(1.0, 1.0, false, 0, 0, 0);
  }
  EXPECT_EQ(s.episode().phase, OnlinePhase::kFailed);
  EXPECT_EQ(s.learning_episodes(), 3);
  EXPECT_EQ(steps, 60);  // 3 x (10 learn + 10 test)
  EXPECT_NE(s.why().find("3 learning episodes"), std::string::npos) << s.why();
}

TEST(OnlineSession, ReferencesAreFeasibleAndTestGoalsLieAroundTheVehicle) {
  OnlineLearningParams p;
  p.test_first = false;
  p.horizon = 1;
  p.test_every = 1;
  p.test_horizon = 1;
  p.max_episodes = 400;
  p.time_budget = 1e4;
  p.zero_reference_probability = 0.25;
  p.test_distance_min = 5;
  p.test_distance_max = 15;
  p.test_bearing_max = std::numbers::pi / 4;
  OnlineSession s(p, [](double v, double w) { return std::abs(v) + std::abs(w) <= 2.0; });
  s.start(0, 0, 0);
  int learn = 0, zero = 0, tests = 0;
  double x = 3, y = -2, th = 1.0;
  for (int i = 0; i < 2000 && !s.finished(); ++i) {
    const OnlineEpisode e = s.episode();
    if (e.phase == OnlinePhase::kLearn) {
      ++learn;
      EXPECT_LE(std::abs(e.v_ref) + std::abs(e.omega_ref), 2.0 + 1e-12);
      if (e.v_ref == 0.0 && e.omega_ref == 0.0) ++zero;
    } else if (e.phase == OnlinePhase::kTest && e.index > 2) {
      ++tests;
      const double d = std::hypot(e.goal_x - x, e.goal_y - y);
      EXPECT_GE(d, 5.0 - 1e-9);
      EXPECT_LE(d, 15.0 + 1e-9);
      double b = std::atan2(e.goal_y - y, e.goal_x - x) - th;
      b = std::atan2(std::sin(b), std::cos(b));
      EXPECT_LE(std::abs(b), std::numbers::pi / 4 + 1e-9);
    }
    (void)s.record(1.0, 1.0, false, x, y, th);  // the next episode starts from this pose
  }
  EXPECT_EQ(learn, 400);
  EXPECT_GT(tests, 300);
  EXPECT_GT(zero, 60);  // ~25 % of 400
  EXPECT_LT(zero, 140);
}

TEST(OnlineLearner, TheFourAgentsSeeTheSessionsTestMseAndOnlyLearningEpisodesChangeTheWeights) {
  LearnerParams lp;  // the FirstOrderEnv settings of the trainer tests
  Harness h(lp);
  OnlineLearningParams p;
  p.test_first = false;
  p.horizon = 300;
  p.test_every = 2;
  p.test_horizon = 500;
  p.time_budget = 60;
  p.xi_v = 1e-6;  // unreachable: the session runs to its budget
  p.xi_omega = 1e-6;
  p.test_distance_min = 2;
  p.test_distance_max = 4;
  p.v_ref_max = 1.5;
  p.omega_ref_max = 1.0;
  OnlineSession s(p);
  std::array<AgentNetwork::Weights, 4> before;
  for (int k = 0; k < 4; ++k) before[static_cast<std::size_t>(k)] = weights_of(h.agents[static_cast<std::size_t>(k)]);
  const int n = h.run(s, 1, std::nullopt, 100000);
  EXPECT_EQ(n, 6000);
  EXPECT_EQ(s.episode().phase, OnlinePhase::kFailed);
  ASSERT_TRUE(s.last_test());
  for (auto& a : h.agents) {
    EXPECT_EQ(a.learning_episodes(), s.learning_episodes());
    // Same stream, same arithmetic: equal bit for bit.
    EXPECT_EQ(a.last_test_mse_v(), s.last_test()->mse_v);
    EXPECT_EQ(a.last_test_mse_omega(), s.last_test()->mse_omega);
    EXPECT_EQ(a.phase(), OnlinePhase::kFailed);
  }
  for (int k = 0; k < 4; ++k) {
    EXPECT_GT((weights_of(h.agents[static_cast<std::size_t>(k)]) - before[static_cast<std::size_t>(k)]).norm(), 1e-3)
        << "agent " << k << " did not learn";
  }
}

TEST(OnlineLearner, ATestFirstSessionThatConvergesReturnsTheStartingWeights) {
  Harness h(LearnerParams{});
  AgentNetwork::Weights start = AgentNetwork::Weights::Constant(0.01);
  OnlineLearningParams p;
  p.xi_v = 100;
  p.xi_omega = 100;
  p.test_distance_min = 1;
  p.test_distance_max = 2;
  OnlineSession s(p);
  h.run(s, 3, start, 100000);
  EXPECT_EQ(s.episode().phase, OnlinePhase::kConverged);
  for (auto& a : h.agents) {
    EXPECT_EQ(a.session(), 3u);
    EXPECT_EQ(a.learning_episodes(), 0);
    EXPECT_EQ(a.result(), start);
    EXPECT_EQ(a.phase(), OnlinePhase::kConverged);
  }
}

TEST(OnlineLearner, OnlineLearningImprovesTheTestMseOnTheFirstOrderVehicle) {
  Harness h(LearnerParams{});
  OnlineLearningParams p;
  p.test_first = true;  // the first test measures the random starting policy
  p.horizon = 400;
  p.test_every = 4;
  p.test_horizon = 800;
  p.time_budget = 1000;
  p.xi_v = 0.02;
  p.xi_omega = 0.05;
  p.v_ref_max = 1.5;
  p.omega_ref_max = 1.0;
  p.zero_reference_probability = 0.2;
  p.test_distance_min = 2;
  p.test_distance_max = 4;
  p.average_episodes = 20;
  OnlineSession s(p);
  std::vector<double> tests;
  h.run(s, 1, std::nullopt, 100000, p.average_episodes, [&tests](const OnlineSession& session) {
    if (session.last_result()->episode.phase == OnlinePhase::kTest) {
      tests.push_back(session.last_result()->mse_v + session.last_result()->mse_omega);
    }
  });
  ASSERT_GE(tests.size(), 2u);
  std::printf("[online] %zu tests, first %.4f last %.4f, %d learning episodes, %s (%s)\n", tests.size(), tests.front(),
              tests.back(), s.learning_episodes(), to_string(s.episode().phase), s.why().c_str());
  EXPECT_LT(tests.back(), 0.5 * tests.front());
}

}  // namespace
}  // namespace marc::brains
