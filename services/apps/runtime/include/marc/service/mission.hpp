// The mission's outcome as seen from outside the loop: the navigator's goal_reached against the
// plant's ground truth. Used by `marc outcome` and by the supervisor (`marc launch`).
#pragma once

#include <chrono>
#include <functional>
#include <optional>
#include <string>
#include <utility>

#include "marc/plant/tracking.hpp"
#include "marc/service/runtime.hpp"

namespace marc::service {

// The goal's tolerance when none was sent on the goal topic (marc goal's default), and how much
// further than it the rover may truly be when the navigator, steering on its estimate, says it
// is there: the estimate's error (0.39 m seen over DDS in case 1; a few metres only when every
// position sensor is lost, and then a claimed arrival is no arrival).
inline constexpr double kDefaultGoalTolerance = 0.25;  // m
inline constexpr double kReachedTruthMargin = 2.0;     // m

struct Outcome {
  // Reached: a reference (the navigator's) said so outside a learning session, and the plant's
  // ground truth at that step is within the goal's tolerance + kReachedTruthMargin.
  bool reached = false;
  int refused_claims = 0;     // "reached" claims the ground truth contradicted
  double time_to_goal = 0.0;  // s of sim time when the navigator declared it reached
  double final_error = -1.0;  // m: ground truth to the goal (-1: unknown)
  std::uint64_t steps = 0;    // last plant step seen
  bool have_goal = false, have_truth = false;
  // What the agents did (seen on the bus): the first alarm of the monitor, the planner's actions.
  double first_alarm_time = -1.0;  // s (end of the window), -1: no alarm
  std::string alarm_networks;      // "enc1", "unc", ...
  std::string actions;             // "exclude enc1, learn, shutdown"
  bool shutdown = false;
  std::string shutdown_reason;  // the planner's reason on its first shutdown command
  // The tracking task (wait_for_track): `reached` means the task ran to its duration within the
  // criterion (plant::TrackingScore::passed) without a shutdown; time_to_goal is the sim time of
  // the truth that ended it, final_error the COM error then. Errors of the centre of mass (ground
  // truth) against the trajectory's COM reference at each truth's time, as in-process.
  bool tracking = false;
  double rms_error = -1.0;      // m, over t >= the criterion's settle time (-1: not tracking)
  double max_error = -1.0;      // m, over t >= settle time
  double max_error_all = -1.0;  // m, over the whole run
  long track_samples = 0;       // truth samples scored (one per step seen)
  // Set by the supervisor: the processes it gave up on (no restarts left, or failed and not
  // restarted), "control.3, monitor"; a reached goal is then degraded (marc launch exits 3).
  std::string given_up;
};

// Waits until the goal is reached, `timeout` passes or `stop()` returns true. The goal comes
// from the goal topic (the navigator latches it) unless given.
Outcome wait_for_goal(bus::Participant& p, ClockMode clock, std::optional<std::pair<double, double>> goal,
                      std::chrono::milliseconds timeout, const std::function<bool()>& stop);

// The tracking task: scores the ground truth against `track` until its duration has passed in
// sim time, `timeout` passes or `stop()` returns true; the agents' part as wait_for_goal.
Outcome wait_for_track(bus::Participant& p, ClockMode clock, const plant::TrackTask& track,
                       const plant::TrackingCriterion& criterion, std::chrono::milliseconds timeout,
                       const std::function<bool()>& stop);

// "reached      21.35 s        0.389 m          2135" (header: outcome_header()).
// `tracking`: the columns of a tracking task's row (RMS and max error instead of time and error).
std::string outcome_header(bool tracking = false);
std::string outcome_row(const Outcome& o);
// With the agents' part: detected at, by, planner action, shutdown.
std::string scenario_header(bool tracking = false);
std::string scenario_row(const Outcome& o);

}  // namespace marc::service
