// marc_fbl: the model-based baseline controller (feedback linearization + the action filter,
// docs/plant.md) as one DDS participant writing all four wheel commands: the stand-in for the
// four control agents, and the "Fbl" of the thesis's comparison (§6.4.3).
// Estimate n + reference n -> wheel commands n. A re-sent input of the step just done re-sends
// its commands.
#include <algorithm>
#include <array>
#include <optional>
#include <string>

#include "marc/plant/simulation.hpp"
#include "marc/service/runtime.hpp"

using namespace marc;

namespace {

class FblService {
 public:
  explicit FblService(service::Context& ctx)
      : ctx_(ctx),
        fbl_(cfg_.rover, cfg_.motor, cfg_.fbl),
        cmd_w_(service::make_writer(ctx.participant, topics::kWheelCommand, ctx.opt.clock)),
        est_r_(ctx.participant, std::string(topics::kEstimate.name), qos(topics::kEstimate.name),
               {&ctx.waker, {}}),
        ref_r_(ctx.participant, std::string(topics::kReference.name), qos(topics::kReference.name),
               {&ctx.waker, {}}) {}

  int run() {
    ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "baseline fbl");
    while (!ctx_.stopping()) {
      estimation::StateEstimate e;
      while (est_r_.take(e)) {
        if (!est_ || e.stamp().step() >= est_->stamp().step()) est_ = e;
      }
      estimation::Reference r;
      while (ref_r_.take(r)) {
        if (!ref_ || r.stamp().step() >= ref_->stamp().step()) ref_ = r;
        if (done_ && r.stamp().step() == *done_) resend_ = true;
      }
      step();
      ctx_.status.set_rejected(service::rejected_of(est_r_, ref_r_));
      ctx_.status.tick();
      ctx_.waker.wait_for(std::chrono::milliseconds(500));
    }
    return 0;
  }

 private:
  bus::QosProfile qos(std::string_view topic) const {
    return service::topic_qos(ctx_.participant.qos(), topic, ctx_.opt.clock);
  }

  void step() {
    if (!est_ || !ref_ || est_->stamp().step() != ref_->stamp().step()) return;
    const auto n = est_->stamp().step();
    if (done_ && n <= *done_) {
      if (n == *done_ && resend_) write(n);
      resend_ = false;
      return;
    }
    const plant::Motor4 raw = fbl_.command(est_->vx(), est_->omega(), ref_->v_ref(), ref_->omega_ref());
    u_ = filter_.filter(raw);
    // The elliptic filter overshoots [-1, 1]; the plant clamps there (in-process too), the wire
    // type refuses values outside it.
    for (double& x : u_) x = std::clamp(x, -1.0, 1.0);
    write(n);
    done_ = n;
    resend_ = false;
    ctx_.status.set_step(n);
  }

  void write(std::uint64_t n) {
    for (int i = 0; i < plant::kWheels; ++i) {
      control::WheelCommand c;
      c.wheel(static_cast<std::uint8_t>(i + 1));
      c.stamp(service::stamp_of(n));
      c.torque(u_[static_cast<std::size_t>(i)]);
      c.controller_id(0);
      c.agent_id(ctx_.opt.agent_id);
      if (!cmd_w_.write(c)) ctx_.log.error("step {}: wheel {} command {} refused", n, i + 1, c.torque());
    }
  }

  service::Context& ctx_;
  plant::SimulationConfig cfg_{};
  plant::FblController fbl_;
  plant::ActionFilter filter_;
  bus::Writer<control::WheelCommand> cmd_w_;
  bus::Reader<estimation::StateEstimate> est_r_;
  bus::Reader<estimation::Reference> ref_r_;
  std::optional<estimation::StateEstimate> est_;
  std::optional<estimation::Reference> ref_;
  std::optional<std::uint64_t> done_;
  plant::Motor4 u_{};
  bool resend_ = false;
};

}  // namespace

int main(int argc, char** argv) {
  service::Options opt{"fbl", common::Role::ROLE_CONTROL};
  return service::run(argc, argv, "marc_fbl: baseline feedback-linearization controller on DDS",
                      opt, {}, [&](service::Context& ctx) {
                        FblService f(ctx);
                        return f.run();
                      });
}
