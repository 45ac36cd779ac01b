#include "marc/train/tracking_task.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "marc/train/plant_environment.hpp"

namespace marc::train {

std::string_view to_string(TrackingController c) {
  switch (c) {
    case TrackingController::kFblKp:
      return "Fbl-KP";
    case TrackingController::kFblSimple:
      return "Fbl-simple";
    case TrackingController::kRl:
      return "Rl-default";
    case TrackingController::kFblSimpleNav:
      return "Fbl-simple/nav";
    case TrackingController::kRlNav:
      return "Rl-default/nav";
  }
  return "?";
}

namespace {

bool finite_state(const plant::RoverVector& s) { return s.allFinite(); }

// The K&P kinematic level's (v_r, w_r) as the navigator's references (clamped to its limits,
// as the navigator clamps its own law's output).
void hold_kinematic_reference(plant::Simulation& sim, const plant::KpTrackingOutput& k) {
  const plant::NavigatorConfig& nav = sim.config().navigator;
  (void)sim.hold_velocity(std::clamp(k.v_ref, -nav.v_max, nav.v_max),
                          std::clamp(k.omega_ref, -nav.omega_max, nav.omega_max));
}

// Runs the task; command(sim, kp, ref) gives the (unfiltered) actions of one step, with the
// K&P controller already stepped on the current estimate (its kinematic level is the reference
// of Fbl-simple and Rl).
template <class Command>
TrackingTaskResult run(const TrackingTaskOptions& opt, TrackingFeed feed, Command&& command) {
  const plant::Trajectory tr(opt.trajectory);
  plant::Simulation sim(opt.sim);
  for (const plant::FaultSpec& f : opt.faults) sim.faults().add(f);
  plant::KpTrackingController kp(opt.sim.rover, opt.sim.motor, opt.kp);
  const double x_icr = opt.sim.rover.x_icr;
  plant::TrackingScore score(opt.criterion);
  TrackingTaskResult r;
  double sv = 0.0, sw = 0.0;
  for (int i = 0; i < opt.steps; ++i) {
    const plant::StepOutput& now = sim.output();
    const plant::TrajectoryPoint ref = tr.at(now.time);
    const plant::KpTrackingOutput& k = kp.step(now.time, now.estimate, ref);
    if (feed == TrackingFeed::kNavigatorLaw) {
      const plant::TrajectoryPoint c = plant::com_reference(ref, x_icr);
      const std::array<double, 2> vw = navigator_law(opt.sim.navigator, now.estimate[plant::kX],
                                                     now.estimate[plant::kY], now.estimate[plant::kTheta], c.x, c.y);
      (void)sim.hold_velocity(vw[0], vw[1]);
    } else {
      hold_kinematic_reference(sim, k);
    }
    plant::Motor4 u = command(sim, k);
    bool sat = false;
    for (double uk : u) sat = sat || std::abs(uk) >= 1.0;
    if (sat) ++r.saturated_steps;
    {
      const brains::EnvObservation o = observe_estimate(sim.output());
      sv += o.e_v * o.e_v;
      sw += o.e_omega * o.e_omega;
    }
    if (opt.action_filter) u = sim.filter_action(u);
    const plant::StepOutput& out = sim.step(u);
    ++r.steps;
    if (!finite_state(out.truth)) {
      score.add(out.time, std::numeric_limits<double>::infinity());
      break;
    }
    const plant::TrajectoryPoint c = plant::com_reference(tr.at(out.time), x_icr);
    score.add(out.time, std::hypot(out.truth[plant::kX] - c.x, out.truth[plant::kY] - c.y));
  }
  r.finite = score.finite();
  r.rms_error = score.rms();
  r.max_error = score.max();
  r.max_error_all = score.max_all();
  r.final_error = score.final();
  r.mse_v = r.steps > 0 ? sv / r.steps : 0.0;
  r.mse_omega = r.steps > 0 ? sw / r.steps : 0.0;
  r.passed = score.passed();
  return r;
}

}  // namespace

TrackingTaskResult run_tracking_task_kp(const TrackingTaskOptions& opt) {
  // The references are set (for logging, e_v / e_w) but K&P uses the trajectory itself.
  return run(opt, TrackingFeed::kKpKinematic, [](plant::Simulation&, const plant::KpTrackingOutput& k) { return k.u; });
}

TrackingTaskResult run_tracking_task_fbl(const TrackingTaskOptions& opt, TrackingFeed feed) {
  return run(opt, feed, [](plant::Simulation& sim, const plant::KpTrackingOutput&) { return sim.fbl_action(); });
}

TrackingTaskResult run_tracking_task_fbl(const TrackingTaskOptions& opt) {
  return run_tracking_task_fbl(opt, TrackingFeed::kKpKinematic);
}

TrackingTaskResult run_tracking_task(brains::AgentTeam& team, const TrackingTaskOptions& opt, TrackingFeed feed) {
  team.reset_episode();
  return run(opt, feed, [&team](plant::Simulation& sim, const plant::KpTrackingOutput&) {
    const brains::EnvObservation o = observe_estimate(sim.output());
    std::array<double, brains::kNumControlAgents> a{};
    team.step(o.v_x, o.omega, o.e_v, o.e_omega, false, a);
    return plant::Motor4{a[0], a[1], a[2], a[3]};
  });
}

TrackingTaskResult run_tracking_task(brains::AgentTeam& team, const TrackingTaskOptions& opt) {
  return run_tracking_task(team, opt, TrackingFeed::kKpKinematic);
}

TrackingTaskResult run_tracking_task(const brains::Controller& controller, const TrackingTaskOptions& opt) {
  brains::AgentTeam team(brains::LearnerParams{}, 0);
  brains::load_controller(controller, team);
  return run_tracking_task(team, opt);
}

TrackingTaskResult run_tracking_task(TrackingController kind, const TrackingTaskOptions& opt,
                                     const brains::Controller& controller) {
  const auto rl = [&](TrackingFeed feed) {
    brains::AgentTeam team(brains::LearnerParams{}, 0);
    brains::load_controller(controller, team);
    return run_tracking_task(team, opt, feed);
  };
  switch (kind) {
    case TrackingController::kFblKp:
      return run_tracking_task_kp(opt);
    case TrackingController::kFblSimple:
      return run_tracking_task_fbl(opt, TrackingFeed::kKpKinematic);
    case TrackingController::kRl:
      return rl(TrackingFeed::kKpKinematic);
    case TrackingController::kFblSimpleNav:
      return run_tracking_task_fbl(opt, TrackingFeed::kNavigatorLaw);
    case TrackingController::kRlNav:
      return rl(TrackingFeed::kNavigatorLaw);
  }
  return {};
}

}  // namespace marc::train
