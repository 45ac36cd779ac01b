#pragma once
// The trajectory-tracking task's shared parts (issue 18), used in-process (services/train's
// tracking task and delay sweeps) and over DDS (the navigator's --track, the mission's judge):
//
// - TrackTask: which trajectory (plant::Trajectory) and for how long; parse_track() reads the
//   text form of `marc_navigator --track`, `marc scenario track --track` and SYSTEM.yaml's
//   `mission: {track: ...}`:
//       figure-eight | circle [,size=M] [,period=S] [,duration=S]
//   defaults: size 5 m, period 40 s, duration 60 s. The figure eight is centred at the origin
//   (it starts there heading north-east); the circle at (0, size), so that it starts at the
//   origin heading east, as the rover does.
// - navigator_law(): the navigator's proportional law (plant::Navigator::update without the
//   goal logic) aimed at a moving reference point: the kinematic level the navigator feeds both
//   the learned controller and the Fbl baseline on the tracking task.
// - TrackingCriterion / TrackingScore: the failure criterion fixed before the sweeps were run
//   (docs/thesis-results.md) and the ground-truth error accumulated against it: the centre of
//   mass against plant::com_reference of the trajectory at each step's time.
#include <array>
#include <cstdint>
#include <string>

#include "marc/plant/navigator.hpp"
#include "marc/plant/trajectory.hpp"

namespace marc::plant {

struct TrackTask {
  TrajectoryConfig trajectory{};
  double duration = 60.0;  ///< [s] the task ends (its "goal reached") at this sim time
};

/// Throws std::invalid_argument naming the part and the accepted form. Never returns a task
/// whose Trajectory would throw.
[[nodiscard]] TrackTask parse_track(const std::string& text);
/// The text parse_track() reads back to the same task
/// ("figure-eight,size=5,period=40,duration=60").
[[nodiscard]] std::string to_string(const TrackTask& t);

/// The navigator's law toward a reference point (x_ref, y_ref) from the pose (x, y, th):
/// v = K_X ex cos th + K_Y ey sin th, w = K_th wrap(atan2(ey, ex) - th) (0 within
/// heading_deadband), clamped to v_max, omega_max. Returns {v_ref, omega_ref}.
[[nodiscard]] std::array<double, 2> navigator_law(const NavigatorConfig& nav, double x, double y,
                                                  double th, double x_ref, double y_ref) noexcept;

/// Failure criterion of the tracking task (fixed before any sweep was run; set against K&P's
/// nominal figures on the estimate, RMS 0.43-0.45 m, max 0.53 m for t >= 20 s: a factor 2).
struct TrackingCriterion {
  double settle_time = 20.0;  ///< [s] RMS / max count from here
  double max_rms = 1.0;       ///< [m] RMS COM error for t >= settle_time above this: fail
  double max_error = 2.0;     ///< [m] any step with t >= settle_time above this: fail
};

/// The ground-truth tracking error of one run, one sample per step (or per received truth).
class TrackingScore {
 public:
  explicit TrackingScore(const TrackingCriterion& c = {}) : c_(c) {}
  /// The COM error [m] at sim time t [s]. A non-finite error marks the run non-finite.
  void add(double t, double error) noexcept;
  [[nodiscard]] bool finite() const { return finite_; }
  [[nodiscard]] long samples() const { return n_; }
  [[nodiscard]] long settled_samples() const { return n_late_; }
  [[nodiscard]] double rms() const;      ///< [m] over t >= settle_time (inf: not finite)
  [[nodiscard]] double max() const;      ///< [m] over t >= settle_time
  [[nodiscard]] double max_all() const;  ///< [m] over the whole run
  [[nodiscard]] double final() const;    ///< [m] the last sample
  /// Finite, at least one settled sample, RMS and max within the criterion.
  [[nodiscard]] bool passed() const;
  [[nodiscard]] const TrackingCriterion& criterion() const { return c_; }

 private:
  TrackingCriterion c_;
  bool finite_ = true;
  long n_ = 0, n_late_ = 0;
  double sum2_ = 0.0, max_ = 0.0, max_all_ = 0.0, final_ = 0.0;
};

}  // namespace marc::plant
