#include "marc/brains/trainer.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <span>
#include <tuple>
#include <utility>

namespace marc::brains {
namespace {

double mean_test_mse(Trainer& t, int n) {
  double s = 0;
  for (int i = 0; i < n; ++i) {
    const auto r = t.test();
    s += r.mse_v + r.mse_omega;
  }
  return s / n;
}

TEST(Trainer, LearningReducesTrackingMseOnFirstOrderEnv) {
  FirstOrderEnv env;
  LearnerParams lp;
  AgentTeam team(lp, 2013);
  TrainerParams tp;
  tp.max_episodes = 40;
  tp.test_every = 10;
  tp.seed = 11;
  Trainer trainer(team, env, tp);
  const double before = mean_test_mse(trainer, 3);
  const TrainingResult res = trainer.train();
  const double after = mean_test_mse(trainer, 3);
  std::printf("[learning] test mse before %.4f after %.4f, %d episodes, converged %d\n", before, after,
              res.learning_episodes, res.converged ? 1 : 0);
  for (const auto& r : res.curve) {
    if (r.test) {
      std::printf("[learning] after %3d episodes: test mse_v %.5f mse_w %.5f\n", r.index, r.mse_v, r.mse_omega);
    }
  }
  EXPECT_LT(after, 0.2 * before);
  // learning-curve: the last test is better than the first
  double first = -1, last = -1;
  for (const auto& r : res.curve) {
    if (!r.test) continue;
    if (first < 0) first = r.mse_v + r.mse_omega;
    last = r.mse_v + r.mse_omega;
  }
  ASSERT_GE(first, 0.0) << "no test episode in the curve";
  EXPECT_LT(last, first);
  EXPECT_LT(last, before);
}

// An environment that returns scripted tracking errors: the observation after the n-th step
// of an episode has the errors errors(n) (reset: n = 0) and ends the episode when done(n).
class ScriptedErrors final : public Environment {
 public:
  std::function<std::pair<double, double>(int)> errors;
  std::function<bool(int)> done = [](int) { return false; };
  EnvObservation reset(const EpisodeSpec&) override {
    n_ = 0;
    return observe();
  }
  EnvObservation step(std::span<const double, kNumControlAgents>) override {
    ++n_;
    return observe();
  }

 private:
  EnvObservation observe() const {
    EnvObservation o;
    std::tie(o.e_v, o.e_omega) = errors(n_);
    o.done = done(n_);
    return o;
  }
  int n_ = 0;
};

// The termination rule of SPEC §5 / thesis §6.4.1 as trainer.hpp states it: a learning episode
// ends at the first step n >= min_steps after which |e_v| < eps_v and |e_omega| < eps_omega,
// else at the horizon; test episodes and terminate_on_reach = false (marc train's setting)
// always run to the horizon (or the environment's done).
TEST(Trainer, ALearningEpisodeEndsWhenBothErrorsAreBelowEpsilon) {
  TrainerParams tp;
  tp.horizon = 200;
  tp.min_steps = 10;
  tp.eps_v = 0.02;
  tp.eps_omega = 0.03;
  ASSERT_TRUE(tp.terminate_on_reach);  // the brains default
  LearnerParams lp;
  AgentTeam team(lp, 1);
  ScriptedErrors env;
  Trainer trainer(team, env, tp);
  const EpisodeSpec spec{.test = false, .v_ref = 1.0, .omega_ref = 0.5, .seed = 3};
  const auto run = [&](std::function<std::pair<double, double>(int)> e, bool learning = true) {
    env.errors = std::move(e);
    return trainer.run_episode(spec, learning, tp.horizon);
  };

  // Reached after step 30: the episode ends there, with the MSE over the 30 steps.
  EpisodeRecord r = run([](int n) { return n < 30 ? std::pair{0.5, -0.4} : std::pair{0.01, -0.02}; });
  EXPECT_EQ(r.steps, 30);
  EXPECT_TRUE(r.reached);
  EXPECT_DOUBLE_EQ(r.mse_v, (29 * 0.25 + 0.0001) / 30);
  EXPECT_DOUBLE_EQ(r.mse_omega, (29 * 0.16 + 0.0004) / 30);
  // Signs do not matter (|e|).
  EXPECT_EQ(run([](int n) { return n < 40 ? std::pair{-0.5, 0.4} : std::pair{-0.019, 0.029}; }).steps, 40);
  // Reached from the first step: not before min_steps.
  EXPECT_EQ(run([](int) { return std::pair{0.0, 0.0}; }).steps, 10);
  // Reached only before min_steps (steps 3..8), never again: the horizon.
  r = run([](int n) { return n >= 3 && n <= 8 ? std::pair{0.0, 0.0} : std::pair{0.5, 0.5}; });
  EXPECT_EQ(r.steps, 200);
  EXPECT_FALSE(r.reached);
  // Only one of the two errors below its epsilon: the horizon.
  EXPECT_EQ(run([](int) { return std::pair{0.001, 0.5}; }).steps, 200);
  EXPECT_EQ(run([](int) { return std::pair{0.5, 0.001}; }).steps, 200);
  // At epsilon is not below it (strict <).
  r = run([](int) { return std::pair{0.02, 0.0}; });
  EXPECT_EQ(r.steps, 200);
  EXPECT_FALSE(r.reached);
  EXPECT_EQ(run([](int) { return std::pair{0.0, 0.03}; }).steps, 200);
  // Reached, then lost again before min_steps, reached for good at 50.
  EXPECT_EQ(run([](int n) { return n < 5 || n >= 50 ? std::pair{0.0, 0.0} : std::pair{0.3, 0.3}; }).steps, 50);

  // Not learning (a controller test): the whole horizon even when reached.
  r = run([](int) { return std::pair{0.0, 0.0}; }, false);
  EXPECT_EQ(r.steps, 200);
  EXPECT_TRUE(r.reached);  // (at the end)

  // The environment's done ends any episode at once, also before min_steps.
  env.done = [](int n) { return n == 4; };
  EXPECT_EQ(run([](int) { return std::pair{0.5, 0.5}; }).steps, 4);
  EXPECT_EQ(run([](int) { return std::pair{0.5, 0.5}; }, false).steps, 4);
  env.done = [](int) { return false; };

  // terminate_on_reach = false (`marc train`, train.cpp): learning episodes run the horizon.
  TrainerParams off = tp;
  off.terminate_on_reach = false;
  Trainer t2(team, env, off);
  env.errors = [](int) { return std::pair{0.0, 0.0}; };
  EXPECT_EQ(t2.run_episode(spec, true, off.horizon).steps, 200);
}

// train() applies the rule to its learning episodes (every recorded one ends at the first
// reached step after min_steps) and not to its tests.
TEST(Trainer, TrainEndsLearningEpisodesByTheRuleAndRunsTestsToTheirHorizon) {
  TrainerParams tp;
  tp.horizon = 300;
  tp.test_horizon = 120;
  tp.min_steps = 10;
  tp.max_episodes = 6;
  tp.test_every = 3;
  tp.test_episodes = 2;
  tp.xi_v = 0.0;  // never converges: all 6 episodes run
  LearnerParams lp;
  AgentTeam team(lp, 2);
  ScriptedErrors env;
  env.errors = [](int n) { return n < 25 ? std::pair{0.4, 0.1} : std::pair{0.001, 0.001}; };
  Trainer trainer(team, env, tp);
  const TrainingResult res = trainer.train();
  ASSERT_EQ(res.curve.size(), 8u);  // 6 learning + 2 tests
  for (const auto& r : res.curve) {
    if (r.test) {
      EXPECT_EQ(r.steps, 2 * 120) << "test after " << r.index;  // a test's steps: sum over its episodes
    } else {
      EXPECT_EQ(r.steps, 25) << "learning episode " << r.index;
      EXPECT_TRUE(r.reached);
    }
  }
}

// Parameter sweep used to choose the defaults (run with --gtest_also_run_disabled_tests).
TEST(Trainer, DISABLED_Sweep) {
  for (double rate : {0.05, 0.2}) {
    for (double sigma : {0.2, 0.4}) {
      for (double mom : {0.5}) {
        for (bool term : {true, false}) {
          double sum_before = 0, sum_after = 0;
          for (std::uint64_t seed = 1; seed <= 3; ++seed) {
            FirstOrderEnv env;
            LearnerParams lp;
            lp.rate = rate;
            lp.sigma = sigma;
            lp.momentum = mom;
            AgentTeam team(lp, seed);
            if (std::getenv("ER")) {
              team.ranges.e_v = std::atof(std::getenv("ER"));
              team.ranges.e_omega = std::atof(std::getenv("ER"));
            }
            TrainerParams tp;
            tp.max_episodes = 40;
            tp.test_every = 100;
            tp.terminate_on_reach = term;
            tp.seed = seed + 10;
            Trainer trainer(team, env, tp);
            sum_before += mean_test_mse(trainer, 3);
            (void)trainer.train();
            sum_after += mean_test_mse(trainer, 5);
          }
          std::printf("[sweep] rate %.3f sigma %.2f mom %.1f term %d: before %.4f after %.4f\n", rate, sigma, mom,
                      term ? 1 : 0, sum_before / 3, sum_after / 3);
        }
      }
    }
  }
}
}  // namespace
}  // namespace marc::brains
