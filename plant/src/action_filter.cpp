#include "marc/plant/action_filter.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace marc::plant {

// scipy.signal.ellip(5, 0.1, 60.5, 30, btype='low', output='sos', fs=100), SciPy 1.10.1.
const std::array<std::array<double, 6>, ActionFilter::kSections> ActionFilter::kSos{{
    {0.12112078145224793, 0.2206867990784771, 0.12112078145224793, 1.0, -0.10614854660327525, 0.0},
    {1.0, 1.0, 0.0, 1.0, 0.18542421166537115, 0.3256080614061864},
    {1.0, 1.5927931247043572, 1.0, 1.0, 0.6774682179746342, 0.7853757886414464},
}};

double ActionFilter::dc_gain() {
  double g = 1.0;
  for (const auto& s : kSos) {
    g *= (s[0] + s[1] + s[2]) / (s[3] + s[4] + s[5]);
  }
  return g;
}

void ActionFilter::reset(double u0) {
  // Steady state of DF-II-T for constant input x with section output y = G x:
  //   z1 = b1 x - a1 y + z2, z2 = b2 x - a2 y.
  for (auto& ch : z_) {
    double x = u0;
    for (int k = 0; k < kSections; ++k) {
      const auto& s = kSos[static_cast<std::size_t>(k)];
      const double y = x * (s[0] + s[1] + s[2]) / (1.0 + s[4] + s[5]);
      const double z2 = s[2] * x - s[5] * y;
      const double z1 = s[1] * x - s[4] * y + z2;
      ch[static_cast<std::size_t>(k)] = {z1, z2};
      x = y;
    }
  }
}

double ActionFilter::filter_channel(int channel, double x) {
  auto& ch = z_[static_cast<std::size_t>(channel)];
  for (int k = 0; k < kSections; ++k) {
    const auto& s = kSos[static_cast<std::size_t>(k)];
    auto& z = ch[static_cast<std::size_t>(k)];
    const double y = s[0] * x + z[0];
    z[0] = s[1] * x - s[4] * y + z[1];
    z[1] = s[2] * x - s[5] * y;
    x = y;
  }
  return x;
}

Motor4 ActionFilter::filter(const Motor4& u) {
  Motor4 out{};
  for (int c = 0; c < kWheels; ++c) {
    out[static_cast<std::size_t>(c)] =
        std::clamp(filter_channel(c, u[static_cast<std::size_t>(c)]), -1.0, 1.0);
  }
  return out;
}

std::complex<double> ActionFilter::response(double f_hz, double fs_hz) {
  const double w = 2.0 * std::numbers::pi * f_hz / fs_hz;
  const std::complex<double> z1 = std::polar(1.0, -w);
  const std::complex<double> z2 = z1 * z1;
  std::complex<double> h{1.0, 0.0};
  for (const auto& s : kSos) {
    h *= (s[0] + s[1] * z1 + s[2] * z2) / (s[3] + s[4] * z1 + s[5] * z2);
  }
  return h;
}

double ActionFilter::group_delay_samples(double f_hz, double fs_hz) {
  // tau = -d phase / d omega, omega in rad/sample; central difference on the phase of the
  // ratio H(f+df)/H(f-df) (no unwrapping problems for small df).
  const double df = 1e-4;
  const std::complex<double> ratio = response(f_hz + df, fs_hz) / response(f_hz - df, fs_hz);
  const double dw = 2.0 * std::numbers::pi * (2.0 * df) / fs_hz;
  return -std::arg(ratio) / dw;
}

}  // namespace marc::plant
