// The trajectory-tracking task in-process (issue 18 item 2, thesis §6.4.3 / fig. 6.26): the
// rover follows a time-parameterised reference (plant::Trajectory, the figure eight by default,
// the circle available) from the SPEC initial state (origin, heading east, at rest), through the
// full Simulation (sensors, encoder filters, EKF, action filter, faults), with one of three
// controllers on the estimate:
//
//   "Fbl-KP"      plant::KpTrackingController (Kozlowski & Pazderski 2004: Dixon's oscillator +
//                 backstepping), eps1 = plant::kKpEpsilonOnEstimate, fed the trajectory itself.
//   "Fbl-simple"  today's plant::FblController (docs/plant.md §8) fed (v_ref, w_ref) = the K&P
//                 kinematic level's (v_r, w_r) — the Dixon oscillator law, computed on the
//                 estimate from the same trajectory — clamped to the navigator's limits.
//   "Rl-default"  the learned controller's mean policies (brains::AgentTeam, no exploration, no
//                 learning; the controller of `marc train --seed 3` unless given) fed the same
//                 (v_ref, w_ref) as Fbl-simple.
//   "Fbl-simple/nav", "Rl-default/nav"  the same two dynamic levels fed the navigator's own
//                 proportional law (NavigatorConfig gains and limits, plant::Navigator::update)
//                 aimed at the moving COM reference instead of the oscillator: measured beside
//                 the chosen feed because the learned controller fails the oscillator's feed on
//                 the nominal rover (docs/thesis-results.md), not as the default.
// Fbl-simple and Rl-default get their references through the interface the navigator uses in
// the goal task: Simulation::hold_velocity(v_ref, w_ref) sets StepOutput::reference, from which
// Simulation::fbl_action() and observe_estimate() (e_v = v_ref - v_x_hat, e_w = w_ref - w_hat)
// read them. So the three differ only in the dynamic level: backstepping with the reference's
// derivatives (Fbl-KP), feedback linearisation of the velocity errors (Fbl-simple), the policy
// networks (Rl). Why the kinematic oscillator and not the navigator's proportional law aimed at
// the moving point: the proportional law has no feed-forward of v_d, w_d, so it needs a lag of
// v_d / K_X ≈ 0.5-1.1 m to move at all — the failure bound would measure the law, not the
// controllers. docs/thesis-results.md.
//
// Outcome (ground truth): the error of the rover's centre of mass to the COM reference
// (plant::com_reference of the trajectory at the step's time), RMS and max over t >= settle_time,
// the max over the whole run, and the final error. Failure criterion (fixed before the sweeps
// were run, TrackingCriterion): RMS after settling > 1.0 m, or any step after settling > 2.0 m,
// or a non-finite true state (the run stops there).
#pragma once

#include <array>
#include <cstdint>
#include <string_view>
#include <vector>

#include "marc/brains/control_agent.hpp"
#include "marc/brains/controller.hpp"
#include "marc/plant/faults.hpp"
#include "marc/plant/kp_tracking.hpp"
#include "marc/plant/simulation.hpp"
#include "marc/plant/tracking.hpp"
#include "marc/plant/trajectory.hpp"

namespace marc::train {

enum class TrackingController : std::uint8_t { kFblKp, kFblSimple, kRl, kFblSimpleNav, kRlNav };
/// "Fbl-KP", "Fbl-simple", "Rl-default", "Fbl-simple/nav", "Rl-default/nav".
[[nodiscard]] std::string_view to_string(TrackingController c);

/// Failure criterion of the tracking task (plant/tracking.hpp: shared with the mission's judge
/// over DDS). Fixed before any sweep was run.
using plant::TrackingCriterion;

/// K&P configuration for the estimate: the defaults with eps1 = plant::kKpEpsilonOnEstimate.
using plant::kp_config_on_estimate;

struct TrackingTaskOptions {
  plant::SimulationConfig sim{};         ///< initial_state: SPEC (zero); seed drives sensor noise
  plant::TrajectoryConfig trajectory{};  ///< figure eight, A = 5 m, 40 s per loop
  std::vector<plant::FaultSpec> faults;
  int steps = 6000;                                      ///< 60 s: 1.5 loops, 40 s (one full loop) after settling
  bool action_filter = true;                             ///< §6.4.2.1 low-pass on the actions (every controller)
  plant::KpTrackingConfig kp = kp_config_on_estimate();  ///< also the kinematic level of b, c
  TrackingCriterion criterion{};
};

struct TrackingTaskResult {
  bool passed = false;         ///< the criterion held
  bool finite = true;          ///< the true state stayed finite
  double rms_error = 0.0;      ///< [m] COM error, RMS over t >= settle_time (inf: not finite)
  double max_error = 0.0;      ///< [m] COM error, max over t >= settle_time
  double max_error_all = 0.0;  ///< [m] COM error, max over the whole run
  double final_error = 0.0;    ///< [m] COM error at the last step
  int steps = 0;               ///< steps run (< options.steps when the state went non-finite)
  int saturated_steps = 0;     ///< steps with an unfiltered command |u_k| >= 1
  double mse_v = 0.0;          ///< (m/s)^2: v_ref - v_x_hat over the run (the agents' e_v)
  double mse_omega = 0.0;      ///< (rad/s)^2
};

/// Fbl-KP: the K&P cascade on the estimate.
TrackingTaskResult run_tracking_task_kp(const TrackingTaskOptions& opt);
/// Fbl-simple: FblController fed the K&P kinematic level's (v_r, w_r).
TrackingTaskResult run_tracking_task_fbl(const TrackingTaskOptions& opt);
/// Rl: the team's mean policies fed the same (v_r, w_r) (team.step(..., learning = false)).
TrackingTaskResult run_tracking_task(brains::AgentTeam& team, const TrackingTaskOptions& opt);
/// Which kinematic law feeds Fbl-simple / Rl.
enum class TrackingFeed : std::uint8_t {
  kKpKinematic,   ///< the K&P kinematic level's (v_r, w_r) (default)
  kNavigatorLaw,  ///< the navigator's proportional law aimed at the COM reference
};
TrackingTaskResult run_tracking_task_fbl(const TrackingTaskOptions& opt, TrackingFeed feed);
TrackingTaskResult run_tracking_task(brains::AgentTeam& team, const TrackingTaskOptions& opt, TrackingFeed feed);
/// The navigator's law toward a moving reference point (plant/tracking.hpp).
using plant::navigator_law;
/// Loads `controller` into a fresh team and runs it.
TrackingTaskResult run_tracking_task(const brains::Controller& controller, const TrackingTaskOptions& opt);
/// Dispatch by kind; `controller` is used for kRl only.
TrackingTaskResult run_tracking_task(TrackingController kind, const TrackingTaskOptions& opt,
                                     const brains::Controller& controller);

}  // namespace marc::train
