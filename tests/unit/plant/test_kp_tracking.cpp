// Kozlowski-Pazderski tracking controller (issue 18, "Fbl as published") and the reference
// trajectories: derivatives of the references, closed-loop tracking on the nominal rover (true
// state) from an initial offset, the Lyapunov function along a run, the run on the EKF estimate,
// allocation-free step, configuration checks. Figures quoted in docs/plant.md §8b come from the
// printf lines here.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numbers>
#include <stdexcept>

#include "marc/plant/kp_tracking.hpp"
#include "marc/plant/simulation.hpp"
#include "marc/plant/trajectory.hpp"
#include "support/alloc_counter.hpp"

namespace marc::plant {
namespace {

constexpr double kPi = std::numbers::pi;

TrajectoryConfig circle_config() {
  TrajectoryConfig c;
  c.shape = TrajectoryShape::kCircle;
  c.size = 5.0;           // R = 5 m
  c.period = 10.0 * kPi;  // v_d = 1 m/s, w_d = 0.2 rad/s
  return c;
}

TrajectoryConfig eight_config() {
  TrajectoryConfig c;  // defaults: figure eight, A = 5 m, 40 s per loop
  c.shape = TrajectoryShape::kFigureEight;
  return c;
}

// ---------------------------------------------------------------- trajectories

void check_derivatives(const Trajectory& tr) {
  const double h = 1e-4;
  for (double t = 0.0; t < tr.config().period; t += 0.37) {
    const TrajectoryPoint p = tr.at(t);
    const TrajectoryPoint a = tr.at(t - h);
    const TrajectoryPoint b = tr.at(t + h);
    // Admissible for a unicycle: velocity along the heading.
    ASSERT_NEAR(p.x_dot, p.v * std::cos(p.theta), 1e-12) << t;
    ASSERT_NEAR(p.y_dot, p.v * std::sin(p.theta), 1e-12) << t;
    ASSERT_GT(p.v, 0.0);
    // Central differences of the position, heading, speed and yaw rate.
    EXPECT_NEAR((b.x - a.x) / (2 * h), p.x_dot, 1e-6) << t;
    EXPECT_NEAR((b.y - a.y) / (2 * h), p.y_dot, 1e-6) << t;
    EXPECT_NEAR((b.x_dot - a.x_dot) / (2 * h), p.x_ddot, 1e-6) << t;
    EXPECT_NEAR((b.y_dot - a.y_dot) / (2 * h), p.y_ddot, 1e-6) << t;
    EXPECT_NEAR(wrap_angle(b.theta - a.theta) / (2 * h), p.omega, 1e-6) << t;
    EXPECT_NEAR((b.v - a.v) / (2 * h), p.v_dot, 1e-6) << t;
    EXPECT_NEAR((b.omega - a.omega) / (2 * h), p.omega_dot, 1e-6) << t;
  }
}

TEST(Trajectory, CircleIsConstantSpeedAndTurnRate) {
  const Trajectory tr(circle_config());
  check_derivatives(tr);
  const TrajectoryPoint p0 = tr.at(0.0);
  EXPECT_NEAR(p0.x, 0.0, 1e-12);
  EXPECT_NEAR(p0.y, -5.0, 1e-12);
  EXPECT_NEAR(p0.theta, 0.0, 1e-12);
  for (double t = 0.0; t < 40.0; t += 1.3) {
    const TrajectoryPoint p = tr.at(t);
    EXPECT_NEAR(std::hypot(p.x, p.y), 5.0, 1e-12);
    EXPECT_NEAR(p.v, 1.0, 1e-12);
    EXPECT_NEAR(p.omega, 0.2, 1e-12);
    EXPECT_NEAR(p.v_dot, 0.0, 1e-12);
    EXPECT_NEAR(p.omega_dot, 0.0, 1e-12);
  }
  const TrajectoryPoint p1 = tr.at(10.0 * kPi);  // one period later: back at the start
  EXPECT_NEAR(p1.x, p0.x, 1e-9);
  EXPECT_NEAR(p1.y, p0.y, 1e-9);
}

TEST(Trajectory, FigureEightIsAGeronoLemniscateWithBoundedSpeed) {
  const Trajectory tr(eight_config());
  check_derivatives(tr);
  const double aw = 5.0 * 2.0 * kPi / 40.0;  // A * phase rate
  double v_lo = 1e9, v_hi = 0.0, w_lo = 1e9, w_hi = -1e9;
  for (double t = 0.0; t < 40.0; t += 0.01) {
    const TrajectoryPoint p = tr.at(t);
    // Gerono: x^4 = A^2 (x^2 - y^2) (x = A sin phi, y = A sin phi cos phi).
    const double x = p.x / 5.0;
    const double y = p.y / 5.0;
    ASSERT_NEAR(x * x * x * x, x * x - y * y, 1e-12) << t;
    v_lo = std::min(v_lo, p.v);
    v_hi = std::max(v_hi, p.v);
    w_lo = std::min(w_lo, p.omega);
    w_hi = std::max(w_hi, p.omega);
  }
  std::printf("figure eight A = 5 m, 40 s: v_d in [%.3f, %.3f] m/s, w_d in [%.3f, %.3f] rad/s\n", v_lo, v_hi, w_lo,
              w_hi);
  EXPECT_NEAR(v_lo, std::sqrt(7.0 / 16.0) * aw, 1e-4);  // min over cos^2(phi) = 3/8
  EXPECT_NEAR(v_hi, std::sqrt(2.0) * aw, 1e-4);         // at the crossing
  EXPECT_LT(w_lo, -0.3);                                // both turning directions
  EXPECT_GT(w_hi, 0.3);
  EXPECT_NEAR(tr.at(0.0).theta, kPi / 4.0, 1e-12);
}

TEST(Trajectory, ComReferenceSatisfiesTheSkidConstraint) {
  const Trajectory tr(eight_config());
  const RoverParams rp;
  const double h = 1e-4;
  for (double t = 0.0; t < 40.0; t += 0.53) {
    const TrajectoryPoint c = com_reference(tr.at(t), rp.x_icr);
    const TrajectoryPoint a = com_reference(tr.at(t - h), rp.x_icr);
    const TrajectoryPoint b = com_reference(tr.at(t + h), rp.x_icr);
    EXPECT_NEAR((b.x - a.x) / (2 * h), c.x_dot, 1e-6);
    EXPECT_NEAR((b.y - a.y) / (2 * h), c.y_dot, 1e-6);
    EXPECT_NEAR((b.x_dot - a.x_dot) / (2 * h), c.x_ddot, 1e-6);
    EXPECT_NEAR((b.y_dot - a.y_dot) / (2 * h), c.y_ddot, 1e-6);
    // Body-frame velocity of the COM: v_x = v_d, v_y = -x_ICR w_d (the rover's constraint).
    const double vx = c.x_dot * std::cos(c.theta) + c.y_dot * std::sin(c.theta);
    const double vy = -c.x_dot * std::sin(c.theta) + c.y_dot * std::cos(c.theta);
    EXPECT_NEAR(vx, c.v, 1e-12);
    EXPECT_NEAR(vy, -rp.x_icr * c.omega, 1e-12);
  }
}

TEST(Trajectory, RejectsInvalidConfig) {
  TrajectoryConfig c;
  c.size = 0.0;
  EXPECT_THROW(Trajectory{c}, std::invalid_argument);
  c = TrajectoryConfig{};
  c.period = -1.0;
  EXPECT_THROW(Trajectory{c}, std::invalid_argument);
  c = TrajectoryConfig{};
  c.center_x = std::nan("");
  EXPECT_THROW(Trajectory{c}, std::invalid_argument);
}

// ---------------------------------------------------------------- closed loop on the truth

struct RunStats {
  double max_err = 0.0;       ///< max COM position error over the run [m]
  double max_err_late = 0.0;  ///< max COM error for t >= t_late [m]
  double min_err_late = 1e9;  ///< min COM error for t >= t_late [m]
  double rms_late = 0.0;      ///< RMS COM error for t >= t_late [m]
  double final_err = 0.0;     ///< COM error at the end [m]
  double settle = 0.0;        ///< last time the COM error exceeded 0.1 m [s]
  int saturated_steps = 0;
  double v0 = 0.0;                 ///< V at t = 0
  double v_end = 0.0;              ///< V at the end
  double v_at_20 = 0.0;            ///< V at t = 20 s
  double max_dv = -1e9;            ///< max V_{k+1} - V_k
  double max_v_rate = -1e9;        ///< max design V' over the run
  double max_rate_mismatch = 0.0;  ///< max |finite-difference V' - design V'| / (|V'| + 1e-6 V0)
};

/// Rover (true state fed back, RK4 with 2 substeps per control step h) tracking `tcfg` from the
/// trajectory's COM start offset by (dx, dy, dth); `moving`: starting at the reference speeds.
RunStats run_truth(const TrajectoryConfig& tcfg, double dx, double dy, double dth, bool moving, double duration,
                   double h = kTs, double t_late = 30.0, const KpTrackingConfig& kcfg = {}) {
  const Trajectory tr(tcfg);
  const RoverParams rp;
  const MotorParams mp;
  Rover rover(rp, mp, 2);
  KpTrackingController ctl(rp, mp, kcfg);
  const TrajectoryPoint c0 = com_reference(tr.at(0.0), rp.x_icr);
  RoverVector s0;
  s0 << c0.x + dx, c0.y + dy, c0.theta + dth, moving ? c0.v : 0.0, moving ? c0.omega : 0.0;
  rover.reset(s0);
  const Motor4 gain{1.0, 1.0, 1.0, 1.0};
  RunStats r;
  double sum2 = 0.0;
  long n_late = 0;
  double v_prev = 0.0, rate_prev = 0.0;
  const long steps = std::lround(duration / h);
  for (long k = 0; k <= steps; ++k) {
    const double t = static_cast<double>(k) * h;
    const TrajectoryPoint ref = tr.at(t);
    const KpTrackingOutput& o = ctl.step(t, rover.state(), ref);
    const TrajectoryPoint c = com_reference(ref, rp.x_icr);
    double e = std::hypot(rover.state()[kX] - c.x, rover.state()[kY] - c.y);
    if (!std::isfinite(e)) e = 1e9;
    r.max_err = std::max(r.max_err, e);
    if (e > 0.1) r.settle = t;
    if (t >= t_late) {
      r.max_err_late = std::max(r.max_err_late, e);
      r.min_err_late = std::min(r.min_err_late, e);
      sum2 += e * e;
      ++n_late;
    }
    r.final_err = e;
    if (o.saturated) ++r.saturated_steps;
    if (k == 0) {
      r.v0 = o.lyapunov;
    } else {
      r.max_dv = std::max(r.max_dv, o.lyapunov - v_prev);
      const double fd = (o.lyapunov - v_prev) / h;
      const double design = 0.5 * (o.lyapunov_rate + rate_prev);
      if (t <= 10.0) {  // while V is well above rounding
        r.max_rate_mismatch = std::max(r.max_rate_mismatch, std::abs(fd - design) / (std::abs(design) + 1e-6 * r.v0));
      }
    }
    r.max_v_rate = std::max(r.max_v_rate, o.lyapunov_rate);
    if (std::abs(t - 20.0) < 0.5 * h) r.v_at_20 = o.lyapunov;
    r.v_end = o.lyapunov;
    v_prev = o.lyapunov;
    rate_prev = o.lyapunov_rate;
    rover.step(o.u, gain, h);
  }
  r.rms_late = std::sqrt(sum2 / static_cast<double>(std::max(1L, n_late)));
  return r;
}

void print_run(const char* name, const RunStats& r) {
  std::printf(
      "%s: COM error max %.3f m, t>=30 s RMS %.4f / max %.4f / min %.4f m, final %.4f m, "
      "< 0.1 m from %.2f s, saturated steps %d, V0 %.3f, V(20 s) %.3g, V(end) %.3g, "
      "max dV/step %.3g, max V' %.3g\n",
      name, r.max_err, r.rms_late, r.max_err_late, r.min_err_late, r.final_err, r.settle, r.saturated_steps, r.v0,
      r.v_at_20, r.v_end, r.max_dv, r.max_v_rate);
}

// Bound after settling (docs/plant.md §8b): with w, z~, eta~ -> 0, |z| = delta_d -> eps1, and
// |P - P_d| = sqrt(z2^2 + e^2) with e = (w + z1 z2) / 2, so |P - P_d| <= delta_d (1 + delta_d/2);
// the COM is 0.2 m from P, adding |x_ICR| |z1| <= 0.2 delta_d. At t = 30 s delta_d = 3
// exp(-9) + 0.05 = 0.0504, so the COM error is below 1.23 eps1 ~ 0.062 m; the test allows 0.065.
// The oscillator keeps |z| = eps1, so the error does not go to zero either: on the circle
// (constant w_d, v_d) z_d settles at -eps1 [w_d, v_d] / |.|, a lag of 0.98 eps1.
constexpr double kEps = 0.05;
constexpr double kLateBound = 0.065;

TEST(KpTracking, TracksCircleFromOffsetFromRest) {
  const RunStats r = run_truth(circle_config(), 0.3, -0.4, 0.3, false, 80.0);
  print_run("K&P circle, offset (0.3, -0.4) m / 0.3 rad, from rest", r);
  EXPECT_LT(r.max_err, 0.6);  // starts at 0.5 m: the transient barely grows it
  EXPECT_LT(r.settle, 20.0);
  EXPECT_LT(r.max_err_late, kLateBound);
  EXPECT_GT(r.min_err_late, 0.8 * kEps);  // practical tracking: stays on the eps1 ring
  EXPECT_NEAR(r.rms_late, kEps, 0.01);
  EXPECT_EQ(r.saturated_steps, 0);
}

TEST(KpTracking, TracksFigureEightFromOffsetFromRest) {
  const RunStats r = run_truth(eight_config(), 0.3, -0.4, 0.3, false, 80.0);
  print_run("K&P figure eight, offset (0.3, -0.4) m / 0.3 rad, from rest", r);
  EXPECT_LT(r.max_err, 0.6);
  EXPECT_LT(r.settle, 20.0);
  EXPECT_LT(r.max_err_late, kLateBound);
  EXPECT_LT(r.rms_late, kEps);
  EXPECT_GT(r.rms_late, 0.5 * kEps);
  EXPECT_EQ(r.saturated_steps, 0);
}

// The Lyapunov function of the cascade along a nominal (unsaturated) run: the design V' is
// negative at every step, V decreases from step to step up to the sampling error (O(h^2) per
// step: < 2e-7 at h = 10 ms, V0 ~ 5), V(20 s) < 1e-4 V0, and the finite-difference slope of V
// agrees with the design V' = -k1 w^2 - k2 |z~|^2 - k_v v~^2 - k_w w~^2 (which checks the analytic
// eta_r' of the backstepping step: a wrong one would leave an uncancelled cross term).
TEST(KpTracking, LyapunovDecreasesAlongANominalRun) {
  for (const TrajectoryConfig& tc : {circle_config(), eight_config()}) {
    const RunStats r = run_truth(tc, 0.3, -0.4, 0.3, true, 60.0);
    print_run(tc.shape == TrajectoryShape::kCircle ? "V, circle" : "V, figure eight", r);
    EXPECT_EQ(r.saturated_steps, 0);
    EXPECT_LT(r.max_v_rate, 0.0);
    EXPECT_LT(r.max_dv, 1e-6);
    EXPECT_LT(r.v_at_20, 1e-4 * r.v0);
    EXPECT_LT(r.v_end, 1e-4 * r.v0);
    EXPECT_LT(r.max_rate_mismatch, 0.05);
    // At 1 ms control steps the mismatch shrinks with h (first order) and so does dV.
    const RunStats fine = run_truth(tc, 0.3, -0.4, 0.3, true, 20.0, 0.001);
    std::printf("  at h = 1 ms: max |dV/dt - V'| / |V'| = %.4f (h = 10 ms: %.4f), max dV %.3g\n",
                fine.max_rate_mismatch, r.max_rate_mismatch, fine.max_dv);
    EXPECT_LT(fine.max_rate_mismatch, 0.01);
    EXPECT_LT(fine.max_rate_mismatch, 0.5 * r.max_rate_mismatch);
    EXPECT_LT(fine.max_dv, 1e-9);
  }
}

// The region the tuning was chosen for: from rest, offsets up to 1.6 m and 1.5 rad, both shapes,
// every run converges to the eps1 ring (saturation only in the first 1.5 s).
TEST(KpTracking, RecoversFromLargeOffsetsFromRest) {
  const double offsets[][3] = {{0.3, -0.4, 0.3},  {-0.5, 0.5, -0.5}, {1.0, 0.0, 0.0}, {0.0, 1.0, 0.5},
                               {-1.0, -1.0, 1.0}, {0.0, 0.0, 0.0},   {0.5, 0.5, 1.5}, {-1.5, 0.5, -1.0}};
  double worst_max = 0.0, worst_late = 0.0, worst_settle = 0.0;
  int worst_sat = 0;
  for (const TrajectoryConfig& tc : {circle_config(), eight_config()}) {
    for (const auto& o : offsets) {
      const RunStats r = run_truth(tc, o[0], o[1], o[2], false, 60.0);
      EXPECT_LT(r.max_err_late, kLateBound) << o[0] << " " << o[1] << " " << o[2];
      EXPECT_LT(r.settle, 25.0) << o[0] << " " << o[1] << " " << o[2];
      EXPECT_LT(r.saturated_steps, 250) << o[0] << " " << o[1] << " " << o[2];
      worst_max = std::max(worst_max, r.max_err);
      worst_late = std::max(worst_late, r.max_err_late);
      worst_settle = std::max(worst_settle, r.settle);
      worst_sat = std::max(worst_sat, r.saturated_steps);
    }
  }
  std::printf(
      "K&P 16 runs from rest: worst max error %.3f m, worst t>=30 s error %.4f m, worst "
      "settling (< 0.1 m) %.2f s, worst saturated steps %d\n",
      worst_max, worst_late, worst_settle, worst_sat);
}

// ---------------------------------------------------------------- on the EKF estimate

// The cascade on the Simulation's estimate (as the learned controller runs), starting at rest
// on the trajectory, with eps1 = kKpEpsilonOnEstimate: bounded, the error settles near eps1.
TEST(KpTracking, TracksOnTheEkfEstimate) {
  for (const TrajectoryConfig& tc : {circle_config(), eight_config()}) {
    for (std::uint64_t seed : {1U, 2U, 3U}) {
      const Trajectory tr(tc);
      SimulationConfig sc;
      sc.seed = seed;
      const TrajectoryPoint c0 = com_reference(tr.at(0.0), sc.rover.x_icr);
      sc.initial_state << c0.x, c0.y, c0.theta, 0.0, 0.0;
      Simulation sim(sc);
      KpTrackingConfig kc;
      kc.epsilon1 = kKpEpsilonOnEstimate;
      KpTrackingController ctl(sc.rover, sc.motor, kc);
      double sum2 = 0.0, max_err = 0.0, final_err = 0.0;
      long n = 0;
      int sat = 0;
      const StepOutput* o = &sim.output();
      for (int k = 0; k < 6000; ++k) {
        const KpTrackingOutput& c = ctl.step(o->time, o->estimate, tr.at(o->time));
        if (c.saturated) ++sat;
        o = &sim.step(c.u);
        const TrajectoryPoint r = com_reference(tr.at(o->time), sc.rover.x_icr);
        double e = std::hypot(o->truth[kX] - r.x, o->truth[kY] - r.y);
        if (!std::isfinite(e)) e = 1e9;
        max_err = std::max(max_err, e);
        final_err = e;
        if (o->time >= 20.0) {
          sum2 += e * e;
          ++n;
        }
      }
      const double rms = std::sqrt(sum2 / static_cast<double>(n));
      std::printf(
          "K&P on the estimate, %s, seed %llu, eps1 %.2f: COM error t>=20 s RMS %.3f m, max %.3f "
          "m, final %.3f m, saturated steps %d\n",
          tc.shape == TrajectoryShape::kCircle ? "circle" : "figure eight", static_cast<unsigned long long>(seed),
          kc.epsilon1, rms, max_err, final_err, sat);
      EXPECT_LT(rms, 1.2 * kc.epsilon1);
      EXPECT_LT(max_err, 1.3 * kc.epsilon1);
      EXPECT_LT(sat, 50);
    }
  }
}

// ---------------------------------------------------------------- contract

TEST(KpTracking, StepDoesNotAllocate) {
  const Trajectory tr(eight_config());
  const RoverParams rp;
  const MotorParams mp;
  Rover rover(rp, mp, 2);
  KpTrackingController ctl(rp, mp);
  const TrajectoryPoint c0 = com_reference(tr.at(0.0), rp.x_icr);
  RoverVector s0;
  s0 << c0.x + 0.2, c0.y, c0.theta, 0.0, 0.0;
  rover.reset(s0);
  const Motor4 gain{1.0, 1.0, 1.0, 1.0};
  const std::uint64_t before = marc::test::allocation_count();
  double sum = 0.0;
  for (int k = 0; k < 2000; ++k) {
    const double t = k * kTs;
    const KpTrackingOutput& o = ctl.step(t, rover.state(), tr.at(t));
    sum += o.u[0];
    rover.step(o.u, gain, kTs);
  }
  ctl.reset();
  sum += ctl.step(20.0, rover.state(), tr.at(20.0)).u[1];
  EXPECT_EQ(marc::test::allocation_count() - before, 0U);
  EXPECT_TRUE(std::isfinite(sum));
}

TEST(KpTracking, ResetRestartsTheOscillator) {
  const Trajectory tr(circle_config());
  const RoverParams rp;
  KpTrackingController ctl(rp, MotorParams{});
  RoverVector s;
  s << 0.1, -5.2, 0.1, 0.5, 0.0;
  const KpTrackingOutput a = ctl.step(3.0, s, tr.at(3.0));
  EXPECT_NEAR(a.delta, 3.0 + 0.05, 1e-12);  // the clock starts at the first step
  EXPECT_NEAR(std::hypot(a.zd1, a.zd2), a.delta, 1e-12);
  const KpTrackingOutput b = ctl.step(4.0, s, tr.at(4.0));
  EXPECT_NEAR(b.delta, 3.0 * std::exp(-0.3) + 0.05, 1e-12);
  EXPECT_NEAR(std::hypot(b.zd1, b.zd2), b.delta, 1e-12);
  ctl.reset();
  const KpTrackingOutput c = ctl.step(4.0, s, tr.at(4.0));
  EXPECT_NEAR(c.delta, 3.05, 1e-12);
  // The default z_d(0) is the tracking equilibrium -delta [w_d, v_d] / |[w_d, v_d]|.
  const double nr = std::hypot(0.2, 1.0);
  EXPECT_NEAR(c.zd1, -3.05 * 0.2 / nr, 1e-9);
  EXPECT_NEAR(c.zd2, -3.05 * 1.0 / nr, 1e-9);
}

TEST(KpTracking, RejectsInvalidConfig) {
  const RoverParams rp;
  const MotorParams mp;
  const auto bad = [&](auto mutate) {
    KpTrackingConfig c;
    mutate(c);
    EXPECT_THROW(KpTrackingController(rp, mp, c), std::invalid_argument);
  };
  bad([](KpTrackingConfig& c) { c.k1 = 0.0; });
  bad([](KpTrackingConfig& c) { c.k2 = -1.0; });
  bad([](KpTrackingConfig& c) { c.epsilon1 = 0.0; });
  bad([](KpTrackingConfig& c) { c.alpha0 = -0.1; });
  bad([](KpTrackingConfig& c) { c.k_v = std::nan(""); });
  bad([](KpTrackingConfig& c) { c.friction_compensation = 1.5; });
  EXPECT_NO_THROW(KpTrackingController(rp, mp, KpTrackingConfig{}));
}

}  // namespace
}  // namespace marc::plant
