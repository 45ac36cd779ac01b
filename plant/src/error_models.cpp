#include "marc/plant/error_models.hpp"

#include <cmath>

namespace marc::plant {

Matrix8 ins_dynamics(const InsErrorModel& m) {
  Matrix8 f = Matrix8::Zero();
  const double ws2 = m.schuler * m.schuler;
  const double cor = 2.0 * m.earth_rate * std::sin(m.latitude);
  // Horizontal: 0 dp_N, 1 dp_E, 2 dv_N, 3 dv_E, 4 rho_N, 5 rho_E
  f(0, 2) = 1.0;
  f(1, 3) = 1.0;
  f(2, 0) = -ws2;
  f(2, 3) = -cor;
  f(2, 5) = m.g;
  f(3, 1) = -ws2;
  f(3, 2) = cor;
  f(3, 4) = -m.g;
  // Vertical: 6 dp_D, 7 dv_D
  f(6, 7) = 1.0;
  f(7, 6) = 2.0 * ws2;
  return f;
}

Matrix8 expm8(const Matrix8& a) {
  const double norm = a.cwiseAbs().rowwise().sum().maxCoeff();
  int squarings = 0;
  double scale = 1.0;
  while (norm * scale > 0.5) {
    scale *= 0.5;
    ++squarings;
  }
  const Matrix8 as = a * scale;
  Matrix8 term = Matrix8::Identity();
  Matrix8 sum = Matrix8::Identity();
  for (int k = 1; k <= 20; ++k) {
    term = (term * as) / static_cast<double>(k);
    sum += term;
  }
  for (int i = 0; i < squarings; ++i) {
    sum = (sum * sum).eval();
  }
  return sum;
}

Matrix8 ins_transition(const InsErrorModel& m, double dt) { return expm8(ins_dynamics(m) * dt); }

Vector3 gps_transition(const GpsErrorModel& m, double dt) {
  return {std::exp(-dt / m.tau_hor), std::exp(-dt / m.tau_hor), std::exp(-dt / m.tau_ver)};
}

}  // namespace marc::plant
