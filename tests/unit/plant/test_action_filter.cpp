// Action low-pass filter: frequency response, group delay, time-domain behaviour.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <complex>
#include <cstdio>
#include <numbers>

#include "marc/plant/action_filter.hpp"

namespace marc::plant {
namespace {

double mag_db(double f) { return 20.0 * std::log10(std::abs(ActionFilter::response(f))); }

TEST(ActionFilter, PassbandRippleAndStopbandAttenuation) {
  double pb_max = -1e9, pb_min = 1e9, sb_max = -1e9;
  for (int i = 0; i <= 30000; ++i) {
    const double f = 30.0 * i / 30000.0;
    const double m = mag_db(f);
    pb_max = std::max(pb_max, m);
    pb_min = std::min(pb_min, m);
  }
  for (int i = 0; i <= 10000; ++i) {
    const double f = 40.0 + 10.0 * i / 10000.0;
    sb_max = std::max(sb_max, mag_db(f));
  }
  const double a40 = -mag_db(40.0);
  std::printf(
      "action filter: passband ripple %.4f dB (max %.4f, min %.4f), attenuation at 40 Hz "
      "%.2f dB, min attenuation on [40, 50] Hz %.2f dB\n",
      pb_max - pb_min, pb_max, pb_min, a40, -sb_max);
  EXPECT_LT(pb_max - pb_min, 0.1 + 1e-6);
  EXPECT_LT(pb_max, 1e-6);
  EXPECT_GE(a40, 60.0);
  EXPECT_GE(-sb_max, 60.0);
  EXPECT_NEAR(ActionFilter::dc_gain(), 1.0, 1e-12);  // odd-order elliptic: 0 dB at DC
}

TEST(ActionFilter, GroupDelay) {
  const double freqs[] = {0.1, 5.0, 10.0, 20.0, 25.0, 30.0};
  const double expected[] = {1.1522, 1.1776, 1.2719, 2.0169, 3.0751, 8.1966};  // SciPy
  for (int i = 0; i < 6; ++i) {
    const double gd = ActionFilter::group_delay_samples(freqs[i]);
    std::printf("group delay at %5.1f Hz: %.4f samples = %.2f ms\n", freqs[i], gd, gd * 10.0);
    EXPECT_NEAR(gd, expected[i], 2e-3);
  }
}

TEST(ActionFilter, TimeDomainMatchesResponse) {
  // A 45 Hz sine is attenuated by >= 60 dB in steady state; a 2 Hz sine passes with the
  // predicted delay; a constant passes unchanged after reset(u0).
  auto steady_amplitude = [](double f) {
    ActionFilter flt;
    double amp = 0.0;
    for (int k = 0; k < 4000; ++k) {
      const double y = flt.filter_channel(0, std::sin(2.0 * std::numbers::pi * f * k / 100.0));
      if (k > 2000) {
        amp = std::max(amp, std::abs(y));
      }
    }
    return amp;
  };
  EXPECT_LT(steady_amplitude(45.0), 1e-3);
  EXPECT_NEAR(steady_amplitude(2.0), std::abs(ActionFilter::response(2.0)), 1e-3);

  ActionFilter flt;
  flt.reset(0.4);
  for (int k = 0; k < 50; ++k) {
    const Motor4 y = flt.filter({0.4, 0.4, 0.4, 0.4});
    EXPECT_NEAR(y[3], 0.4, 1e-12);
  }
  // Output stays within [-1, 1] under a full-scale square wave (overshoot clamped).
  ActionFilter sq;
  for (int k = 0; k < 400; ++k) {
    const double u = (k / 50) % 2 == 0 ? 1.0 : -1.0;
    const Motor4 y = sq.filter({u, u, u, u});
    EXPECT_LE(std::abs(y[0]), 1.0);
  }
}

}  // namespace
}  // namespace marc::plant
