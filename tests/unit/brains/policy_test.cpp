#include <gtest/gtest.h>

#include <limits>

#include <cmath>
#include <filesystem>

#include "marc/brains/control_agent.hpp"
#include "marc/brains/controller.hpp"
#include "marc/brains/policy_network.hpp"
#include "support/alloc_counter.hpp"

namespace marc::brains {
namespace {

TEST(Policy, NormalisationUsesTable63Ranges) {
  const PolicyInput s = normalize_state(1.5, std::numbers::pi / 2, -3.0, 10.0, StateRanges::thesis_table_6_3());
  EXPECT_DOUBLE_EQ(s(0), 1.0);
  EXPECT_DOUBLE_EQ(s(1), 0.5);
  EXPECT_DOUBLE_EQ(s(2), 0.5);
  EXPECT_DOUBLE_EQ(s(3), -0.5);
  EXPECT_DOUBLE_EQ(s(4), 1.0);  // 10 rad/s beyond 2 pi: clamped
}

TEST(Policy, GradientMatchesFiniteDifferences) {
  Rng rng(5);
  AgentNetwork net;
  net.init_random(rng, 0.8);
  for (int trial = 0; trial < 5; ++trial) {
    PolicyInput s;
    s << 1.0, rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1);
    const auto g = net.gradient(s);
    const auto w0 = net.weights();
    for (int i = 0; i < AgentNetwork::kNumWeights; ++i) {
      const double h = 1e-6;
      auto wp = w0;
      auto wm = w0;
      wp(i) += h;
      wm(i) -= h;
      net.set_weights(wp);
      const double fp = net.forward(s);
      net.set_weights(wm);
      const double fm = net.forward(s);
      EXPECT_NEAR(g(i), (fp - fm) / (2 * h), 1e-8) << "weight " << i;
    }
    net.set_weights(w0);
  }
}

// One update is a gradient step on 0.5 (target - a_bar)^2: with rate small, the new output
// moves toward the target by ~ rate * delta * |grad|^2.
TEST(Policy, TrainStepMovesTowardTarget) {
  Rng rng(6);
  AgentNetwork net;
  net.init_random(rng, 0.5);
  PolicyInput s;
  s << 1.0, 0.3, -0.2, 0.5, 0.1;
  const double before = net.forward(s);
  const double target = before + 0.5;
  const auto g = net.gradient(s);
  const double rate = 1e-3;
  net.train_toward(s, target, rate, 0.0);
  const double after = net.forward(s);
  EXPECT_GT(after, before);
  EXPECT_NEAR(after - before, rate * 0.5 * g.squaredNorm(), 1e-5);
  // momentum: a second step with the same error goes further than the first
  AgentNetwork a = net, b = net;
  a.reset_momentum();
  b.reset_momentum();
  a.train_toward(s, target, rate, 0.0);
  a.train_toward(s, target, rate, 0.0);
  b.train_toward(s, target, rate, 0.9);
  b.train_toward(s, target, rate, 0.9);
  EXPECT_GT(b.forward(s), a.forward(s));
}

TEST(Policy, UpdateOnlyWhenRewardDoesNotDecrease) {
  LearnerParams p;
  ControlAgent agent(0, p, 42);
  PolicyInput s;
  s << 1.0, 0.1, 0.0, 0.2, 0.0;
  (void)agent.step(s, -1.0, true);
  (void)agent.step(s, -2.0, true);  // worse: no update
  EXPECT_EQ(agent.updates(), 0u);
  (void)agent.step(s, -1.5, true);  // better: update
  EXPECT_EQ(agent.updates(), 1u);
  (void)agent.step(s, -1.5, true);  // equal: update (delta_r >= 0)
  EXPECT_EQ(agent.updates(), 2u);
  (void)agent.step(s, 0.0, false);  // executing: no learning
  EXPECT_EQ(agent.updates(), 2u);
}

TEST(Policy, ExplorationIsSeededAndClipped) {
  LearnerParams p;
  p.sigma = 5.0;  // large: most actions clip
  AgentTeam a(p, 7), b(p, 7), c(p, 8);
  std::array<double, 4> xa{}, xb{}, xc{};
  bool differs = false;
  for (int t = 0; t < 200; ++t) {
    a.step(0.5, 0.1, 0.2, -0.1, true, xa);
    b.step(0.5, 0.1, 0.2, -0.1, true, xb);
    c.step(0.5, 0.1, 0.2, -0.1, true, xc);
    EXPECT_EQ(xa, xb);
    for (int k = 0; k < 4; ++k) {
      EXPECT_LE(std::fabs(xa[static_cast<std::size_t>(k)]), 1.0);
      differs = differs || xa[static_cast<std::size_t>(k)] != xc[static_cast<std::size_t>(k)];
    }
  }
  EXPECT_TRUE(differs);
}

TEST(Policy, ControllerSaveLoadReproducesActions) {
  LearnerParams p;
  AgentTeam team(p, 3);
  std::array<double, 4> act{};
  for (int t = 0; t < 500; ++t) {
    team.step(std::sin(t * 0.01), 0.2, 0.3 * std::cos(t * 0.03), -0.1, true, act);
  }
  Controller c = export_controller(team, "c1");
  c.provenance.created_utc = "2026-01-01T00:00:00Z";
  c.provenance.fault_signature = {1, 1, 1, 1, 1, 1, 2};
  c.metrics = {.learning_episodes = 12, .mse_v = 0.001234567890123, .mse_omega = 1e-17, .converged = true};
  const auto file = std::filesystem::temp_directory_path() / "marc_brains_controller_test.json";
  save_controller(c, file);
  const Controller back = load_controller_file(file);
  EXPECT_EQ(back, c);
  AgentTeam fresh(p, 99);
  load_controller(back, fresh);
  std::array<double, 4> a1{}, a2{};
  for (int t = 0; t < 100; ++t) {
    const double v = 0.02 * t - 1.0;
    team.step(v, -0.3, 0.5 - v, 0.2, false, a1);
    fresh.step(v, -0.3, 0.5 - v, 0.2, false, a2);
    ASSERT_EQ(a1, a2) << t;  // bit-identical
  }
  std::filesystem::remove(file);
  EXPECT_THROW(controller_from_json("{\"id\": \"x\"}"), std::runtime_error);
  Controller bad = c;
  bad.weights.resize(10);
  EXPECT_THROW(controller_from_json(to_json(bad)), std::invalid_argument);
  // Weights of 1e300 (issue 23 §2: accepted and driven before) are refused, naming the weight,
  // wherever the controller is read or loaded; the team keeps what it had.
  Controller huge = c;
  huge.weights[37] = 1e300;
  try {
    controller_from_json(to_json(huge));
    FAIL() << "a weight of 1e300 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("weight 37 (agent 2) is"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("finite within +-100"), std::string::npos) << e.what();
  }
  EXPECT_THROW(load_controller(huge, fresh), std::invalid_argument);
  huge.weights[37] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(load_controller(huge, fresh.agent(1)), std::invalid_argument);
  std::array<double, 4> a3{};
  fresh.step(0.1, -0.3, 0.4, 0.2, false, a2);
  team.step(0.1, -0.3, 0.4, 0.2, false, a3);
  EXPECT_EQ(a2, a3);  // still the controller loaded before
}

TEST(Policy, OneTeamStepDoesNotAllocate) {
  LearnerParams p;
  AgentTeam team(p, 1);
  std::array<double, 4> act{};
  team.step(0.1, 0.0, 0.5, 0.1, true, act);
  marc::test::AllocationScope scope;
  for (int t = 0; t < 100; ++t) team.step(0.1 + 0.001 * t, 0.0, 0.5 - 0.002 * t, 0.1, true, act);
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace marc::brains
