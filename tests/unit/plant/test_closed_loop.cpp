// Closed-loop Simulation: Fbl reaches the case-1 goal, determinism, allocation-free step,
// input validation, run-time fault injection.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#include "marc/plant/simulation.hpp"
#include "plant_test_util.hpp"
#include "support/alloc_counter.hpp"

namespace marc::plant {
namespace {

TEST(ClosedLoop, FblReachesCaseOneGoalAndStops) {
  Simulation sim(test::case1_config(1));
  double t_arrive = -1.0;
  double t_stop = -1.0;
  test::run_fbl(sim, 6000, [&](Simulation&, const StepOutput& out) {
    const double d = std::hypot(out.truth[kX] - 35.0, out.truth[kY] - 35.0);
    if (t_arrive < 0 && d < 1.0) {
      t_arrive = out.time;
    }
    if (t_stop < 0 && out.reference.goal_reached) {
      t_stop = out.time;
    }
  });
  const StepOutput& out = sim.output();
  const double d = std::hypot(out.truth[kX] - 35.0, out.truth[kY] - 35.0);
  std::printf(
      "Fbl case 1: within 1 m at %.2f s, goal flag at %.2f s, final error %.3f m, "
      "final |v| %.4f m/s\n",
      t_arrive, t_stop, d, std::abs(out.truth[kVx]));
  EXPECT_TRUE(out.reference.goal_reached);
  EXPECT_GT(t_arrive, 0.0);
  EXPECT_LT(t_stop, 40.0);
  EXPECT_LT(d, 0.6);
  EXPECT_LT(std::abs(out.truth[kVx]), 0.05);
}

TEST(ClosedLoop, FblWithFilteredActionsAlsoReachesGoal) {
  Simulation sim(test::case1_config(2));
  for (int i = 0; i < 6000; ++i) {
    sim.step(sim.filter_action(sim.fbl_action()));
  }
  EXPECT_TRUE(sim.output().reference.goal_reached);
}

struct Trace {
  std::vector<double> values;
  void add(const StepOutput& o) {
    for (int i = 0; i < 5; ++i) {
      values.push_back(o.truth[i]);
      values.push_back(o.estimate[i]);
    }
    values.push_back(o.sensors.gps.enu[0]);
    values.push_back(o.sensors.enc[0].omega);
    values.push_back(o.reference.v_ref);
  }
};

Trace run_trace(std::uint64_t seed) {
  SimulationConfig c = test::case1_config(seed);
  Simulation sim(c);
  for (const FaultSpec& f : thesis_case_faults(ThesisCase::kCase2)) {
    sim.faults().add(f);
  }
  sim.faults().add({FaultKind::kSensorNoise, FaultTarget::kGps, 1.0, 100, 300, 0});
  Trace t;
  test::run_fbl(sim, 2000, [&](Simulation&, const StepOutput& o) { t.add(o); });
  return t;
}

TEST(ClosedLoop, SameSeedIsBitIdentical) {
  const Trace a = run_trace(77);
  const Trace b = run_trace(77);
  const Trace c = run_trace(78);
  ASSERT_EQ(a.values.size(), b.values.size());
  EXPECT_EQ(std::memcmp(a.values.data(), b.values.data(), a.values.size() * sizeof(double)), 0);
  EXPECT_NE(std::memcmp(a.values.data(), c.values.data(), a.values.size() * sizeof(double)), 0);
  // reset() replays the same run.
  Simulation sim(test::case1_config(77));
  for (const FaultSpec& f : thesis_case_faults(ThesisCase::kCase2)) {
    sim.faults().add(f);
  }
  sim.faults().add({FaultKind::kSensorNoise, FaultTarget::kGps, 1.0, 100, 300, 0});
  test::run_fbl(sim, 700, [](Simulation&, const StepOutput&) {});
  sim.reset();
  Trace r;
  test::run_fbl(sim, 2000, [&](Simulation&, const StepOutput& o) { r.add(o); });
  EXPECT_EQ(std::memcmp(a.values.data(), r.values.data(), a.values.size() * sizeof(double)), 0);
  // reset(seed) equals a fresh simulation with that seed.
  sim.reset(78);
  Trace r2;
  test::run_fbl(sim, 2000, [&](Simulation&, const StepOutput& o) { r2.add(o); });
  ASSERT_EQ(r2.values.size(), c.values.size());
  EXPECT_EQ(std::memcmp(c.values.data(), r2.values.data(), c.values.size() * sizeof(double)), 0);
}

TEST(ClosedLoop, ControlStepDoesNotAllocate) {
  Simulation sim(test::case1_config(3));
  sim.faults().add({FaultKind::kActuatorDelay, FaultTarget::kAllMotors, 0, 0, 0, 3});
  sim.faults().add({FaultKind::kSensorNoise, FaultTarget::kIns, 0.5, 50, 0, 0});
  sim.faults().add({FaultKind::kSensorStuck, FaultTarget::kEnc2, 0, 60, 0, 0});
  sim.faults().add({FaultKind::kMotorLoss, FaultTarget::kMotor1, 0.5, 70, 0, 0});
  for (int i = 0; i < 100; ++i) {  // warm-up
    sim.step(sim.filter_action(sim.fbl_action()));
  }
  const std::uint64_t before = marc::test::allocation_count();
  for (int i = 0; i < 2000; ++i) {
    sim.step(sim.filter_action(sim.fbl_action()));
  }
  (void)sim.set_sensor_r(SensorModule::kEnc2, kExcludedR);  // reconfiguration, too
  for (int i = 0; i < 100; ++i) {
    sim.step(sim.filter_action(sim.fbl_action()));
  }
  const std::uint64_t after = marc::test::allocation_count();
  EXPECT_EQ(after - before, 0U) << "allocations in 2100 control steps";
  // The counter works: a vector allocates.
  std::vector<int>* v = new std::vector<int>(10);
  EXPECT_GT(marc::test::allocation_count(), after);
  delete v;
}

TEST(ClosedLoop, InvalidActionsAreZeroedOrClampedAndCounted) {
  Simulation sim(test::case1_config(4));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  const StepOutput& o = sim.step({nan, inf, 2.0, -3.0});
  EXPECT_EQ(sim.invalid_action_count(), 2);
  EXPECT_EQ(sim.clamped_action_count(), 2);
  EXPECT_EQ(o.applied[0], 0.0);
  EXPECT_EQ(o.applied[1], 0.0);
  EXPECT_EQ(o.applied[2], 1.0);
  EXPECT_EQ(o.applied[3], -1.0);
  EXPECT_TRUE(o.truth.allFinite());
  EXPECT_TRUE(o.estimate.allFinite());
}

TEST(ClosedLoop, RunTimeInjectionAndReconfiguration) {
  Simulation sim(test::case1_config(5));
  test::run_fbl(sim, 300, [](Simulation&, const StepOutput&) {});
  FaultStatus bad = sim.inject({FaultKind::kMotorLoss, FaultTarget::kMotor3, 2.0, 300, 0, 0});
  EXPECT_FALSE(bad.ok);
  EXPECT_TRUE(sim.inject({FaultKind::kMotorOff, FaultTarget::kMotor3, 0, 300, 0, 0}).ok);
  EXPECT_TRUE(sim.inject({FaultKind::kMotorOff, FaultTarget::kMotor4, 0, 300, 0, 0}).ok);
  test::run_fbl(sim, 50, [](Simulation&, const StepOutput& o) {
    EXPECT_EQ(o.torques[2], 0.0);
    EXPECT_EQ(o.torques[3], 0.0);
  });
  EXPECT_FALSE(sim.set_sensor_r(SensorModule::kGps, -1.0).ok);
  EXPECT_TRUE(sim.set_sensor_r(SensorModule::kGps, 5.0).ok);
  EXPECT_EQ(sim.sensor_r(SensorModule::kGps), 5.0);
  EXPECT_TRUE(sim.include_sensor(SensorModule::kGps).ok);
  EXPECT_EQ(sim.sensor_r(SensorModule::kGps), 0.1);
}

// Velocity hold (learning episodes): fixed references, the Fbl loop settles on them, the step
// stays allocation-free, and set_goal() / reset() return to the goal-seeking navigator.
TEST(ClosedLoop, VelocityHoldGivesFixedReferences) {
  Simulation sim(test::case1_config(5));
  EXPECT_FALSE(sim.hold_velocity(std::numeric_limits<double>::quiet_NaN(), 0.0));
  EXPECT_FALSE(sim.output().reference.holding);
  ASSERT_TRUE(sim.hold_velocity(1.2, -0.5));
  EXPECT_TRUE(sim.output().reference.holding);
  const std::uint64_t before = marc::test::allocation_count();
  for (int i = 0; i < 1000; ++i) {
    const StepOutput& o = sim.step(sim.fbl_action());
    ASSERT_EQ(o.reference.v_ref, 1.2);
    ASSERT_EQ(o.reference.omega_ref, -0.5);
    ASSERT_FALSE(o.reference.goal_reached);
  }
  EXPECT_EQ(marc::test::allocation_count() - before, 0U);
  // 10 s: the truth has settled on the references (Fbl, k_v = 4/s, k_w = 8/s).
  EXPECT_NEAR(sim.output().truth[kVx], 1.2, 0.05);
  EXPECT_NEAR(sim.output().truth[kOmega], -0.5, 0.05);
  // Back to the goal-seeking law: the references now depend on the pose.
  sim.set_goal(0.0, 0.0);
  EXPECT_FALSE(sim.output().reference.holding);
  const StepOutput& g = sim.step(sim.fbl_action());
  EXPECT_NE(g.reference.v_ref, 1.2);
  ASSERT_TRUE(sim.hold_velocity(0.3, 0.0));
  sim.reset();
  EXPECT_FALSE(sim.output().reference.holding);
  EXPECT_EQ(sim.output().reference.v_ref, 0.0);
}

}  // namespace
}  // namespace marc::plant

namespace marc::plant {
namespace {

// Fbl on the thesis fault cases (one seed each; the table in docs/plant.md comes from here).
TEST(ClosedLoop, FblOnThesisCasesTable) {
  struct Row {
    const char* name;
    ThesisCase c;
    int delay;
  };
  const Row rows[] = {{"1", ThesisCase::kCase1, 0},
                      {"2 (no reconfig)", ThesisCase::kCase2, 0},
                      {"3a", ThesisCase::kCase3a, 0},
                      {"3b FL+FR", ThesisCase::kCase3bFlFr, 0},
                      {"3b FL+RR", ThesisCase::kCase3bFlRr, 0},
                      {"3c FR+RR", ThesisCase::kCase3c, 0},
                      {"4 Td=3Ts", ThesisCase::kCase4, 3},
                      {"4 Td=5Ts", ThesisCase::kCase4, 5},
                      {"4 Td=9Ts", ThesisCase::kCase4, 9},
                      {"4 Td=10Ts", ThesisCase::kCase4, 10}};
  // The estimate-error columns are taken from the fault step (500) on: they show how each fault
  // misleads the EKF (it predicts with the commanded actions). The position error is not a
  // column: it is the same in every row (see the end of the test).
  constexpr std::int64_t kFaultStep = 500;
  std::printf(
      "| case | goal flag [s] | final distance [m] | omega est. error from step 500, max / RMS "
      "[rad/s] | v_x est. error from step 500, RMS [m/s] |\n"
      "|---|---|---|---|---|\n");
  RoverVector final_3b_flfr = RoverVector::Zero();
  RoverVector final_3b_flrr = RoverVector::Zero();
  double omega_err_case1 = 0.0, omega_err_case2 = 0.0, omega_err_case3c = 0.0;
  double pos_lo = 1e9, pos_hi = 0.0;
  std::int64_t pos_at = 0;
  for (const Row& r : rows) {
    Simulation sim(test::case1_config(9));
    for (const FaultSpec& f : thesis_case_faults(r.c, r.delay, kFaultStep)) {
      sim.faults().add(f);
    }
    double t_goal = -1.0;
    double max_pos = 0.0, max_omega = 0.0, sum_omega2 = 0.0, sum_vx2 = 0.0;
    long n_after = 0;
    std::int64_t max_pos_at = 0;
    test::run_fbl(sim, 6000, [&](Simulation&, const StepOutput& o) {
      if (t_goal < 0 && o.reference.goal_reached) {
        t_goal = o.time;
      }
      const double pos = std::hypot(o.estimate[kX] - o.truth[kX], o.estimate[kY] - o.truth[kY]);
      if (pos > max_pos) {
        max_pos = pos;
        max_pos_at = o.step;
      }
      if (o.step > kFaultStep) {  // o.step = steps done: the first faulty step has run
        const double e_omega = o.estimate[kOmega] - o.truth[kOmega];
        const double e_vx = o.estimate[kVx] - o.truth[kVx];
        max_omega = std::max(max_omega, std::abs(e_omega));
        sum_omega2 += e_omega * e_omega;
        sum_vx2 += e_vx * e_vx;
        ++n_after;
      }
    });
    const StepOutput& o = sim.output();
    const double d = std::hypot(o.truth[kX] - 35.0, o.truth[kY] - 35.0);
    const double rms_omega = std::sqrt(sum_omega2 / static_cast<double>(n_after));
    const double rms_vx = std::sqrt(sum_vx2 / static_cast<double>(n_after));
    if (t_goal > 0) {
      std::printf("| %s | %.2f | %.3f | %.3f / %.4f | %.4f |\n", r.name, t_goal, d, max_omega, rms_omega, rms_vx);
    } else {
      std::printf("| %s | not reached in 60 s | %.3f | %.3f / %.4f | %.4f |\n", r.name, d, max_omega, rms_omega,
                  rms_vx);
    }
    pos_lo = std::min(pos_lo, max_pos);
    pos_hi = std::max(pos_hi, max_pos);
    pos_at = max_pos_at;
    if (r.c == ThesisCase::kCase1 || r.c == ThesisCase::kCase3a) {
      EXPECT_GT(t_goal, 0.0) << r.name;
    }
    if (r.c == ThesisCase::kCase1) omega_err_case1 = max_omega;
    if (r.c == ThesisCase::kCase2) omega_err_case2 = max_omega;
    if (r.c == ThesisCase::kCase3c) omega_err_case3c = max_omega;
    if (r.c == ThesisCase::kCase3bFlFr) {
      final_3b_flfr = o.truth;
    } else if (r.c == ThesisCase::kCase3bFlRr) {
      final_3b_flrr = o.truth;
    }
  }
  std::printf("max position estimate error: %.6f .. %.6f m over the rows (last at step %lld)\n", pos_lo, pos_hi,
              static_cast<long long>(pos_at));
  // docs/plant.md: the position estimate is a per-step fusion of the GPS and INS fixes (Q_rov of
  // X, Y = 2 m^2 per step), so its error is set by the seed's sensor noise, not by the faults:
  // the same in every row to 1e-4 m. The omega column does respond: an encoder read as 0
  // (case 2, no reconfiguration) and a dead right side (3c) mislead the estimate.
  EXPECT_LT(pos_hi - pos_lo, 1e-4);
  EXPECT_GT(omega_err_case2, 10.0 * omega_err_case1);
  EXPECT_GT(omega_err_case3c, 3.0 * omega_err_case1);
  // docs/plant.md: only the side sums tau_L, tau_R enter the reduced model, so the two 3b
  // variants (one dead motor per side) are bit-identical runs.
  EXPECT_EQ(final_3b_flfr, final_3b_flrr);
}

}  // namespace
}  // namespace marc::plant

namespace marc::plant {
namespace {

TEST(ClosedLoop, FblReachesGoalOverSeedsAndWithSlowSensors) {
  int reached = 0;
  double worst_t = 0.0;
  for (int s = 0; s < 10; ++s) {
    SimulationConfig c = test::case1_config(1000 + s);
    if (s >= 5) {  // GPS at 10 Hz, INS at 50 Hz, encoders at 100 Hz
      c.sensors.gps.rate_hz = 10.0;
      c.sensors.ins.rate_hz = 50.0;
    }
    Simulation sim(c);
    double t_goal = -1.0;
    test::run_fbl(sim, 4000, [&](Simulation&, const StepOutput& o) {
      if (t_goal < 0 && o.reference.goal_reached) {
        t_goal = o.time;
      }
    });
    if (t_goal > 0) {
      ++reached;
      worst_t = std::max(worst_t, t_goal);
    }
    const double d = std::hypot(sim.output().truth[kX] - 35.0, sim.output().truth[kY] - 35.0);
    EXPECT_LT(d, 0.8) << "seed " << 1000 + s;
  }
  std::printf(
      "Fbl case 1 over 10 seeds (5 with 10 Hz GPS / 50 Hz INS): %d reached, latest "
      "goal flag %.2f s\n",
      reached, worst_t);
  EXPECT_EQ(reached, 10);
}

}  // namespace
}  // namespace marc::plant

// A restarted navigator resumes its task from state(): the references continue bit for bit.
TEST(Navigator, RestoredStateContinuesTheTaskExactly) {
  marc::plant::Navigator a;
  a.start(1.0, -2.0, 35.0, 35.0);
  double x = 1.0, y = -2.0, th = 0.3;
  for (int n = 0; n < 500; ++n) {
    const auto& o = a.update(x, y, th);
    x += 0.01 * o.v_ref * std::cos(th);
    y += 0.01 * o.v_ref * std::sin(th);
    th += 0.01 * o.omega_ref;
  }
  marc::plant::Navigator b;  // a new process: fresh, then restored
  b.restore(a.state());
  for (int n = 0; n < 500; ++n) {
    const auto& oa = a.update(x, y, th);
    const auto& ob = b.update(x, y, th);
    ASSERT_EQ(oa.x_ref, ob.x_ref) << n;
    ASSERT_EQ(oa.v_ref, ob.v_ref) << n;
    ASSERT_EQ(oa.omega_ref, ob.omega_ref) << n;
    x += 0.01 * oa.v_ref * std::cos(th);
    y += 0.01 * oa.v_ref * std::sin(th);
    th += 0.01 * oa.omega_ref;
  }
  // Starting again from the pose instead (what a restart without state did) differs.
  marc::plant::Navigator c;
  c.start(x, y, 35.0, 35.0);
  EXPECT_NE(c.update(x, y, th).x_ref, a.update(x, y, th).x_ref);
}
