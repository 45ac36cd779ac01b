#include "marc/train/goal_task.hpp"

#include <cmath>

#include "marc/train/plant_environment.hpp"

namespace marc::train {

namespace {

// Runs the task; command(sim) gives the (unfiltered) actions of one step.
template <class Command>
GoalTaskResult run(const GoalTaskOptions& opt, const StepObserver& observer, const TaskSupervisor& supervisor,
                   Command&& command) {
  plant::Simulation sim(opt.sim);
  for (const plant::FaultSpec& f : opt.faults) sim.faults().add(f);
  GoalTaskResult r;
  double sv = 0.0;
  double sw = 0.0;
  int n = 0;
  bool disabled = false;  // g3 from the supervisor
  for (int i = 0; i < opt.steps; ++i) {
    plant::Motor4 u = command(sim);
    if ((opt.stop_at_goal && r.goal_reached) || disabled) u = plant::Motor4{};
    if (opt.action_filter) u = sim.filter_action(u);
    const plant::StepOutput& out = sim.step(u);
    if (observer) observer(out);
    disabled = supervisor ? supervisor(sim, out) : false;
    const double d = std::hypot(out.truth[plant::kX] - opt.sim.goal_x, out.truth[plant::kY] - opt.sim.goal_y);
    if (r.t_within < 0.0 && d < opt.arrive_radius) r.t_within = out.time;
    if (!r.goal_reached) {
      const brains::EnvObservation o = observe_estimate(out);
      sv += o.e_v * o.e_v;
      sw += o.e_omega * o.e_omega;
      ++n;
      if (out.reference.goal_reached) {
        r.goal_reached = true;
        r.t_goal = out.time;
        r.error_at_goal = d;
      }
    }
  }
  const plant::StepOutput& out = sim.output();
  r.final_error = std::hypot(out.truth[plant::kX] - opt.sim.goal_x, out.truth[plant::kY] - opt.sim.goal_y);
  r.final_speed = std::abs(out.truth[plant::kVx]);
  r.mse_v = n > 0 ? sv / n : 0.0;
  r.mse_omega = n > 0 ? sw / n : 0.0;
  return r;
}

}  // namespace

GoalTaskResult run_goal_task(brains::AgentTeam& team, const GoalTaskOptions& opt, const StepObserver& observer,
                             const TaskSupervisor& supervisor) {
  team.reset_episode();
  return run(opt, observer, supervisor, [&team](const plant::Simulation& sim) {
    const brains::EnvObservation o = observe_estimate(sim.output());
    std::array<double, brains::kNumControlAgents> a{};
    team.step(o.v_x, o.omega, o.e_v, o.e_omega, false, a);
    return plant::Motor4{a[0], a[1], a[2], a[3]};
  });
}

GoalTaskResult run_goal_task(const brains::Controller& controller, const GoalTaskOptions& opt,
                             const StepObserver& observer, const TaskSupervisor& supervisor) {
  brains::AgentTeam team(brains::LearnerParams{}, 0);
  brains::load_controller(controller, team);
  return run_goal_task(team, opt, observer, supervisor);
}

GoalTaskResult run_goal_task_fbl(const GoalTaskOptions& opt, const StepObserver& observer,
                                 const TaskSupervisor& supervisor) {
  return run(opt, observer, supervisor, [](const plant::Simulation& sim) { return sim.fbl_action(); });
}

}  // namespace marc::train
