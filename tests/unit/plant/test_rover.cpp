// Rover dynamics: signs and limits of the SPEC §2 model.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "marc/plant/rover.hpp"

namespace marc::plant {
namespace {

constexpr Motor4 kUnitGain{1.0, 1.0, 1.0, 1.0};

Rover make_rover(const RoverVector& s0 = RoverVector::Zero()) {
  Rover r(RoverParams{}, MotorParams{});
  r.reset(s0);
  return r;
}

double kinetic_energy(const RoverParams& p, const RoverVector& s) {
  return 0.5 * p.m * s[kVx] * s[kVx] + 0.5 * p.yaw_inertia() * s[kOmega] * s[kOmega];
}

TEST(Rover, EqualTorquesDriveStraightAndOmegaStaysZero) {
  Rover r = make_rover();
  for (int i = 0; i < 1000; ++i) {
    r.step({0.6, 0.6, 0.6, 0.6}, kUnitGain, kTs);
  }
  EXPECT_EQ(r.state()[kOmega], 0.0);
  EXPECT_EQ(r.state()[kTheta], 0.0);
  EXPECT_EQ(r.state()[kY], 0.0);
  EXPECT_GT(r.state()[kX], 10.0);
  EXPECT_GT(r.state()[kVx], 1.0);
}

TEST(Rover, MirroredTorquesGiveMirroredMotion) {
  Rover a = make_rover();
  Rover b = make_rover();
  for (int i = 0; i < 800; ++i) {
    const double lo = -0.2 + 0.2 * std::sin(0.01 * i);
    const double hi = 1.0;
    a.step({lo, lo, hi, hi}, kUnitGain, kTs);
    b.step({hi, hi, lo, lo}, kUnitGain, kTs);
  }
  const RoverVector& sa = a.state();
  const RoverVector& sb = b.state();
  EXPECT_GT(sa[kOmega], 0.1) << "more torque on the right must turn left (CCW)";
  EXPECT_NEAR(sa[kX], sb[kX], 1e-9);
  EXPECT_NEAR(sa[kY], -sb[kY], 1e-9);
  EXPECT_NEAR(sa[kTheta], -sb[kTheta], 1e-9);
  EXPECT_NEAR(sa[kVx], sb[kVx], 1e-9);
  EXPECT_NEAR(sa[kOmega], -sb[kOmega], 1e-9);
  EXPECT_GT(std::abs(sa[kY]), 1.0);
}

TEST(Rover, NoTorqueCoastsToRestWithFallingEnergy) {
  RoverVector s0 = RoverVector::Zero();
  s0[kVx] = 1.0;
  s0[kOmega] = 0.5;
  Rover r = make_rover(s0);
  const Motor4 off{0.0, 0.0, 0.0, 0.0};  // gain 0: no motor torque at all (open circuit)
  double e_prev = kinetic_energy(r.params(), r.state());
  bool monotone = true;
  for (int i = 0; i < 3000; ++i) {
    r.step({0.0, 0.0, 0.0, 0.0}, off, kTs);
    const double e = kinetic_energy(r.params(), r.state());
    monotone = monotone && e <= e_prev + 1e-12;
    e_prev = e;
  }
  EXPECT_TRUE(monotone);
  EXPECT_LT(std::abs(r.state()[kVx]), 0.02);
  EXPECT_LT(std::abs(r.state()[kOmega]), 0.02);
}

TEST(Rover, ZeroCommandBrakesThroughBackEmf) {
  RoverVector s0 = RoverVector::Zero();
  s0[kVx] = 2.0;
  Rover r = make_rover(s0);
  for (int i = 0; i < 300; ++i) {
    r.step({0.0, 0.0, 0.0, 0.0}, kUnitGain, kTs);
  }
  EXPECT_LT(std::abs(r.state()[kVx]), 0.05);
}

TEST(Rover, TopSpeedIsAboutThreeMetresPerSecond) {
  Rover r = make_rover();
  for (int i = 0; i < 1500; ++i) {
    r.step({1.0, 1.0, 1.0, 1.0}, kUnitGain, kTs);
  }
  std::printf("top speed at u = 1: %.4f m/s\n", r.state()[kVx]);
  EXPECT_NEAR(r.state()[kVx], 3.0, 0.1);
  // Reverse is symmetric.
  Rover b = make_rover();
  for (int i = 0; i < 1500; ++i) {
    b.step({-1.0, -1.0, -1.0, -1.0}, kUnitGain, kTs);
  }
  EXPECT_NEAR(b.state()[kVx], -r.state()[kVx], 1e-9);
}

TEST(Rover, CanTurnOnTheSpotAgainstLateralFriction) {
  Rover r = make_rover();
  for (int i = 0; i < 200; ++i) {
    r.step({-1.0, -1.0, 1.0, 1.0}, kUnitGain, kTs);
  }
  std::printf("spin rate after 2 s at full differential: %.3f rad/s\n", r.state()[kOmega]);
  EXPECT_GT(r.state()[kOmega], 3.0);
  // Spinning about the ICR (x_ICR = -0.2 m, behind the COM) drives v_x through the
  // -m x_ICR w^2 term of the reduced dynamics; it stays well below cruising speed.
  EXPECT_GT(r.state()[kVx], 0.0);
  EXPECT_LT(r.state()[kVx], 1.0);
  // 60 % differential (18 of the 30 N m stall yaw moment) overcomes the ~12.8 N m lateral
  // friction moment.
  Rover h = make_rover();
  for (int i = 0; i < 200; ++i) {
    h.step({-0.6, -0.6, 0.6, 0.6}, kUnitGain, kTs);
  }
  EXPECT_GT(h.state()[kOmega], 0.5);
}

TEST(Rover, OneDeadSideVeersTowardsIt) {
  Rover r = make_rover();
  const Motor4 right_dead{1.0, 1.0, 0.0, 0.0};
  double min_omega = 0.0;
  for (int i = 0; i < 300; ++i) {
    r.step({1.0, 1.0, 1.0, 1.0}, right_dead, kTs);
    min_omega = std::min(min_omega, r.state()[kOmega]);
  }
  // Only left torque: the rover veers right (CW). Lateral friction (about 12.8 N m of yaw
  // moment) limits the turn once back-EMF has reduced the left torque at speed.
  std::printf("right side dead: min omega %.3f rad/s, Y after 3 s %.3f m\n", min_omega, r.state()[kY]);
  EXPECT_LT(min_omega, -0.01);
  EXPECT_LT(r.state()[kY], 0.0);
  EXPECT_GT(r.state()[kX], 2.0);
}

TEST(Rover, ResistiveJacobianMatchesFiniteDifferences) {
  const RoverParams p;
  const double pts[][2] = {{0.0, 0.0}, {0.5, 0.1}, {-1.2, 0.7}, {2.0, -1.5}, {0.01, 0.02}};
  for (const auto& pt : pts) {
    const double vx = pt[0];
    const double w = pt[1];
    const ResistiveJacobian j = resistive_jacobian(p, vx, w);
    auto ry = [&](double a, double b) {
      const Resistive r = resistive_forces(p, a, b);
      return r.m_r - p.x_icr * r.f_ry;
    };
    auto rx = [&](double a, double b) { return resistive_forces(p, a, b).f_rx; };
    const double h = 1e-7;
    EXPECT_NEAR(j.drx_dvx, (rx(vx + h, w) - rx(vx - h, w)) / (2 * h), 1e-4 * (1 + std::abs(j.drx_dvx)));
    EXPECT_NEAR(j.drx_dw, (rx(vx, w + h) - rx(vx, w - h)) / (2 * h), 1e-4 * (1 + std::abs(j.drx_dw)));
    EXPECT_NEAR(j.dry_dvx, (ry(vx + h, w) - ry(vx - h, w)) / (2 * h), 1e-4 * (1 + std::abs(j.dry_dvx)));
    EXPECT_NEAR(j.dry_dw, (ry(vx, w + h) - ry(vx, w - h)) / (2 * h), 1e-4 * (1 + std::abs(j.dry_dw)));
  }
}

TEST(Rover, FrictionDissipatesPower) {
  // F_rx v_x + (M_r - x_ICR F_ry) w >= 0 for all velocities (friction never injects energy).
  const RoverParams p;
  for (double vx = -3.0; vx <= 3.0; vx += 0.25) {
    for (double w = -3.0; w <= 3.0; w += 0.25) {
      const Resistive r = resistive_forces(p, vx, w);
      EXPECT_GE(r.f_rx * vx + (r.m_r - p.x_icr * r.f_ry) * w, -1e-12);
    }
  }
}

TEST(Rover, RejectsBadParameters) {
  RoverParams p;
  p.m = -1.0;
  EXPECT_THROW(Rover(p, MotorParams{}), std::invalid_argument);
  EXPECT_THROW(Rover(RoverParams{}, MotorParams{}, 0), std::invalid_argument);
}

}  // namespace
}  // namespace marc::plant
