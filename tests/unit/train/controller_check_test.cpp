// The simulated test before a controller drives (issue 23 §2): what it passes and what it refuses.
#include "marc/train/controller_check.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>

#include "marc/brains/rng.hpp"
#include "marc/train/train.hpp"
#include "support/trained.hpp"

namespace marc::train {
namespace {

void print(const char* what, const ControllerCheck& c, double ms) {
  std::printf("[check] %-28s MSE v %8.4f  omega %8.4f  steps %5d  %s  %.0f ms\n", what, c.mse_v, c.mse_omega, c.steps,
              c.passed ? "passed " : "refused", ms);
}

ControllerCheck timed(const char* what, const brains::Controller& c) {
  const auto t0 = std::chrono::steady_clock::now();
  const ControllerCheck r = check_controller(c);
  print(what, r, std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
  return r;
}

// Figures (MSE v / omega, 2026-12-24, seed 1's 3 test goals, ~20 ms each): trained 0.036 / 0.107;
// wheel 2's agent with its output reversed 9.2 / 0.38; every agent's 9.8 / 11.5; zero weights
// 5.2 / 5.5; random +-2 8.7 / 3.8; all +100 11.8 / 9.6. The bounds 0.15 / 1.0 sit 4x / 9x above
// the trained controller and 25x below the nearest refused one.
TEST(ControllerCheck, PassesALearnedControllerAndRefusesOnesThatCannotDrive) {
  const brains::Controller good = test::trained_controller();
  const ControllerCheck g = timed("trained (seed 3)", good);
  EXPECT_TRUE(g.passed) << g.message;
  EXPECT_TRUE(g.message.empty());
  EXPECT_LT(g.mse_v, 0.15 / 2);
  EXPECT_GT(g.steps, 0);
  // Deterministic: the same figures again.
  const ControllerCheck again = check_controller(good);
  EXPECT_EQ(again.mse_v, g.mse_v);
  EXPECT_EQ(again.mse_omega, g.mse_omega);
  EXPECT_EQ(again.steps, g.steps);

  // Agent k's output layer (w2, b2: the last 5 of its 25 weights) reversed.
  auto reversed = [&](std::initializer_list<int> agents) {
    brains::Controller c = good;
    for (const int k : agents) {
      const std::size_t end = (static_cast<std::size_t>(k) + 1) * brains::Controller::kWeightsPerAgent;
      for (std::size_t i = end - 5; i < end; ++i) c.weights[i] = -c.weights[i];
    }
    return c;
  };
  brains::Controller zero = good;
  for (double& w : zero.weights) w = 0.0;
  brains::Rng rng(11);
  brains::Controller random = good;
  for (double& w : random.weights) w = rng.uniform(-2.0, 2.0);
  brains::Controller saturated = good;
  for (double& w : saturated.weights) w = 100.0;
  for (const auto& [what, c] : {std::pair<const char*, brains::Controller>{"wheel 2 reversed", reversed({1})},
                                {"all reversed", reversed({0, 1, 2, 3})},
                                {"zero weights", zero},
                                {"random in +-2", random},
                                {"all +100", saturated}}) {
    const ControllerCheck r = timed(what, c);
    EXPECT_FALSE(r.passed) << what;
    EXPECT_GT(r.steps, 0) << what;
    EXPECT_NE(r.message.find("failed its simulated test on the nominal rover: MSE v"), std::string::npos) << r.message;
    EXPECT_NE(r.message.find("'" + good.id + "'"), std::string::npos) << r.message;
  }

  // A weight out of bounds is refused before anything is simulated, with load_controller's words.
  brains::Controller huge = good;
  huge.weights[37] = 1e300;
  const ControllerCheck h = timed("one weight 1e300", huge);
  EXPECT_FALSE(h.passed);
  EXPECT_EQ(h.steps, 0);
  EXPECT_NE(h.message.find("weight 37 (agent 2)"), std::string::npos) << h.message;

  // The bounds are options: the trained controller fails a bound below its own figure.
  ControllerCheckOptions strict;
  strict.max_mse_v = g.mse_v / 2;
  EXPECT_FALSE(check_controller(good, strict).passed);
}

}  // namespace
}  // namespace marc::train
