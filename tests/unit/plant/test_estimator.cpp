// Encoder filters and the 16-state EKF: Jacobians, consistency, sensor exclusion.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "marc/plant/ekf.hpp"
#include "marc/plant/encoder_filter.hpp"
#include "marc/plant/simulation.hpp"
#include "plant_test_util.hpp"

namespace marc::plant {
namespace {

TEST(EncoderFilter, InformationFormEqualsMatrixForm) {
  SideEncoderFilter f;
  const double q = 1.0, r1 = 2.0, r2 = 5.0, p0 = 3.0;
  f.configure(q, r1, r2, p0, 1e8);
  f.reset(1.0);
  // Matrix form of eq. 6.21-6.25 for one step.
  const double pm = p0 + q;
  Eigen::Vector2d h(1.0, 1.0);
  Eigen::Matrix2d r = Eigen::Vector2d(r1, r2).asDiagonal();
  Eigen::Vector2d z(4.0, 2.5);
  const Eigen::Matrix2d s = h * pm * h.transpose() + r;
  const Eigen::RowVector2d k = pm * h.transpose() * s.inverse();
  const double x_expected = 1.0 + k * (z - h * 1.0);
  const double p_expected = (1.0 - (k * h)(0)) * pm;
  f.step(z[0], true, z[1], true);
  EXPECT_NEAR(f.x(), x_expected, 1e-12);
  EXPECT_NEAR(f.p(), p_expected, 1e-12);
}

TEST(EncoderFilter, ExcludingOneEncoderFollowsTheOther) {
  EncoderFusion fus;
  fus.set_r(0, kExcludedR);
  for (int i = 0; i < 200; ++i) {
    fus.step({0.0, 10.0, 5.0, 5.0}, {true, true, true, true});
  }
  EXPECT_NEAR(fus.left().x(), 10.0, 1e-6);
  EXPECT_NEAR(fus.right().x(), 5.0, 1e-6);
  EXPECT_THROW(fus.set_r(0, -1.0), std::invalid_argument);
  EXPECT_THROW(fus.set_r(7, 1.0), std::invalid_argument);
}

TEST(Ekf, RoverJacobianMatchesFiniteDifferences) {
  IntegratedEkf ekf;
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  double worst = 0.0;
  for (int t = 0; t < 200; ++t) {
    RoverVector x;
    x << 10 * uni(rng), 10 * uni(rng), 3.1 * uni(rng), 3 * uni(rng), 3 * uni(rng);
    if (t < 20) {
      x[kVx] *= 0.01;  // near the friction smoothing knee
      x[kOmega] *= 0.01;
    }
    const Motor4 u{uni(rng), uni(rng), uni(rng), uni(rng)};
    const Matrix5 a = ekf.rover_jacobian(x, u);
    for (int j = 0; j < 5; ++j) {
      const double h = 1e-6 * std::max(1.0, std::abs(x[j])) * (j >= 3 ? 0.01 : 1.0);
      RoverVector xp = x, xm = x;
      xp[j] += h;
      xm[j] -= h;
      const RoverVector col = (ekf.rover_model(xp, u) - ekf.rover_model(xm, u)) / (2 * h);
      for (int i = 0; i < 5; ++i) {
        const double err = std::abs(col[i] - a(i, j)) / (1.0 + std::abs(a(i, j)));
        worst = std::max(worst, err);
        EXPECT_LT(err, 1e-5) << "d f" << i << " / d x" << j << " at t=" << t;
      }
    }
  }
  std::printf("worst relative Jacobian error vs central differences: %.2e\n", worst);
}

TEST(Ekf, TransitionAndMeasurementJacobians) {
  IntegratedEkf ekf;
  // INS block: Phi(dt) is a semigroup, Phi(2 dt) = Phi(dt)^2; compare with a direct expm.
  const InsErrorModel ins;
  const Matrix8 p1 = ins_transition(ins, kTs);
  const Matrix8 p2 = ins_transition(ins, 2 * kTs);
  EXPECT_LT((p1 * p1 - p2).cwiseAbs().maxCoeff(), 1e-14);
  // Schuler oscillation: exp(F T) on the N channel over one Schuler period returns dp_N.
  InsErrorModel no_cor = ins;
  no_cor.earth_rate = 0.0;
  const double period = 2.0 * std::numbers::pi / ins.schuler;
  const Matrix8 full = ins_transition(no_cor, period);
  EXPECT_NEAR(full(0, 0), 1.0, 1e-9);
  EXPECT_NEAR(full(2, 2), 1.0, 1e-9);
  // Measurement Jacobian vs finite differences of h(x).
  EkfVector x = EkfVector::Random();
  const MeasJacobian h = IntegratedEkf::measurement_jacobian();
  for (int j = 0; j < kEkfStates; ++j) {
    EkfVector xp = x, xm = x;
    xp[j] += 1e-6;
    xm[j] -= 1e-6;
    const MeasVector col = (IntegratedEkf::measurement(xp) - IntegratedEkf::measurement(xm)) / 2e-6;
    for (int i = 0; i < kEkfMeasurements; ++i) {
      EXPECT_NEAR(col[i], h(i, j), 1e-9);
    }
  }
  // Block structure of Phi.
  const EkfMatrix phi = ekf.transition_jacobian(x, {0.1, 0.2, 0.3, 0.4});
  EXPECT_EQ((phi.block<5, 11>(0, 5).cwiseAbs().maxCoeff()), 0.0);
  EXPECT_EQ((phi.block<3, 8>(5, 8).cwiseAbs().maxCoeff()), 0.0);
  EXPECT_NEAR(phi(5, 5), std::exp(-kTs / 37.0), 1e-15);
  EXPECT_NEAR(phi(7, 7), std::exp(-kTs / 32.0), 1e-15);
}

TEST(Ekf, CovariancePredictionMatchesDenseFormula) {
  IntegratedEkf ekf;
  RoverVector x0;
  x0 << 1, 2, 0.3, 1.0, 0.2;
  ekf.reset(x0);
  EkfMeasurement z;
  z.gps = Vector3(1.5, 2.5, 0);
  z.gps_valid = true;
  z.ins = Vector3(1.1, 2.1, 0);
  z.ins_valid = true;
  z.ins_heading = 0.31;
  z.v_left = 0.95;
  z.v_right = 1.05;
  z.var_left = z.var_right = 0.004;
  z.enc_valid = true;
  ekf.update(z);  // make P dense
  const Motor4 u{0.2, 0.2, 0.4, 0.4};
  const EkfMatrix phi = ekf.transition_jacobian(ekf.x(), u);
  EkfVector q;
  q << 2, 2, 0.001, 2, 0.001, 0.0520, 0.0425, 0.0012, 0, 0, 0, 0, 4.558e-16, 4.558e-16, 0, 0;
  const EkfMatrix expected = phi * ekf.P() * phi.transpose() + EkfMatrix(q.asDiagonal());
  ekf.predict(u);
  EXPECT_LT((ekf.P() - expected).cwiseAbs().maxCoeff(), 1e-12);
}

// Consistency over 20 seeds on the case-1 closed loop (Fbl): normalized estimation error
// squared for the states the thesis tuning makes observable: X, Y, theta, v_x, omega and the
// three GPS error states. The INS error states have P0 = Q = 0 horizontally (they stay 0 in
// truth and filter) and are excluded.
TEST(Ekf, ConsistencyOverTwentySeeds) {
  constexpr int kSeeds = 20;
  constexpr int kSteps = 3000;
  const std::array<int, 8> idx{0, 1, 2, 3, 4, 5, 6, 7};
  std::vector<double> nees_per_block(8, 0.0);
  double nees_total = 0.0;
  double nees_pose = 0.0;
  long n = 0;
  for (int s = 0; s < kSeeds; ++s) {
    Simulation sim(test::case1_config(100 + s));
    test::run_fbl(sim, kSteps, [&](Simulation& sm, const StepOutput& out) {
      if (out.step < 200) {
        return;  // initial transient of the GPS error estimate
      }
      EkfVector truth = EkfVector::Zero();
      truth.head<5>() = out.truth;
      truth.segment<3>(5) = sm.sensors().gps_error();
      Eigen::Matrix<double, 8, 1> e;
      Eigen::Matrix<double, 8, 8> p;
      for (int i = 0; i < 8; ++i) {
        e[i] = sm.ekf().x()[idx[i]] - truth[idx[i]];
        for (int j = 0; j < 8; ++j) {
          p(i, j) = sm.ekf().P()(idx[i], idx[j]);
        }
      }
      e[2] = wrap_angle(e[2]);
      nees_total += e.dot(p.ldlt().solve(e));
      const Eigen::Vector3d ep = e.head<3>();
      nees_pose += ep.dot(p.topLeftCorner<3, 3>().ldlt().solve(ep));
      for (int i = 0; i < 8; ++i) {
        nees_per_block[static_cast<std::size_t>(i)] += e[i] * e[i] / p(i, i);
      }
      ++n;
    });
  }
  const double mean_total = nees_total / n;
  const double mean_pose = nees_pose / n;
  std::printf("EKF NEES over %d seeds x %d steps: 8 states %.3f (dof 8), pose %.3f (dof 3)\n", kSeeds, kSteps,
              mean_total, mean_pose);
  const char* names[] = {"X", "Y", "theta", "v_x", "omega", "gpsN", "gpsE", "gpsD"};
  for (int i = 0; i < 8; ++i) {
    std::printf("  normalized error^2 %-6s %.3f\n", names[i], nees_per_block[static_cast<std::size_t>(i)] / n);
  }
  // Documented check (docs/plant.md): the filter must not be over-confident. The seed average of
  // NEES at one step is chi2(8 * 20) / 20; its 99 % upper bound is 10.1. We average over time
  // too, so compare the grand mean with that bound; a lower bound of 0.5 x dof flags a filter
  // that is uselessly conservative.
  for (int i : {0, 1, 5, 6, 7}) {  // X, Y, GPS errors: matched model, must be ~1
    EXPECT_NEAR(nees_per_block[static_cast<std::size_t>(i)] / n, 1.0, 0.15) << names[i];
  }
  // theta, v_x, omega: Q_rov larger than the true process noise (the simulation has none: no
  // slip, the filter's model with the exact commands), so e^2/P < 1; measured 0.585, 0.732 and
  // 0.030 (docs/plant.md says why omega is so low). The lower bounds are about 2/3 and 1/3 of
  // those: a filter whose variances are inflated 1.5x (theta, v_x) or 3x (omega) beyond today's
  // fails them, as does one that is uselessly cautious on any state.
  const std::array<double, 3> lower{0.4, 0.5, 0.01};
  for (int i : {2, 3, 4}) {
    const double v = nees_per_block[static_cast<std::size_t>(i)] / n;
    EXPECT_LT(v, 1.15) << names[i];
    EXPECT_GT(v, lower[static_cast<std::size_t>(i - 2)]) << names[i] << ": far too cautious";
  }
  EXPECT_LT(mean_total, 10.1);
  EXPECT_GT(mean_total, 4.0);
  EXPECT_LT(mean_pose, 3.0 * 1.32);
}

struct ExclusionRow {
  const char* name;
  double pos_rms;
  double vx_rms;
  double omega_rms;
  double theta_rms;
};

ExclusionRow run_exclusion(const char* name, int module, int seeds) {
  double pos = 0, vx = 0, om = 0, th = 0;
  long n = 0;
  for (int s = 0; s < seeds; ++s) {
    Simulation sim(test::case1_config(500 + s));
    if (module >= 0) {
      EXPECT_TRUE(sim.exclude_sensor(static_cast<SensorModule>(module)).ok);
    }
    test::run_fbl(sim, 3000, [&](Simulation&, const StepOutput& out) {
      const RoverVector e = out.estimate - out.truth;
      pos += e[kX] * e[kX] + e[kY] * e[kY];
      vx += e[kVx] * e[kVx];
      om += e[kOmega] * e[kOmega];
      th += wrap_angle(e[kTheta]) * wrap_angle(e[kTheta]);
      ++n;
    });
  }
  return {name, std::sqrt(pos / n), std::sqrt(vx / n), std::sqrt(om / n), std::sqrt(th / n)};
}

TEST(Ekf, ErrorWithEachModuleExcluded) {
  constexpr int kSeeds = 5;
  std::vector<ExclusionRow> rows;
  rows.push_back(run_exclusion("all sensors", -1, kSeeds));
  const char* names[] = {"without enc1", "without enc2", "without enc3", "without enc4", "without gps", "without ins"};
  for (int m = 0; m < kSensorModules; ++m) {
    rows.push_back(run_exclusion(names[m], m, kSeeds));
  }
  std::printf(
      "| configuration | position RMS [m] | v_x RMS [m/s] | omega RMS [rad/s] | "
      "theta RMS [rad] |\n|---|---|---|---|---|\n");
  for (const auto& r : rows) {
    std::printf("| %s | %.4f | %.4f | %.4f | %.4f |\n", r.name, r.pos_rms, r.vx_rms, r.omega_rms, r.theta_rms);
  }
  const ExclusionRow& all = rows[0];
  for (int m = 1; m <= 4; ++m) {
    EXPECT_GT(rows[static_cast<std::size_t>(m)].vx_rms, all.vx_rms * 1.05) << rows[m].name;
    EXPECT_LT(rows[static_cast<std::size_t>(m)].pos_rms, all.pos_rms * 1.5) << rows[m].name;
  }
  EXPECT_LT(rows[5].pos_rms, all.pos_rms * 1.5);  // GPS adds little next to the INS
  EXPECT_GT(rows[6].pos_rms, all.pos_rms * 3.0);  // without INS only the drifting GPS is left
}

// Case 2: encoder 1 reads 0 from step 500. Without reconfiguration the left side estimate is
// pulled to half the true speed; raising R_enc1 (what the planner does) restores it.
TEST(EncoderFilter, EncoderOffDegradesGracefullyWhenItsRIsRaised) {
  auto run = [](bool reconfigure, double& vl_rms_after, bool& reached) {
    Simulation sim(test::case1_config(42));
    sim.faults().add(thesis_case_faults(ThesisCase::kCase2)[0]);
    double sum = 0;
    long n = 0;
    reached = false;
    test::run_fbl(sim, 4000, [&](Simulation& s, const StepOutput& out) {
      if (reconfigure && out.step == 560) {
        EXPECT_TRUE(s.exclude_sensor(SensorModule::kEnc1).ok);
      }
      if (out.step > 600 && out.step < 1500) {
        const double vl_true = out.truth[kVx] - s.config().rover.c * out.truth[kOmega];
        sum += (out.v_left - vl_true) * (out.v_left - vl_true);
        ++n;
      }
      reached = reached || out.reference.goal_reached;
    });
    vl_rms_after = std::sqrt(sum / n);
  };
  double rms_fault = 0, rms_reconf = 0;
  bool reached_fault = false, reached_reconf = false;
  run(false, rms_fault, reached_fault);
  run(true, rms_reconf, reached_reconf);
  // Nominal side-speed error for reference.
  Simulation nominal(test::case1_config(42));
  double sum = 0;
  long n = 0;
  test::run_fbl(nominal, 1500, [&](Simulation& s, const StepOutput& out) {
    if (out.step > 600) {
      const double vl_true = out.truth[kVx] - s.config().rover.c * out.truth[kOmega];
      sum += (out.v_left - vl_true) * (out.v_left - vl_true);
      ++n;
    }
  });
  const double rms_nominal = std::sqrt(sum / n);
  std::printf("v_L RMS error: nominal %.4f, enc1 off %.4f, enc1 off + R raised %.4f m/s\n", rms_nominal, rms_fault,
              rms_reconf);
  EXPECT_GT(rms_fault, 0.5);
  EXPECT_LT(rms_reconf, 2.0 * rms_nominal);
  EXPECT_TRUE(reached_reconf);
}

}  // namespace
}  // namespace marc::plant
