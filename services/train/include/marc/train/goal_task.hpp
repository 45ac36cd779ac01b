// A goal task through the kinematic loop (thesis §6.4.1 / case 1 of §6.4.2.1): the navigator
// drives the references toward (goal_x, goal_y), the dynamic level is either the learned
// controller (the 4 agents' mean policies, no exploration, no learning) or the Fbl baseline.
// Measures what SPEC §6 tabulates: time to goal, final position error, tracking MSE.
#pragma once

#include <functional>
#include <vector>

#include "marc/brains/control_agent.hpp"
#include "marc/brains/controller.hpp"
#include "marc/plant/simulation.hpp"

namespace marc::train {

struct GoalTaskOptions {
  plant::SimulationConfig sim{};  ///< goal_x / goal_y (default case 1: 35 m, 35 m) and seed
  std::vector<plant::FaultSpec> faults;
  int steps = 6000;            ///< run length (60 s), the run continues after the goal flag
  bool action_filter = true;   ///< §6.4.2.1 low-pass on the actions
  double arrive_radius = 1.0;  ///< [m] for t_within
  /// The task ends at the goal flag: from then on the agents stop executing it and command
  /// u = 0 (the motors' back-EMF brakes the rover). Thesis §6.4.2.1: "the control agents
  /// executed its task until its goal was reached". false: the controller keeps running with
  /// the navigator's zero references.
  bool stop_at_goal = false;
};

struct GoalTaskResult {
  bool goal_reached = false;    ///< navigator goal flag (estimate within 0.25 m of the end)
  double t_goal = -1.0;         ///< [s] first step with the goal flag (-1: never)
  double t_within = -1.0;       ///< [s] first step with the true position within arrive_radius
  double error_at_goal = -1.0;  ///< [m] true distance to the goal at the goal flag
  double final_error = 0.0;     ///< [m] true distance to the goal at the end of the run
  double final_speed = 0.0;     ///< [m/s] |v_x| at the end of the run (truth)
  double mse_v = 0.0;           ///< (m/s)^2, e_v of the estimate up to the goal flag (eq. 6.44)
  double mse_omega = 0.0;       ///< (rad/s)^2 (eq. 6.45)
};

/// Called after every step with the simulation output (e.g. to feed the monitor).
using StepObserver = std::function<void(const plant::StepOutput&)>;
/// Called after the observer with write access to the simulation: the in-process stand-in for
/// the planner (estimator reconfiguration, g3 / g2; see monitored_task.hpp). Returns true while
/// the task is disabled (g3): the agents command u = 0 on the next step (through the filter).
using TaskSupervisor = std::function<bool(plant::Simulation&, const plant::StepOutput&)>;

/// Learned controller: the team's mean policies (team.step(..., learning = false)).
GoalTaskResult run_goal_task(brains::AgentTeam& team, const GoalTaskOptions& opt, const StepObserver& observer = {},
                             const TaskSupervisor& supervisor = {});
/// Loads `controller` into a fresh team and runs it.
GoalTaskResult run_goal_task(const brains::Controller& controller, const GoalTaskOptions& opt,
                             const StepObserver& observer = {}, const TaskSupervisor& supervisor = {});
/// The model-based baseline Fbl (plant::FblController) on the same task.
GoalTaskResult run_goal_task_fbl(const GoalTaskOptions& opt, const StepObserver& observer = {},
                                 const TaskSupervisor& supervisor = {});

}  // namespace marc::train
