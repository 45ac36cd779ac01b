// Fault schedule, actuator chain, sensor models and sensor faults.
#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

#include "marc/plant/faults.hpp"
#include "marc/plant/sensors.hpp"
#include "marc/plant/world.hpp"

namespace marc::plant {
namespace {

TEST(Faults, ValidationNamesKindTargetAndRange) {
  FaultSpec s{FaultKind::kMotorLoss, FaultTarget::kMotor2, 1.5, 0, 0, 0};
  FaultStatus st = validate(s);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("'motor_gain'"), std::string::npos) << st.message;  // the CLI's name
  EXPECT_NE(st.message.find("motor2"), std::string::npos) << st.message;
  EXPECT_NE(st.message.find("[0, 1]"), std::string::npos) << st.message;

  FaultStatus st2 = validate({FaultKind::kSensorOff, FaultTarget::kMotor1, 0, 0, 0, 0});
  EXPECT_FALSE(st2.ok);
  EXPECT_NE(st2.message.find("sensor target"), std::string::npos) << st2.message;
  FaultStatus st3 = validate({FaultKind::kActuatorDelay, FaultTarget::kAllMotors, 0, 0, 0, 99});
  EXPECT_FALSE(st3.ok);
  EXPECT_NE(st3.message.find("delay_steps"), std::string::npos) << st3.message;
  EXPECT_FALSE(validate({FaultKind::kSensorNoise, FaultTarget::kGps, -1, 0, 0, 0}).ok);
  EXPECT_FALSE(validate({FaultKind::kSensorBias, FaultTarget::kGps, 1, -5, 0, 0}).ok);
  EXPECT_FALSE(validate({FaultKind::kSensorBias, FaultTarget::kGps, NAN, 0, 0, 0}).ok);
  EXPECT_TRUE(validate({FaultKind::kSensorBias, FaultTarget::kIns, -2, 0, 0, 0}).ok);

  FaultSchedule sched;
  EXPECT_THROW(sched.add(s), std::invalid_argument);
  EXPECT_FALSE(sched.try_add(s).ok);
  EXPECT_EQ(sched.size(), 0);
  for (int i = 0; i < kMaxFaults; ++i) {
    EXPECT_TRUE(sched.try_add({FaultKind::kSensorOff, FaultTarget::kEnc1, 0, i, 1, 0}).ok);
  }
  EXPECT_FALSE(sched.try_add({FaultKind::kSensorOff, FaultTarget::kEnc1, 0, 0, 0, 0}).ok);
}

// The capacity counts pending and active faults: a run may inject any number of faults over
// time as long as at most kMaxFaults are pending or active at once.
TEST(Faults, FinishedFaultsFreeTheirSlotsAndAFullScheduleRefusesThe33rd) {
  FaultSchedule sched;
  // 100 injections over a run, each 10 steps long, one every 5 steps (two overlap at a time).
  for (int i = 0; i < 100; ++i) {
    const std::int64_t now = 5 * i;
    FaultStatus st = sched.try_add({FaultKind::kSensorBias, FaultTarget::kGps, 1.0, now, 10, 0}, now);
    ASSERT_TRUE(st.ok) << "injection " << i << ": " << st.message;
    EXPECT_LE(sched.size(), 2) << "finished faults are kept at injection " << i;
    EXPECT_EQ(sched.active(now).sensor[4].bias, i == 0 ? 1.0 : 2.0) << i;  // the two overlapping
  }
  // A finished fault is gone, a pending one stays (it counts).
  FaultSchedule pend;
  ASSERT_TRUE(pend.try_add({FaultKind::kSensorOff, FaultTarget::kEnc2, 0, 10, 5, 0}, 0).ok);
  ASSERT_TRUE(pend.try_add({FaultKind::kSensorOff, FaultTarget::kEnc3, 0, 100, 5, 0}, 0).ok);
  EXPECT_EQ(pend.drop_finished(14), 0);  // the first one is still active at step 14
  EXPECT_EQ(pend.drop_finished(15), 1);  // ... and over at 15
  ASSERT_EQ(pend.size(), 1);
  EXPECT_EQ(pend.at(0).target, FaultTarget::kEnc3);

  // 32 faults active at once: the 33rd is refused with the reason, the schedule unchanged.
  FaultSchedule full;
  for (int i = 0; i < kMaxFaults; ++i) {
    ASSERT_TRUE(full.try_add({FaultKind::kMotorLoss, FaultTarget::kMotor1, 1.0, 0, 1000, 0}, i).ok) << i;
  }
  FaultStatus st = full.try_add({FaultKind::kSensorOff, FaultTarget::kEnc1, 0, 40, 0, 0}, 40);
  EXPECT_FALSE(st.ok);
  EXPECT_NE(st.message.find("fault schedule full: 32 faults pending or active"), std::string::npos) << st.message;
  EXPECT_EQ(full.size(), kMaxFaults);
  // Permanent ones never finish; when the 1000-step ones end, there is room again.
  EXPECT_FALSE(full.try_add({FaultKind::kSensorOff, FaultTarget::kEnc1, 0, 999, 0, 0}, 999).ok);
  EXPECT_TRUE(full.try_add({FaultKind::kSensorOff, FaultTarget::kEnc1, 0, 1000, 0, 0}, 1000).ok);
  EXPECT_EQ(full.size(), 1);
}

// The plant service's path: World::inject at the running step. 40 noise bursts of 0.1 s, one
// every 0.2 s of a run, are all accepted and each one acts in its window.
TEST(Faults, AWorldAcceptsMoreThan32InjectionsOverARun) {
  World world(WorldConfig{});
  const Motor4 u{0.2, 0.2, 0.2, 0.2};
  for (int i = 0; i < 40; ++i) {
    const std::int64_t now = world.output().step;
    FaultStatus st = world.inject({FaultKind::kSensorDropout, FaultTarget::kGps, 0, now, 10, 0});
    ASSERT_TRUE(st.ok) << "injection " << i << " at step " << now << ": " << st.message;
    EXPECT_FALSE(world.step(u).sensors.gps.valid) << "the dropout of injection " << i << " did not act";
    for (int k = 1; k < 20; ++k) (void)world.step(u);
    EXPECT_TRUE(world.output().sensors.gps.valid) << "injection " << i << " outlived its window";
  }
  EXPECT_LE(world.faults().size(), 1);
}

// Scheduling by time: the first step whose sim time (step * T_s) is >= t.
TEST(Faults, FirstStepAtTimeIsTheFirstStepWhoseSimTimeReachesIt) {
  EXPECT_EQ(first_step_at(0.0), 0);
  EXPECT_EQ(first_step_at(0.005), 1);   // between steps 0 and 1: the later one
  EXPECT_EQ(first_step_at(0.1), 10);    // 0.1 / 0.01 = 10.000000000000002: ceil alone gives 11
  EXPECT_EQ(first_step_at(0.123), 13);  // 0.12 < 0.123 <= 0.13
  EXPECT_EQ(first_step_at(5.0), 500);
  EXPECT_EQ(first_step_at(kMaxStartTime), 100000000);
  // Exactly the sim time of step k (as the stamps compute it) starts at step k; a hair later at
  // k + 1.
  for (std::int64_t k = 0; k <= 200000; ++k) {
    const double t = static_cast<double>(k) * kTs;
    ASSERT_EQ(first_step_at(t), k) << "t = " << t;
    ASSERT_EQ(first_step_at(std::nextafter(t, 1e9)), k + 1) << "t = " << t;
  }
  EXPECT_EQ(first_step_at(-0.01), -1);
  EXPECT_EQ(first_step_at(NAN), -1);
  EXPECT_EQ(first_step_at(INFINITY), -1);
  EXPECT_EQ(first_step_at(kMaxStartTime * 1.01), -1);
}

// A fault scheduled at t = 0.123 s acts from step 13 (sim time 0.13 s) on, not before.
TEST(Faults, AFaultScheduledByTimeStartsAtTheRightStep) {
  World world(WorldConfig{});
  const std::int64_t start = first_step_at(0.123);
  ASSERT_TRUE(world.inject({FaultKind::kSensorDropout, FaultTarget::kGps, 0, start, 5, 0}).ok);
  const Motor4 u{0.3, 0.3, 0.3, 0.3};
  std::int64_t first = -1, last = -1;
  for (int n = 0; n < 40; ++n) {
    const std::int64_t k = world.output().step;  // the step about to run, at sim time k * T_s
    (void)world.step(u);
    if (world.active_faults().sensor[4].dropout) {
      if (first < 0) first = k;
      last = k;
    }
  }
  EXPECT_EQ(first, 13);
  EXPECT_GE(static_cast<double>(first) * kTs, 0.123);
  EXPECT_LT(static_cast<double>(first - 1) * kTs, 0.123);
  EXPECT_EQ(last, 17);  // 5 steps
  // The presets take a step; a time goes through first_step_at.
  const auto c3 = thesis_case_faults(ThesisCase::kCase3a, 3, first_step_at(7.5));
  ASSERT_EQ(c3.size(), 1U);
  EXPECT_EQ(c3[0].start_step, 750);
}

TEST(Faults, ActiveWindowAndCombination) {
  FaultSchedule s;
  s.add({FaultKind::kSensorBias, FaultTarget::kGps, 2.0, 10, 5, 0});
  s.add({FaultKind::kSensorBias, FaultTarget::kGps, 1.0, 12, 0, 0});
  s.add({FaultKind::kMotorLoss, FaultTarget::kAllMotors, 0.5, 0, 0, 0});
  s.add({FaultKind::kMotorLoss, FaultTarget::kMotor3, 0.5, 0, 0, 0});
  s.add({FaultKind::kMotorOff, FaultTarget::kMotor1, 0, 20, 0, 0});
  EXPECT_EQ(s.active(9).sensor[4].bias, 0.0);
  EXPECT_EQ(s.active(10).sensor[4].bias, 2.0);
  EXPECT_EQ(s.active(12).sensor[4].bias, 3.0);
  EXPECT_EQ(s.active(15).sensor[4].bias, 1.0);  // first one ended (10 + 5)
  EXPECT_EQ(s.active(0).motor[2].gain, 0.25);
  EXPECT_EQ(s.active(0).motor[1].gain, 0.5);
  EXPECT_EQ(s.active(19).motor[0].gain, 0.5);
  EXPECT_EQ(s.active(20).motor[0].gain, 0.0);
  EXPECT_FALSE(FaultSchedule{}.active(0).any());
}

// Issue 19's named faults (the plant's and marc scenario's --case beside the thesis cases):
// valid actuator faults from the start step given, names unique, "nominal" first and empty,
// looked up by name, an unknown name refused with the known ones.
TEST(Faults, NamedFaultsAreValidActuatorFaultsByNameNominalFirst) {
  const std::vector<NamedFault> all = named_faults(700);
  ASSERT_GE(all.size(), 4U);
  EXPECT_EQ(all.front().name, "nominal");
  EXPECT_TRUE(all.front().faults.empty());
  std::set<std::string> names;
  for (const NamedFault& f : all) {
    EXPECT_TRUE(names.insert(f.name).second) << f.name << " twice";
    EXPECT_FALSE(f.what.empty()) << f.name;
    EXPECT_TRUE(is_named_fault(f.name)) << f.name;
    for (const FaultSpec& s : f.faults) {
      EXPECT_TRUE(static_cast<bool>(validate(s))) << f.name;
      EXPECT_FALSE(is_sensor_fault(s.kind)) << f.name << ": actuator faults only";
      EXPECT_EQ(s.start_step, 700) << f.name;
    }
  }
  FaultSchedule left;
  for (const FaultSpec& s : named_fault("left-gain-40", 500).faults) left.add(s);
  EXPECT_EQ(left.active(499).motor[0].gain, 1.0);
  EXPECT_EQ(left.active(500).motor[0].gain, 0.4);  // RL
  EXPECT_EQ(left.active(500).motor[1].gain, 0.4);  // FL
  EXPECT_EQ(left.active(500).motor[2].gain, 1.0);
  EXPECT_EQ(named_fault("delay-63").faults.at(0).delay_steps, kMaxDelaySteps);
  EXPECT_FALSE(is_named_fault("3c"));
  EXPECT_FALSE(is_named_fault("left-gain-41"));
  try {
    (void)named_fault("left-gain-41");
    FAIL() << "an unknown name was taken";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("known: nominal, fl-gain-40"), std::string::npos) << e.what();
  }
}

TEST(Faults, ThesisPresets) {
  auto c2 = thesis_case_faults(ThesisCase::kCase2);
  ASSERT_EQ(c2.size(), 1U);
  EXPECT_EQ(c2[0].kind, FaultKind::kSensorOff);
  EXPECT_EQ(c2[0].target, FaultTarget::kEnc1);
  EXPECT_EQ(c2[0].start_step, 500);
  auto c3c = thesis_case_faults(ThesisCase::kCase3c);
  ASSERT_EQ(c3c.size(), 2U);
  EXPECT_EQ(c3c[0].target, FaultTarget::kMotor3);
  EXPECT_EQ(c3c[1].target, FaultTarget::kMotor4);
  auto c4 = thesis_case_faults(ThesisCase::kCase4, 9);
  ASSERT_EQ(c4.size(), 1U);
  EXPECT_EQ(c4[0].delay_steps, 9);
  EXPECT_EQ(parse_thesis_case("3b-flrr"), ThesisCase::kCase3bFlRr);
  EXPECT_EQ(parse_thesis_case("case3a"), ThesisCase::kCase3a);
  EXPECT_EQ(parse_thesis_case("Case_4"), ThesisCase::kCase4);
  EXPECT_THROW((void)parse_thesis_case("5"), std::invalid_argument);
  EXPECT_THROW((void)thesis_case_faults(ThesisCase::kCase4, 200), std::invalid_argument);
  EXPECT_TRUE(thesis_case_faults(ThesisCase::kCase1).empty());
}

TEST(ActuatorChain, DelayStuckAndGain) {
  ActuatorChain chain;
  chain.reset();
  FaultSchedule s;
  s.add({FaultKind::kActuatorDelay, FaultTarget::kMotor1, 0, 0, 0, 3});
  s.add({FaultKind::kMotorStuck, FaultTarget::kMotor2, 0, 5, 0, 0});
  s.add({FaultKind::kMotorOff, FaultTarget::kMotor3, 0, 0, 0, 0});
  s.add({FaultKind::kMotorLoss, FaultTarget::kMotor4, 0.3, 0, 0, 0});
  Motor4 gain{};
  for (int k = 0; k < 12; ++k) {
    const double u = 0.1 * (k + 1);
    const Motor4 out = chain.apply({u, u, u, u}, s.active(k), gain);
    const double expect_delayed = k >= 3 ? 0.1 * (k - 2) : 0.0;
    EXPECT_NEAR(out[0], expect_delayed, 1e-12) << k;
    EXPECT_NEAR(out[1], k < 5 ? u : 0.5, 1e-12) << k;  // holds the command of step 4
    EXPECT_EQ(gain[2], 0.0);
    EXPECT_EQ(gain[3], 0.3);
    EXPECT_EQ(gain[0], 1.0);
  }
}

SensorSuite make_suite(std::uint64_t seed) {
  SensorConfig c;
  c.seed = seed;
  return SensorSuite(c);
}

RoverVector moving_truth() {
  RoverVector t;
  t << 3.0, 4.0, 0.5, 1.2, 0.3;
  return t;
}

TEST(Sensors, EncoderNoiseMatchesModel) {
  SensorSuite s = make_suite(7);
  const RoverParams rp;
  const RoverVector t = moving_truth();
  const Motor4 w = wheel_angular_speeds(rp, t[kVx], t[kOmega]);
  SensorFrame f;
  const ActiveFaults none;
  double sum = 0, sum2 = 0;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    s.sample(k, rp, t, none, f);
    ASSERT_TRUE(f.enc[2].valid);
    const double e = f.enc[2].omega - w[2];
    sum += e;
    sum2 += e * e;
  }
  const double mean = sum / n;
  const double var = sum2 / n - mean * mean;
  EXPECT_NEAR(mean, 0.0, 0.05);
  EXPECT_NEAR(var, 2.0, 0.1);
}

TEST(Sensors, GpsErrorIsGaussMarkovWithTableVariance) {
  // Across seeds, the initial GPS north error has variance p0 = 101.435 and decorrelates with
  // tau = 37 s: corr(e(0), e(37 s)) ~ exp(-1).
  const RoverParams rp;
  const ActiveFaults none;
  double s00 = 0, s01 = 0, s11 = 0;
  const int seeds = 400;
  for (int i = 0; i < seeds; ++i) {
    SensorSuite s = make_suite(1000 + i);
    SensorFrame f;
    const double e0 = s.gps_error()[0];
    for (int k = 0; k < 3700; ++k) {
      s.sample(k, rp, RoverVector::Zero(), none, f);
    }
    const double e1 = s.gps_error()[0];
    s00 += e0 * e0;
    s01 += e0 * e1;
    s11 += e1 * e1;
  }
  const double var0 = s00 / seeds;
  const double corr = s01 / std::sqrt(s00 * s11);
  EXPECT_NEAR(var0, 101.435, 20.0);
  EXPECT_NEAR(corr, std::exp(-1.0), 0.1);
}

TEST(Sensors, RatesAndDeterminism) {
  SensorConfig c;
  c.seed = 3;
  c.gps.rate_hz = 10.0;
  SensorSuite a(c);
  SensorSuite b(c);
  c.seed = 4;
  SensorSuite d(c);
  const RoverParams rp;
  const ActiveFaults none;
  SensorFrame fa, fb, fd;
  int gps_samples = 0;
  bool differs = false;
  for (int k = 0; k < 100; ++k) {
    a.sample(k, rp, moving_truth(), none, fa);
    b.sample(k, rp, moving_truth(), none, fb);
    d.sample(k, rp, moving_truth(), none, fd);
    gps_samples += fa.gps.valid ? 1 : 0;
    EXPECT_EQ(fa.enc[0].omega, fb.enc[0].omega);
    EXPECT_EQ(fa.ins.heading, fb.ins.heading);
    EXPECT_EQ(fa.gps.enu, fb.gps.enu);
    differs = differs || fa.enc[0].omega != fd.enc[0].omega;
  }
  EXPECT_EQ(gps_samples, 10);
  EXPECT_TRUE(differs);
  SensorConfig bad;
  bad.ins.rate_hz = 30.0;
  EXPECT_THROW(SensorSuite{bad}, std::invalid_argument);
}

TEST(Sensors, FaultEffects) {
  const RoverParams rp;
  SensorSuite s = make_suite(11);
  SensorFrame f;
  FaultSchedule sched;
  sched.add({FaultKind::kSensorOff, FaultTarget::kEnc1, 0, 10, 0, 0});
  sched.add({FaultKind::kSensorStuck, FaultTarget::kEnc2, 0, 10, 0, 0});
  sched.add({FaultKind::kSensorBias, FaultTarget::kGps, 50.0, 10, 0, 0});
  sched.add({FaultKind::kSensorDropout, FaultTarget::kIns, 0, 10, 5, 0});
  sched.add({FaultKind::kSensorNoise, FaultTarget::kEnc3, 30.0, 10, 0, 0});
  double last_enc2 = 0.0;
  double gps_before = 0.0;
  double burst_sum2 = 0.0;
  int burst_n = 0;
  const Motor4 w = wheel_angular_speeds(rp, 1.2, 0.3);
  for (int k = 0; k < 400; ++k) {
    s.sample(k, rp, moving_truth(), sched.active(k), f);
    if (k == 9) {
      last_enc2 = f.enc[1].omega;
      gps_before = f.gps.enu[0];
    }
    if (k >= 10) {
      EXPECT_EQ(f.enc[0].omega, 0.0);
      EXPECT_TRUE(f.enc[0].valid);
      EXPECT_EQ(f.enc[1].omega, last_enc2);
      EXPECT_EQ(f.ins.valid, k >= 15);
      burst_sum2 += (f.enc[2].omega - w[2]) * (f.enc[2].omega - w[2]);
      ++burst_n;
    }
    if (k == 10) {
      EXPECT_NEAR(f.gps.enu[0] - gps_before, 50.0, 3.0);
    }
  }
  EXPECT_GT(burst_sum2 / burst_n, 500.0);  // 30^2 = 900 plus the nominal 2
}

}  // namespace
}  // namespace marc::plant
