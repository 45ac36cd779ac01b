// PlantEnvironment: learning episodes hold the random reference, test episodes run the
// kinematic loop to a random goal and end at the goal flag, faults persist across episodes,
// infeasible references are refused; the plant -> monitor glue.
#include "marc/train/plant_environment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "marc/train/monitor_input.hpp"
#include "support/alloc_counter.hpp"

namespace marc::train {
namespace {

// Drives the environment with Fbl (the baseline needs no learning) for `steps` steps.
brains::EnvObservation drive_fbl(PlantEnvironment& env, int steps, int* taken = nullptr) {
  brains::EnvObservation o{};
  int n = 0;
  for (; n < steps && !o.done; ++n) {
    const plant::Motor4 u = env.simulation().fbl_action();
    const std::array<double, brains::kNumControlAgents> a{u[0], u[1], u[2], u[3]};
    o = env.step(a);
  }
  if (taken != nullptr) *taken = n;
  return o;
}

TEST(PlantEnvironment, LearningEpisodeHoldsTheReferenceAndObservesTheEstimate) {
  PlantEnvironment env;
  brains::EpisodeSpec spec;
  spec.v_ref = 1.1;
  spec.omega_ref = -0.4;
  spec.seed = 7;
  const brains::EnvObservation o0 = env.reset(spec);
  EXPECT_DOUBLE_EQ(o0.e_v, 1.1);  // at rest
  EXPECT_DOUBLE_EQ(o0.e_omega, -0.4);
  const brains::EnvObservation o = drive_fbl(env, 800);
  const plant::StepOutput& out = env.simulation().output();
  EXPECT_FALSE(o.done);
  EXPECT_EQ(out.reference.v_ref, 1.1);
  EXPECT_EQ(out.reference.omega_ref, -0.4);
  // What the agents see is the EKF estimate, not the truth.
  EXPECT_EQ(o.v_x, out.estimate[plant::kVx]);
  EXPECT_EQ(o.omega, out.estimate[plant::kOmega]);
  EXPECT_NE(o.v_x, out.truth[plant::kVx]);
  EXPECT_DOUBLE_EQ(o.e_v, 1.1 - o.v_x);
  EXPECT_NEAR(out.truth[plant::kVx], 1.1, 0.1);
  EXPECT_NEAR(out.truth[plant::kOmega], -0.4, 0.1);
}

TEST(PlantEnvironment, TestEpisodeDrivesToARandomGoalAndEndsThere) {
  PlantEnvironment env;
  brains::EpisodeSpec spec;
  spec.test = true;
  spec.seed = 11;
  (void)env.reset(spec);
  const double gx = env.goal_x();
  const double gy = env.goal_y();
  const double dist = std::hypot(gx, gy);
  EXPECT_GE(dist, env.config().test_distance_min);
  EXPECT_LE(dist, env.config().test_distance_max);
  EXPECT_LE(std::abs(std::atan2(gy, gx)), env.config().test_bearing_max + 1e-12);
  int steps = 0;
  const brains::EnvObservation o = drive_fbl(env, 4000, &steps);
  EXPECT_TRUE(o.done) << "Fbl did not reach (" << gx << ", " << gy << ")";
  EXPECT_LT(steps, 3000);
  const plant::StepOutput& out = env.simulation().output();
  EXPECT_LT(std::hypot(out.truth[plant::kX] - gx, out.truth[plant::kY] - gy), 0.6);
  // Another seed, another goal; the same seed, the same goal.
  spec.seed = 12;
  (void)env.reset(spec);
  EXPECT_NE(env.goal_x(), gx);
  spec.seed = 11;
  (void)env.reset(spec);
  EXPECT_EQ(env.goal_x(), gx);
  EXPECT_EQ(env.goal_y(), gy);
}

TEST(PlantEnvironment, FaultsPersistAcrossEpisodes) {
  PlantEnvironment env;
  ASSERT_TRUE(env.inject({plant::FaultKind::kMotorLoss, plant::FaultTarget::kMotor3, 0.25, 0, 0, 0}).ok);
  EXPECT_FALSE(env.inject({plant::FaultKind::kMotorLoss, plant::FaultTarget::kMotor3, 2.0, 0, 0, 0}).ok);
  for (std::uint64_t seed : {1u, 2u}) {
    brains::EpisodeSpec spec;
    spec.v_ref = 1.0;
    spec.seed = seed;
    (void)env.reset(spec);
    (void)drive_fbl(env, 10);
    EXPECT_DOUBLE_EQ(env.simulation().active_faults().motor[2].gain, 0.25) << seed;
  }
  env.clear_faults();
  brains::EpisodeSpec spec;
  (void)env.reset(spec);
  (void)drive_fbl(env, 10);
  EXPECT_DOUBLE_EQ(env.simulation().active_faults().motor[2].gain, 1.0);
}

TEST(PlantEnvironment, InfeasibleReferencesAreRefused) {
  const PlantEnvironment env;
  EXPECT_TRUE(env.reference_feasible(0.0, 0.0));
  EXPECT_TRUE(env.reference_feasible(2.0, 0.0));
  EXPECT_TRUE(env.reference_feasible(0.0, 2.0));
  EXPECT_FALSE(env.reference_feasible(2.9, 0.0));  // u_ss = 0.97 > 0.9
  EXPECT_FALSE(env.reference_feasible(2.0, 1.5));  // cannot turn against lateral friction at speed
  EXPECT_FALSE(env.reference_feasible(0.0, 3.0 * std::numbers::pi));
}

TEST(PlantEnvironment, StepDoesNotAllocate) {
  PlantEnvironment env;
  brains::EpisodeSpec spec;
  spec.v_ref = 0.5;
  (void)env.reset(spec);
  (void)drive_fbl(env, 50);
  marc::test::AllocationScope scope;
  (void)drive_fbl(env, 500);
  EXPECT_EQ(scope.allocations(), 0u);
}

// ---- plant -> monitor glue -------------------------------------------------------------------

TEST(MonitorInput, MapsChannelsAndErrors) {
  plant::StepOutput out;
  for (int k = 0; k < 4; ++k) out.sensors.enc[static_cast<std::size_t>(k)] = {10.0 + k, true};
  out.sensors.gps = {plant::Vector3(1, 2, 3), true};
  out.sensors.ins = {plant::Vector3(4, 5, 6), 0.5, true};
  out.reference.v_ref = 2.0;
  out.reference.omega_ref = 0.3;
  out.estimate[plant::kVx] = 1.5;
  out.estimate[plant::kOmega] = 0.1;
  const brains::MonitorSample s = monitor_input(out, {});
  EXPECT_EQ(s.encoder, (std::array<double, 4>{10, 11, 12, 13}));
  EXPECT_EQ(s.gps, (std::array<double, 3>{1, 2, 3}));
  EXPECT_EQ(s.ins, (std::array<double, 4>{4, 5, 6, 0.5}));
  EXPECT_DOUBLE_EQ(s.e_v, 0.5);
  EXPECT_DOUBLE_EQ(s.e_omega, 0.2);
}

TEST(MonitorInput, MissingSamplesHoldAndHeadingIsUnwrapped) {
  plant::StepOutput out;
  out.sensors.enc[0] = {5.0, true};
  out.sensors.ins = {plant::Vector3::Zero(), 3.1, true};
  const brains::MonitorSample a = monitor_input(out, {});
  out.sensors.enc[0] = {0.0, false};  // dropout: no sample
  out.sensors.ins.heading = -3.1;     // crossed +-pi: +0.083 rad, not -6.2
  const brains::MonitorSample b = monitor_input(out, a);
  EXPECT_EQ(b.encoder[0], 5.0);
  EXPECT_NEAR(b.ins[3], 3.1 + (2.0 * std::numbers::pi - 6.2), 1e-12);
}

TEST(MonitorInput, FeedDoesNotAllocate) {
  PlantEnvironment env;
  brains::EpisodeSpec spec;
  spec.v_ref = 1.0;
  (void)env.reset(spec);
  brains::Monitor monitor;
  MonitorFeed feed;
  for (int i = 0; i < 200; ++i) {
    (void)drive_fbl(env, 1);
    (void)feed.push(monitor, env.simulation().output());
  }
  marc::test::AllocationScope scope;
  int windows = 0;
  for (int i = 0; i < 256; ++i) {
    (void)drive_fbl(env, 1);
    windows += feed.push(monitor, env.simulation().output()) ? 1 : 0;
  }
  EXPECT_EQ(windows, 4);
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace marc::train
