// marc_navigator: the kinematic loop (reference generator + proportional controller, SPEC §5)
// as a DDS participant. Goal + state estimate -> reference (v_ref, omega_ref, X/Y/theta_ref).
// Without a goal the reference holds the rover at rest. A goal with a new id restarts the task
// from the current estimate, and the navigator latches it on the goal topic (TRANSIENT_LOCAL:
// `marc goal` may exit, late joiners still see what is pursued). A re-sent estimate of the step
// just done re-sends its reference.
#include <optional>
#include <string>

#include "marc/plant/navigator.hpp"
#include "marc/service/runtime.hpp"

using namespace marc;

namespace {

class NavigatorService {
 public:
  NavigatorService(service::Context& ctx, std::optional<mission::Goal> initial)
      : ctx_(ctx),
        nav_(cfg_),
        out_w_(service::make_writer(ctx.participant, topics::kReference, ctx.opt.clock)),
        goal_w_(ctx.participant, std::string(topics::kGoal.name)),
        est_r_(ctx.participant, std::string(topics::kEstimate.name),
               service::topic_qos(ctx.participant.qos(), topics::kEstimate.name, ctx.opt.clock),
               {&ctx.waker, {}}),
        goal_r_(ctx.participant, std::string(topics::kGoal.name), {&ctx.waker, {}}) {
    nav_.start(0, 0, 0, 0);
    (void)nav_.hold(0.0, 0.0);
    if (initial) start(*initial, 0.0, 0.0);
  }

  int run() {
    ctx_.status.set_mode(agents::AgentMode::MODE_IDLE, "no goal");
    while (!ctx_.stopping()) {
      mission::Goal g;
      while (goal_r_.take(g)) {
        if (g.id() != goal_id_) start(g, x_, y_);
      }
      estimation::StateEstimate e;
      while (est_r_.take(e)) on_estimate(e);
      ctx_.status.set_rejected(service::rejected_of(est_r_, goal_r_));
      ctx_.status.tick();
      ctx_.waker.wait_for(std::chrono::milliseconds(500));
    }
    return 0;
  }

 private:
  void start(const mission::Goal& g, double x0, double y0) {
    cfg_.goal_tolerance = g.tolerance();
    nav_ = plant::Navigator(cfg_);
    nav_.start(x0, y0, g.x(), g.y());
    goal_id_ = g.id();
    reached_logged_ = false;
    goal_w_.write(g);  // latched: late joiners (`marc outcome`, a recorder) see the goal pursued
    ctx_.log.info("step {}: goal {} ({:.2f}, {:.2f}) m, tolerance {:.2f} m, from ({:.2f}, {:.2f})",
                  done_ ? *done_ : 0, g.id(), g.x(), g.y(), g.tolerance(), x0, y0);
    ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "goal " + std::to_string(g.id()));
  }

  void on_estimate(const estimation::StateEstimate& e) {
    const auto n = e.stamp().step();
    if (done_ && n <= *done_) {
      if (n == *done_) out_w_.write(last_);
      return;
    }
    x_ = e.x();
    y_ = e.y();
    // Step 0 is the initial state: the reference as the task starts (as in-process).
    const plant::NavigatorOutput& o = n == 0 ? nav_.output() : nav_.update(e.x(), e.y(), e.theta());
    last_.stamp(e.stamp());
    last_.v_ref(o.v_ref);
    last_.omega_ref(o.omega_ref);
    last_.x_ref(o.x_ref);
    last_.y_ref(o.y_ref);
    last_.theta_ref(o.theta_ref);
    last_.goal_id(goal_id_);
    last_.goal_reached(o.goal_reached);
    out_w_.write(last_);
    done_ = n;
    ctx_.status.set_step(n);
    if (o.goal_reached && !reached_logged_) {
      reached_logged_ = true;
      ctx_.log.info("step {}: goal {} reached at t = {:.2f} s, distance {:.3f} m", n, goal_id_,
                    e.stamp().sim_time(), o.distance_to_goal);
      ctx_.status.set_mode(agents::AgentMode::MODE_IDLE, "goal " + std::to_string(goal_id_) + " reached");
    }
  }

  service::Context& ctx_;
  plant::NavigatorConfig cfg_{};
  plant::Navigator nav_;
  bus::Writer<estimation::Reference> out_w_;
  bus::Writer<mission::Goal> goal_w_;
  bus::Reader<estimation::StateEstimate> est_r_;
  bus::Reader<mission::Goal> goal_r_;
  estimation::Reference last_;
  std::optional<std::uint64_t> done_;
  std::uint32_t goal_id_ = 0;
  double x_ = 0.0, y_ = 0.0;
  bool reached_logged_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  service::Options opt{"navigator", common::Role::ROLE_NAVIGATOR};
  std::vector<double> goal;
  double tolerance = 0.25;
  return service::run(
      argc, argv, "marc_navigator: reference generator + kinematic controller on DDS", opt,
      [&](CLI::App& app) {
        app.add_option("--goal", goal, "start with this goal X Y [m] (as goal id 1), before any on the topic")
            ->expected(2);
        app.add_option("--tolerance", tolerance, "goal tolerance [m] of --goal")
            ->check(CLI::Range(0.01, 100.0))->capture_default_str();
      },
      [&](service::Context& ctx) {
        std::optional<mission::Goal> g;
        if (!goal.empty()) {
          mission::Goal v;
          v.id(1);
          v.x(goal[0]);
          v.y(goal[1]);
          v.tolerance(tolerance);
          if (!types::validate(v)) throw bus::ConfigError("--goal: X and Y must be within +-1e5 m");
          g = v;
        }
        NavigatorService nav(ctx, g);
        return nav.run();
      });
}
