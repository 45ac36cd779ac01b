#include "marc/plant/tracking.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "marc/plant/params.hpp"

namespace marc::plant {

namespace {

constexpr const char* kForm = "figure-eight|circle[,size=M][,period=S][,duration=S]";

[[noreturn]] void bad(const std::string& text, const std::string& why) {
  throw std::invalid_argument("track '" + text + "': " + why + "; use " + kForm +
                              " (e.g. figure-eight,duration=60)");
}

double number(const std::string& text, const std::string& key, const std::string& v, double lo,
              double hi) {
  double x = 0.0;
  const char* end = v.data() + v.size();
  const auto r = std::from_chars(v.data(), end, x);
  if (v.empty() || r.ec != std::errc() || r.ptr != end || !std::isfinite(x))
    bad(text, key + " '" + v + "' is not a number");
  if (x < lo || x > hi) {
    char b[96];
    std::snprintf(b, sizeof b, " is outside %g..%g", lo, hi);
    bad(text, key + " " + v + b);
  }
  return x;
}

}  // namespace

TrackTask parse_track(const std::string& text) {
  std::stringstream in(text);
  std::string part;
  if (!std::getline(in, part, ',')) bad(text, "empty");
  TrackTask t;
  if (part == "figure-eight") {
    t.trajectory.shape = TrajectoryShape::kFigureEight;
  } else if (part == "circle") {
    t.trajectory.shape = TrajectoryShape::kCircle;
  } else {
    bad(text, "unknown shape '" + part + "'");
  }
  while (std::getline(in, part, ',')) {
    const auto eq = part.find('=');
    if (eq == std::string::npos) bad(text, "'" + part + "' is not KEY=VALUE");
    const std::string key = part.substr(0, eq), v = part.substr(eq + 1);
    if (key == "size") {
      t.trajectory.size = number(text, key, v, 0.5, 1000.0);
    } else if (key == "period") {
      t.trajectory.period = number(text, key, v, 1.0, 10000.0);
    } else if (key == "duration") {
      t.duration = number(text, key, v, 1.0, 100000.0);
    } else {
      bad(text, "unknown key '" + key + "'");
    }
  }
  if (t.trajectory.shape == TrajectoryShape::kCircle) t.trajectory.center_y = t.trajectory.size;
  (void)Trajectory(t.trajectory);  // the ranges above keep it valid; a last check all the same
  return t;
}

std::string to_string(const TrackTask& t) {
  char b[160];
  std::snprintf(b, sizeof b, "%s,size=%g,period=%g,duration=%g",
                t.trajectory.shape == TrajectoryShape::kCircle ? "circle" : "figure-eight",
                t.trajectory.size, t.trajectory.period, t.duration);
  return b;
}

std::array<double, 2> navigator_law(const NavigatorConfig& nav, double x, double y, double th,
                                    double x_ref, double y_ref) noexcept {
  const double ex = x_ref - x;
  const double ey = y_ref - y;
  const double v = nav.k_x * ex * std::cos(th) + nav.k_y * ey * std::sin(th);
  const double w = std::hypot(ex, ey) > nav.heading_deadband
                       ? nav.k_theta * wrap_angle(std::atan2(ey, ex) - th)
                       : 0.0;
  return {std::clamp(v, -nav.v_max, nav.v_max), std::clamp(w, -nav.omega_max, nav.omega_max)};
}

void TrackingScore::add(double t, double error) noexcept {
  ++n_;
  if (!std::isfinite(error)) {
    finite_ = false;
    return;
  }
  max_all_ = std::max(max_all_, error);
  final_ = error;
  if (t >= c_.settle_time - 1e-9) {
    sum2_ += error * error;
    ++n_late_;
    max_ = std::max(max_, error);
  }
}

double TrackingScore::rms() const {
  if (!finite_) return std::numeric_limits<double>::infinity();
  return n_late_ > 0 ? std::sqrt(sum2_ / static_cast<double>(n_late_)) : 0.0;
}
double TrackingScore::max() const {
  return finite_ ? max_ : std::numeric_limits<double>::infinity();
}
double TrackingScore::max_all() const {
  return finite_ ? max_all_ : std::numeric_limits<double>::infinity();
}
double TrackingScore::final() const {
  return finite_ ? final_ : std::numeric_limits<double>::infinity();
}
bool TrackingScore::passed() const {
  return finite_ && n_late_ > 0 && rms() <= c_.max_rms && max() <= c_.max_error;
}

}  // namespace marc::plant
