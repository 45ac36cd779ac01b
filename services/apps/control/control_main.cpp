// marc-control --wheel k: one control agent (thesis §4.4, SPEC §5): runs its own 5-4-1 policy
// network of the active controller for wheel k, each step: estimate n + reference n -> wheel
// command n (through its channel of the action filter; 0 once the goal is reached). Follows the
// agent commands (g2 task enable, g3 task disable, resume, shutdown, operator reset), acks them
// in its status, and reports its mode and learning status (g1).
#include <algorithm>
#include <optional>
#include <string>

#include "agents_common.hpp"
#include "marc/brains/control_agent.hpp"
#include "marc/plant/action_filter.hpp"
#include "marc/service/controller_inputs.hpp"
#include "marc/service/convert.hpp"

using namespace marc;
using agents::AgentMode;

namespace {

class ControlService {
 public:
  ControlService(service::Context& ctx, int wheel)
      : ctx_(ctx),
        wheel_(wheel),
        agent_(wheel - 1, brains::LearnerParams{}, ctx.opt.seed * 16 + static_cast<std::uint64_t>(wheel)),
        agent_id_(ctx.opt.agent_id.substr(0, 32)),
        cmd_w_(service::make_writer(ctx.participant, topics::kWheelCommand, ctx.opt.clock)),
        in_(ctx.participant, ctx.opt.clock, ctx.waker),
        active_r_(ctx.participant, std::string(topics::kActiveController.name), {&ctx.waker, {}}),
        memory_r_(ctx.participant, std::string(topics::kControllerMemory.name), {&ctx.waker, {}}),
        command_r_(ctx.participant, std::string(topics::kAgentCommand.name), {&ctx.waker, {}}) {}

  int run() {
    set_mode(AgentMode::MODE_IDLE, "waiting for the planner (task enable + active controller)");
    while (!ctx_.stopping()) {
      control::Controller c;
      while (memory_r_.take(c)) memory_[c.id()] = c;
      control::ActiveController a;
      while (active_r_.take(a)) {
        if (!active_ || a.version() >= active_->version()) active_ = a;
      }
      load_active();
      agents::AgentCommand cmd;
      while (command_r_.take(cmd)) {
        if (agents_common::addressed_to(cmd, ctx_.opt.agent_id, common::Role::ROLE_CONTROL) && inbox_.accept(cmd)) {
          apply(cmd);
        }
      }
      step();
      ctx_.status.set_ack(inbox_.ack());
      ctx_.status.set_rejected(in_.rejected() + service::rejected_of(active_r_, memory_r_, command_r_));
      ctx_.status.tick();
      ctx_.waker.wait_for(std::chrono::milliseconds(200));
    }
    return 0;
  }

 private:
  std::uint64_t now_step() const { return in_.last_done().value_or(0); }
  void set_mode(AgentMode m, const std::string& why) {
    if (m != mode_) ctx_.log.info("step {}: mode {} -> {}: {}", now_step(), service::short_name(mode_), service::short_name(m), why);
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
    const std::string why = "command " + std::to_string(c.seq()) + " from " + std::string(c.issuer()) +
                            ": " + service::short_name(c.kind()) +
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
        set_mode(AgentMode::MODE_RUNNING, why);
        break;
      case K::CMD_TASK_DISABLE: set_mode(AgentMode::MODE_STOPPED, why); break;
      case K::CMD_SHUTDOWN: set_mode(AgentMode::MODE_SHUTDOWN, why); break;
      case K::CMD_OPERATOR_RESET: set_mode(AgentMode::MODE_IDLE, why); break;
      case K::CMD_LEARN:
        // Online learning of all four agents over DDS is the next step of this issue; until it
        // is built the agent reports the order as failed, so the planner's rule for an
        // unlearnable fault (safe shutdown) applies, and says why.
        ctx_.status.set_learning(agents::LearningStatus::LEARN_FAILED);
        set_mode(AgentMode::MODE_STOPPED, "learning ordered: online learning over DDS is not in this build");
        break;
      default: break;  // monitor commands are not for us
    }
  }

  void step() {
    const auto due = in_.poll();
    if (due == service::ControllerInputs::Due::kNothing) return;
    const auto n = in_.step();
    if (due == service::ControllerInputs::Due::kResend) {
      write(n);
      return;
    }
    double a = 0.0;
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
  plant::ActionFilter filter_;
  std::string agent_id_;  // as sent in every command (bounded to the IDL's 32)
  bus::Writer<control::WheelCommand> cmd_w_;
  service::ControllerInputs in_;
  bus::Reader<control::ActiveController> active_r_;
  bus::Reader<control::Controller> memory_r_;
  bus::Reader<agents::AgentCommand> command_r_;
  std::map<std::uint32_t, control::Controller> memory_;
  std::optional<control::ActiveController> active_;
  agents_common::CommandInbox inbox_;
  AgentMode mode_ = AgentMode::MODE_STARTING;
  std::uint32_t loaded_id_ = 0;
  bool have_controller_ = false;
  double u_ = 0.0;
};

}  // namespace

int main(int argc, char** argv) {
  service::Options opt{"", common::Role::ROLE_CONTROL};
  int wheel = 0;
  return service::run(
      argc, argv, "marc-control: one control agent (policy network of one wheel motor) on DDS", opt,
      [&](CLI::App& app) {
        app.add_option("--wheel", wheel, "wheel 1 RL, 2 FL, 3 FR, 4 RR")->required()->check(CLI::Range(1, 4));
        app.callback([&] {
          if (opt.agent_id.empty()) opt.agent_id = "control." + std::to_string(wheel);
        });
      },
      [&](service::Context& ctx) {
        ControlService s(ctx, wheel);
        return s.run();
      });
}
