// marc_fbl: the model-based baseline controller (feedback linearization + the action filter,
// docs/plant.md) as one DDS participant writing all four wheel commands: the stand-in for the
// four control agents, and the "Fbl" of the thesis's comparison (§6.4.3).
// With --kp TRACK: Kozlowski & Pazderski's cascade on the estimate and that trajectory (Fbl-KP).
// Estimate n + reference n -> wheel commands n. A re-sent input of the step just done re-sends
// its commands.
#include "marc/apps/fbl.hpp"

#include <algorithm>
#include <array>
#include <string>

#include "marc/plant/kp_tracking.hpp"
#include "marc/plant/simulation.hpp"
#include "marc/service/controller_inputs.hpp"

namespace marc::apps {

constexpr std::chrono::milliseconds kIdle{500};  // the longest wait for a sample between passes (a stall is longer)

class Fbl::Impl {
 public:
  Impl(service::Context& ctx, std::optional<plant::TrackTask> kp_track)
      : ctx_(ctx),
        kp_track_(kp_track),
        fbl_(cfg_.rover, cfg_.motor, cfg_.fbl),
        cmd_w_(service::make_writer(ctx.participant, topics::kWheelCommand, ctx.opt.clock)),
        in_(ctx.participant, ctx.opt.clock, ctx.drive.hooks(), kIdle) {
    if (kp_track_) {
      kp_.emplace(cfg_.rover, cfg_.motor, plant::kp_config_on_estimate());
      trajectory_.emplace(kp_track_->trajectory);
    }
  }

  ~Impl() { ctx_.drive.stop(); }  // before the members a listener's pass uses go

  int run() {
    {
      service::Drive::Pass p(ctx_.drive);
      ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING,
                           kp_track_ ? "baseline fbl-kp on " + plant::to_string(*kp_track_) : "baseline fbl");
    }
    service::serve(
        ctx_, [this] { pass(); }, kIdle);
    return 0;
  }

  void pass() {
    step();
    ctx_.status.set_rejected(in_.rejected());
    ctx_.status.tick();
  }

  void step() {
    const auto due = in_.poll();
    in_.log_resumed(ctx_.log);
    if (due == service::ControllerInputs::Due::kNothing) return;
    const auto n = in_.step();
    if (due == service::ControllerInputs::Due::kResend) {
      write(n);
      return;
    }
    const auto& e = in_.estimate();
    const auto& r = in_.reference();
    const plant::Motor4 raw = kp_ ? kp_command(e) : fbl_.command(e.vx(), e.omega(), r.v_ref(), r.omega_ref());
    u_ = filter_.filter(raw);
    // The elliptic filter overshoots [-1, 1]; the plant clamps there (in-process too), the wire
    // type refuses values outside it.
    for (double& x : u_) x = std::clamp(x, -1.0, 1.0);
    write(n);
    in_.done();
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

  // K&P on the estimate and the trajectory at the estimate's sim time (as train's Fbl-KP).
  plant::Motor4 kp_command(const estimation::StateEstimate& e) {
    const double t = e.stamp().sim_time();
    if (t >= kp_track_->duration - 1e-9) return plant::Motor4{};
    plant::RoverVector x;
    x << e.x(), e.y(), e.theta(), e.vx(), e.omega();
    return kp_->step(t, x, trajectory_->at(t)).u;
  }

  service::Context& ctx_;
  std::optional<plant::TrackTask> kp_track_;
  std::optional<plant::KpTrackingController> kp_;
  std::optional<plant::Trajectory> trajectory_;
  plant::SimulationConfig cfg_{};
  plant::FblController fbl_;
  plant::ActionFilter filter_;
  bus::Writer<control::WheelCommand> cmd_w_;
  service::ControllerInputs in_;
  plant::Motor4 u_{};
};

Fbl::Fbl(service::Context& ctx, std::optional<plant::TrackTask> kp_track)
    : impl_(std::make_unique<Impl>(ctx, kp_track)) {}
Fbl::~Fbl() = default;
int Fbl::run() { return impl_->run(); }
void Fbl::pass() { impl_->pass(); }

}  // namespace marc::apps
