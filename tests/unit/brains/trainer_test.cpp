#include "marc/brains/trainer.hpp"

#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>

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
  std::printf("[learning] test mse before %.4f after %.4f, %d episodes, converged %d\n", before,
              after, res.learning_episodes, res.converged ? 1 : 0);
  for (const auto& r : res.curve) {
    if (r.test) {
      std::printf("[learning] after %3d episodes: test mse_v %.5f mse_w %.5f\n", r.index, r.mse_v,
                  r.mse_omega);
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
          std::printf("[sweep] rate %.3f sigma %.2f mom %.1f term %d: before %.4f after %.4f\n",
                      rate, sigma, mom, term ? 1 : 0, sum_before / 3, sum_after / 3);
        }
      }
    }
  }
}
}  // namespace
}  // namespace marc::brains
