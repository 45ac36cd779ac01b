// marc-control --wheel k: one control agent (thesis §4.4, SPEC §5): runs its own 5-4-1 policy
// network of the active controller for wheel k, each step: estimate n + reference n -> wheel
// command n (through its channel of the action filter; 0 once the goal is reached). Follows the
// agent commands (g2 task enable, g3 task disable, resume, shutdown, operator reset), acks them
// in its status, and reports its mode and learning status (g1).
//
// Learning (CMD_LEARN): the agent joins the navigator's learning session announced in the
// reference (brains::OnlineLearner: explores and updates its own wheel's weights with the shared
// reward in learning episodes, runs the averaged weights in tests), and at the session's end
// publishes its part of the learned controller (marc/control/learned, part = wheel) with the
// test MSEs it saw, g1 = learned; or g1 = failed when the session failed.
#include "marc/apps/control.hpp"

#include <algorithm>
#include <optional>
#include <string>

#include "agents_common.hpp"
#include "marc/brains/control_agent.hpp"
#include "marc/brains/online_learning.hpp"
#include "marc/plant/action_filter.hpp"
#include "marc/service/controller_inputs.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/step_guard.hpp"

namespace marc::apps {

constexpr std::chrono::milliseconds kIdle{200};  // the longest wait for a sample between passes (a stall is longer)

using agents::AgentMode;

class Control::Impl {
 public:
  Impl(service::Context& ctx, int wheel, int strength)
      : ctx_(ctx),
        wheel_(wheel),
        agent_(wheel - 1, brains::LearnerParams{}, ctx.opt.seed * 16 + static_cast<std::uint64_t>(wheel)),
        learner_(wheel - 1, brains::trained_learner_params(),
                 ctx.opt.seed * 16 + static_cast<std::uint64_t>(wheel) + 0x1000),
        agent_id_(ctx.opt.agent_id.substr(0, 32)),
        cmd_w_(ctx.participant, std::string(topics::kWheelCommand.name), command_qos(ctx, strength)),
        learned_w_(ctx.participant, std::string(topics::kLearnedController.name)),
        in_(ctx.participant, ctx.opt.clock, ctx.drive.hooks(), kIdle),
        active_r_(ctx.participant, std::string(topics::kActiveController.name), service::command_hooks(ctx)),
        memory_r_(ctx.participant, std::string(topics::kControllerMemory.name), service::command_hooks(ctx)),
        command_r_(ctx.participant, std::string(topics::kAgentCommand.name), service::command_hooks(ctx)) {}

  ~Impl() { ctx_.drive.stop(); }  // before the members a listener's pass uses go

  int run() {
    {
      service::Drive::Pass p(ctx_.drive);
      set_mode(AgentMode::MODE_IDLE, "waiting for the planner (task enable + active controller)");
    }
    service::serve(
        ctx_, [this] { pass(); }, kIdle);
    return 0;
  }

  // One pass (on this thread or a listener's: service::Drive): what came, then the step due.
  void pass() {
    control::Controller c;
    while (memory_r_.take(c)) memory_[c.id()] = c;
    control::ActiveController a;
    while (active_r_.take(a)) {
      const auto last = active_ ? std::optional<std::uint64_t>(active_->version()) : std::nullopt;
      if (agents_common::plausible_successor(last, a.version(), agents_common::kMaxVersionJump)) {
        active_ = a;
      } else if (a.version() > active_->version() && service::worth_logging(++implausible_)) {
        ctx_.log.warn("step {}: active controller version {} refused: more than {} ahead of {} ({} so far)", now_step(),
                      a.version(), agents_common::kMaxVersionJump, active_->version(), implausible_);
      }
    }
    load_active();
    agents::AgentCommand cmd;
    while (command_r_.take(cmd)) {
      if (agents_common::addressed_to(cmd, ctx_.opt.agent_id, common::Role::ROLE_CONTROL) && inbox_.accept(cmd)) {
        apply(cmd);
      }
    }
    step();
    agents_common::report_acks(ctx_.status, inbox_, acks_reported_);
    ctx_.status.set_rejected(in_.rejected() + service::rejected_of(active_r_, memory_r_, command_r_) +
                             inbox_.refused() + implausible_);
    ctx_.status.tick();
  }

  std::uint64_t now_step() const { return in_.last_done().value_or(0); }
  void set_mode(AgentMode m, const std::string& why) {
    if (m != mode_)
      ctx_.log.info("step {}: mode {} -> {}: {}", now_step(), service::short_name(mode_), service::short_name(m), why);
    mode_ = m;
    ctx_.status.set_mode(m, why);
  }

  void load_active() {
    if (!active_ || active_->controller_id() == loaded_id_) return;
    const auto id = active_->controller_id();
    if (id == 0) {
      loaded_id_ = 0;
      have_controller_ = false;
      ctx_.status.set_active_controller(0);
      ctx_.log.info("step {}: active controller cleared: zero torque", now_step());
      return;
    }
    const auto it = memory_.find(id);
    if (it == memory_.end()) return;  // arrives with the memory topic
    try {
      brains::load_controller(agents_common::from_idl(it->second), agent_);
    } catch (const std::exception& ex) {
      ctx_.log.error("step {}: controller {} refused: {}", now_step(), id, ex.what());
      loaded_id_ = id;  // do not retry every loop
      return;
    }
    agent_.reset_episode();
    loaded_id_ = id;
    have_controller_ = true;
    ctx_.status.set_active_controller(id);
    ctx_.log.info("step {}: runs controller {} ({}), version {}", now_step(), id, std::string(it->second.name()),
                  active_->version());
  }

  void apply(const agents::AgentCommand& c) {
    using K = agents::CommandKind;
    const std::string why = "command " + std::to_string(c.seq()) + " from " + std::string(c.issuer()) + ": " +
                            service::short_name(c.kind()) +
                            (std::string(c.reason()).empty() ? "" : " (" + std::string(c.reason()) + ")");
    ctx_.log.info("step {}: {}", now_step(), why);
    switch (c.kind()) {
      case K::CMD_TASK_ENABLE:
      case K::CMD_RESUME:
        if (mode_ == AgentMode::MODE_SHUTDOWN) {
          ctx_.log.warn("step {}: ignored in shutdown; an operator reset comes first", now_step());
          break;
        }
        agent_.reset_episode();
        learn_order_.reset();
        executing_learned_ = false;
        ctx_.status.set_learning(agents::LearningStatus::LEARN_NOT_LEARNING);
        set_mode(AgentMode::MODE_RUNNING, why);
        break;
      case K::CMD_TASK_DISABLE:
        set_mode(AgentMode::MODE_STOPPED, why);
        break;
      case K::CMD_SHUTDOWN:
        set_mode(AgentMode::MODE_SHUTDOWN, why);
        break;
      case K::CMD_OPERATOR_RESET:
        set_mode(AgentMode::MODE_IDLE, why);
        break;
      case K::CMD_LEARN:
        if (mode_ == AgentMode::MODE_SHUTDOWN) {
          ctx_.log.warn("step {}: ignored in shutdown; an operator reset comes first", now_step());
          break;
        }
        // The session itself starts with the first reference that announces it.
        learn_order_ = LearnOrder{c.controller_id()};
        ctx_.status.set_learning(agents::LearningStatus::LEARN_LEARNING);
        set_mode(AgentMode::MODE_LEARNING, why);
        break;
      default:
        break;  // monitor commands are not for us
    }
  }

  // Lockstep: a step is answered only once this agent knows what to do with it: the task was
  // given (not idle) and, when running, the active controller is loaded. Otherwise the plant
  // waits (its start gate, then its lockstep timeout), so a run does not depend on when the
  // planner's samples happen to arrive (seen: controllers loaded at steps 0, 40 or 95 of runs
  // that were meant to be identical).
  bool ready_for_lockstep() const {
    if (ctx_.opt.clock != service::ClockMode::kLockstep) return true;
    if (mode_ == AgentMode::MODE_IDLE || mode_ == AgentMode::MODE_STARTING) return false;
    if (mode_ == AgentMode::MODE_RUNNING) {
      return have_controller_ && (!active_ || active_->controller_id() == loaded_id_);
    }
    // Learning from a stored controller: it must be here before the session's first step
    // (seen: an order at step 0 began from random weights because the memory came later).
    if (mode_ == AgentMode::MODE_LEARNING && learn_order_ && !session_active_ && learn_order_->start_controller != 0) {
      return memory_.count(learn_order_->start_controller) != 0;
    }
    return true;
  }

  void step() {
    const auto due = in_.poll();
    in_.log_resumed(ctx_.log);
    if (due == service::ControllerInputs::Due::kNothing) return;
    if (due == service::ControllerInputs::Due::kNewStep && !ready_for_lockstep()) return;
    const auto n = in_.step();
    if (due == service::ControllerInputs::Due::kResend) {
      write(n);
      return;
    }
    double a = 0.0;
    if (mode_ == AgentMode::MODE_LEARNING || session_active_ || opens_session()) {
      const auto r = learning_action(n);
      if (!r) return;  // waiting for the learning order of the session the reference opened
      u_ = *r;
      write(n);
      in_.done();
      ctx_.status.set_step(n);
      return;
    }
    if (mode_ == AgentMode::MODE_RUNNING && have_controller_) {
      const auto& e = in_.estimate();
      const auto& r = in_.reference();
      const auto s = brains::normalize_state(e.vx(), e.omega(), r.v_ref() - e.vx(), r.omega_ref() - e.omega());
      a = agent_.step(s, 0.0, false);
      if (r.goal_reached()) a = 0.0;  // the agents stop at the goal (thesis §6.4.2.1)
    }
    // The elliptic filter overshoots by up to ~20 %; the motor input range is [-1, 1] (the plant
    // would clamp and count it; the wire type refuses it).
    u_ = std::clamp(filter_.filter_channel(wheel_ - 1, a), -1.0, 1.0);
    write(n);
    in_.done();
    ctx_.status.set_step(n);
  }

  // EXCLUSIVE ownership per wheel (qos/ stream_exclusive): a hot standby writes the same
  // instance with a lower strength and the plant takes the strongest live writer.
  static bus::QosProfile command_qos(service::Context& ctx, int strength) {
    auto q = service::topic_qos(ctx.participant.qos(), topics::kWheelCommand.name, ctx.opt.clock);
    if (strength > 0) q.ownership_strength = strength;
    return q;
  }

  using Clock = std::chrono::steady_clock;
  struct LearnOrder {
    std::uint32_t start_controller;  // 0: from scratch
  };

  // The announced phase as the learner takes it. A reference that no longer announces the
  // session (its navigator restarted without it) ends the session as failed.
  static brains::OnlinePhase online_phase(estimation::LearnPhase p) {
    using P = estimation::LearnPhase;
    switch (p) {
      case P::PHASE_LEARN:
        return brains::OnlinePhase::kLearn;
      case P::PHASE_TEST:
        return brains::OnlinePhase::kTest;
      case P::PHASE_CONVERGED:
        return brains::OnlinePhase::kConverged;
      default:
        return brains::OnlinePhase::kFailed;
    }
  }

  // The reference of this step announces a session this agent has not begun.
  bool opens_session() const {
    using P = estimation::LearnPhase;
    const auto& r = in_.reference();
    return mode_ != AgentMode::MODE_SHUTDOWN && (r.phase() == P::PHASE_LEARN || r.phase() == P::PHASE_TEST) &&
           r.session() != learner_.session();
  }

  // The action of step n while learning, after the action filter in tests and execution; empty
  // while the reference opens a session this agent has no order for (it waits, bounded).
  std::optional<double> learning_action(std::uint64_t n) {
    const auto& e = in_.estimate();
    const auto& r = in_.reference();
    if (opens_session()) {
      if (!learn_order_) {
        if (!waiting_since_) {
          waiting_since_ = Clock::now();
          return std::nullopt;
        }
        if (Clock::now() - *waiting_since_ < std::chrono::milliseconds(500)) return std::nullopt;
        ctx_.log.warn(
            "step {}: the reference opened learning session {} without a learning order to this agent "
            "within 500 ms: joining it from the running controller",
            n, r.session());
        learn_order_ = LearnOrder{loaded_id_};
        ctx_.status.set_learning(agents::LearningStatus::LEARN_LEARNING);
        set_mode(AgentMode::MODE_LEARNING, "joined learning session " + std::to_string(r.session()));
      }
      waiting_since_.reset();
      begin_session(r.session(), n);
    }
    // Ordered, but the navigator has not opened the session yet: stand still.
    if (!session_active_ && !executing_learned_) return 0.0;
    const brains::OnlinePhase ph = online_phase(r.phase());
    const bool filter_before = learner_.filter_wanted();
    double a = learner_.step(r.episode(), ph, e.vx(), e.omega(), r.v_ref() - e.vx(), r.omega_ref() - e.omega());
    if (learner_.filter_wanted() != filter_before) filter_.reset();
    if (session_active_ && (ph == brains::OnlinePhase::kConverged || ph == brains::OnlinePhase::kFailed)) {
      end_session(n, ph);
    }
    if (r.goal_reached() && ph != brains::OnlinePhase::kTest) a = 0.0;
    // §6.4.2.1: learning explores without the filter; tests and execution go through it.
    return learner_.filter_wanted() ? std::clamp(filter_.filter_channel(wheel_ - 1, a), -1.0, 1.0)
                                    : std::clamp(a, -1.0, 1.0);
  }

  void begin_session(std::uint32_t session, std::uint64_t n) {
    start_.reset();
    const std::uint32_t id = learn_order_->start_controller;
    if (id != 0) {
      const auto it = memory_.find(id);
      if (it != memory_.end()) {
        try {
          start_ = agents_common::from_idl(it->second);
        } catch (const std::exception& ex) {
          ctx_.log.error("step {}: starting controller {} refused: {}", n, id, ex.what());
        }
      }
      if (!start_) ctx_.log.warn("step {}: starting controller {} not in memory: learning from random weights", n, id);
    }
    learner_.begin(session, start_ ? std::optional(brains::agent_weights(*start_, wheel_ - 1)) : std::nullopt, 100);
    session_active_ = true;
    filter_.reset();
    ctx_.log.info("step {}: learning session {} begins from {}", n, session,
                  start_ ? "controller " + start_->id : std::string("random weights"));
  }

  void end_session(std::uint64_t n, brains::OnlinePhase ph) {
    session_active_ = false;
    learn_order_.reset();
    if (ph == brains::OnlinePhase::kFailed) {
      ctx_.status.set_learning(agents::LearningStatus::LEARN_FAILED);
      set_mode(AgentMode::MODE_STOPPED, "learning session " + std::to_string(learner_.session()) + " failed");
      return;
    }
    // Our part: the start controller's weights with our block replaced by what we learned.
    brains::Controller c = start_.value_or(brains::Controller{});
    c.weights.resize(brains::Controller::kWeightsPerAgent * brains::kNumControlAgents, 0.0);
    const auto w = learner_.result();
    std::copy(w.begin(), w.end(),
              c.weights.begin() + static_cast<long>(brains::Controller::kWeightsPerAgent) * (wheel_ - 1));
    c.id = "learned";
    c.provenance.parent_id = start_ ? start_->id : "";
    c.provenance.notes = agent_id_;
    c.metrics.learning_episodes = learner_.learning_episodes();
    c.metrics.mse_v = learner_.last_test_mse_v();
    c.metrics.mse_omega = learner_.last_test_mse_omega();
    c.metrics.converged = true;
    control::Controller out = agents_common::to_idl(c, 0);
    out.stamp(service::stamp_of(n));
    out.origin(control::ControllerOrigin::ORIGIN_LEARNED);
    out.name(("session " + std::to_string(learner_.session()) + " " + agent_id_).substr(0, 64));
    out.session(learner_.session());
    out.part(static_cast<std::uint8_t>(wheel_));
    if (!learned_w_.write(out)) ctx_.log.error("step {}: learned part refused by validation", n);
    ctx_.status.set_learning(agents::LearningStatus::LEARN_LEARNED);
    ctx_.log.info(
        "step {}: learning session {} converged after {} learning episodes, test MSE v {:.5g} omega {:.5g}: "
        "part {} published; executing it until the planner activates the stored controller",
        n, learner_.session(), learner_.learning_episodes(), learner_.last_test_mse_v(), learner_.last_test_mse_omega(),
        wheel_);
    executing_learned_ = true;
  }

  void write(std::uint64_t n) {
    control::WheelCommand c;
    c.wheel(static_cast<std::uint8_t>(wheel_));
    c.stamp(service::stamp_of(n));
    c.torque(u_);
    c.controller_id(mode_ == AgentMode::MODE_RUNNING ? loaded_id_ : 0);
    c.agent_id(agent_id_);
    if (!cmd_w_.write(c)) ctx_.log.error("step {}: command {} refused", n, u_);
  }

  service::Context& ctx_;
  int wheel_;
  brains::ControlAgent agent_;
  brains::OnlineLearner learner_;
  plant::ActionFilter filter_;
  std::string agent_id_;  // as sent in every command (bounded to the IDL's 32)
  bus::Writer<control::WheelCommand> cmd_w_;
  bus::Writer<control::Controller> learned_w_;
  service::ControllerInputs in_;
  bus::Reader<control::ActiveController> active_r_;
  bus::Reader<control::Controller> memory_r_;
  bus::Reader<agents::AgentCommand> command_r_;
  std::map<std::uint32_t, control::Controller> memory_;
  std::optional<control::ActiveController> active_;
  agents_common::CommandInbox inbox_;
  std::uint64_t acks_reported_ = 0;  // CommandInbox::accepted() last put in the status
  std::uint64_t implausible_ = 0;    // active-controller versions refused (too far ahead)
  AgentMode mode_ = AgentMode::MODE_STARTING;
  std::uint32_t loaded_id_ = 0;
  bool have_controller_ = false;
  double u_ = 0.0;
  std::optional<LearnOrder> learn_order_;
  std::optional<Clock::time_point> waiting_since_;
  bool session_active_ = false;
  bool executing_learned_ = false;
  std::optional<brains::Controller> start_;  // the session's starting point (none: random weights)
};

Control::Control(service::Context& ctx, int wheel, int strength)
    : impl_(std::make_unique<Impl>(ctx, wheel, strength)) {}
Control::~Control() = default;
int Control::run() { return impl_->run(); }
void Control::pass() { impl_->pass(); }

}  // namespace marc::apps
