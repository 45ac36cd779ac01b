#pragma once
// Action smoothing filter (thesis §6.4.2.1, SPEC §5): low-pass IIR at f_s = 100 Hz, passband
// 0-30 Hz, >= 60 dB attenuation from 40 Hz to Nyquist.
//
// Design (offline, plant/tools/design_action_filter.py, SciPy 1.10.1):
//   scipy.signal.ellipord(30, 40, 0.1, 60, fs=100) -> order 5
//   scipy.signal.ellip(5, 0.1, 60.5, 30, btype='low', output='sos', fs=100)
// i.e. a 5th-order elliptic (Cauer) low-pass, 0.1 dB passband ripple, 60.5 dB stopband (0.5 dB
// margin over the requirement). The second-order sections are hard-coded below and run as
// direct-form-II-transposed biquads, one state set per motor channel. Measured in the unit test:
// ripple 0.100 dB, attenuation 66.6 dB at 40 Hz and >= 60.5 dB on [40, 50] Hz, group delay 1.15
// samples (11.5 ms) at DC, 2.0 samples at 20 Hz, 8.2 samples at 30 Hz.

#include <array>
#include <complex>

#include "marc/plant/params.hpp"

namespace marc::plant {

class ActionFilter {
 public:
  static constexpr int kSections = 3;
  /// Each row: b0, b1, b2, a0 (= 1), a1, a2.
  static const std::array<std::array<double, 6>, kSections> kSos;

  ActionFilter() { reset(); }
  /// Zero state, or steady state for a constant input u0 on every channel.
  void reset(double u0 = 0.0);
  /// Filters one sample of the 4 motor actions. The output is clamped to [-1, 1] (the elliptic
  /// step response overshoots slightly).
  Motor4 filter(const Motor4& u);
  /// Single-channel filtering of a sample (channel 0..3), unclamped (for response tests).
  double filter_channel(int channel, double x);

  /// Frequency response H(e^{j 2 pi f / f_s}) [-], f in Hz.
  [[nodiscard]] static std::complex<double> response(double f_hz, double fs_hz = kRateHz);
  /// Group delay at f [samples], by numerical differentiation of the unwrapped phase.
  [[nodiscard]] static double group_delay_samples(double f_hz, double fs_hz = kRateHz);
  /// DC gain (exactly the product of the sections' DC gains).
  [[nodiscard]] static double dc_gain();

 private:
  // state[channel][section] = {z1, z2}
  std::array<std::array<std::array<double, 2>, kSections>, kWheels> z_{};
};

}  // namespace marc::plant
