// marc_estimator: per-side encoder Kalman filters + the 16-state EKF as a DDS participant.
// The plant's step tick (which carries the step's sensor frame) + system config (R per module)
// -> state estimate.
//
// Step n is processed when the tick of step n arrives, with the readings it carries (those its
// samples_mask names): the per-sensor topics are not read, one sample per step instead of
// seven (docs/services.md, "The sensor frame"). A re-sent tick of the step just done re-sends
// its estimate (the plant's lockstep recovery).
#include "marc/apps/estimator.hpp"

#include <array>
#include <chrono>
#include <optional>
#include <string>

#include "marc/plant/simulation.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/runtime.hpp"
#include "marc/service/step_guard.hpp"

using Clock = std::chrono::steady_clock;

namespace marc::apps {

class Estimator::Impl {
 public:
  explicit Impl(service::Context& ctx)
      : ctx_(ctx),
        est_(plant::Simulation::estimator_config(plant::SimulationConfig{})),
        out_w_(service::make_writer(ctx.participant, topics::kEstimate, ctx.opt.clock)),
        tick_r_(ctx.participant, std::string(topics::kTick.name), qos(topics::kTick.name), ctx.drive.hooks()),
        cfg_r_(ctx.participant, std::string(topics::kSystemConfig.name), service::command_hooks(ctx)) {}

  ~Impl() { ctx_.drive.stop(); }  // before the members a listener's pass uses go

  int run() {
    {
      service::Drive::Pass p(ctx_.drive);
      ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "estimating");
    }
    service::serve(
        ctx_, [this] { pass(); }, std::chrono::milliseconds(500));
    ctx_.log.info("summary: steps {}, gaps {}, plant restarts {}, rejected {}", done_ ? *done_ : 0, gaps_, restarts_,
                  service::rejected_of(tick_r_, cfg_r_));
    return 0;
  }

  // One pass (on this thread or the tick listener's: service::Drive).
  void pass() {
    drain();
    ctx_.status.set_rejected(service::rejected_of(tick_r_, cfg_r_) + guard_.refused());
    ctx_.status.tick(Clock::now());
  }

  bus::QosProfile qos(std::string_view topic) const {
    return service::reader_qos(ctx_.participant.qos(), topic, ctx_.opt.clock);
  }
  void drain() {
    mission::SystemConfig c;
    while (cfg_r_.take(c)) apply(c);
    sensors::PlantTick t;
    while (tick_r_.take(t)) on_tick(t);
  }

  void on_tick(const sensors::PlantTick& t) {
    const auto n = t.stamp().step();
    if (run_id_ && t.run_id() != *run_id_) {
      ++restarts_;
      ctx_.log.warn("step {}: the plant started a new run (id {:#x}); estimator reset", n, t.run_id());
      est_.reset();
      reapply_config();
      done_.reset();
    }
    run_id_ = t.run_id();
    if (!guard_.admit(done_, n)) {
      if (const auto k = guard_.refused(); service::worth_logging(k)) {
        ctx_.log.warn(
            "step {}: a tick for step {} refused: more than {} steps ahead (one stamped far ahead would "
            "make every real later one look old; {} refused so far)",
            done_.value_or(0), n, service::StepGuard::kDefaultMaxJump, k);
      }
      return;
    }
    if (done_ && n <= *done_) {
      // The plant re-sent: our answer was lost or late.
      if (n == *done_ && !out_w_.write(last_)) ctx_.log.error("step {}: re-sent estimate refused", n);
      return;
    }
    process(t);
  }

  void process(const sensors::PlantTick& t) {
    const auto n = t.stamp().step();
    const plant::SensorFrame frame = service::sensor_frame(t);  // the step's readings
    if (!done_ && n > 1) {
      // Joining a running system (a restart): the EKF starts from this step's fix, not from
      // the initial state of the run (docs/fault-tolerance.md).
      if (const auto x0 = est_.pose_from(frame)) {
        est_.reset(*x0);
        reapply_config();
        ctx_.log.warn(
            "step {}: joined a running system: initialised from the fix at ({:.2f}, {:.2f}) m, "
            "heading {:.3f} rad, v {:.2f} m/s",
            n, (*x0)[plant::kX], (*x0)[plant::kY], (*x0)[plant::kTheta], (*x0)[plant::kVx]);
        fill(n);
        if (!out_w_.write(last_)) ctx_.log.error("step {}: estimate from the fix refused (out of range)", n);
        done_ = n;
        return;
      }
    }
    if (n != 0) {  // step 0: nothing sampled yet, the estimate is the initial state
      if (done_ && n != *done_ + 1) ++gaps_;
      const plant::Motor4 u{t.command()[0], t.command()[1], t.command()[2], t.command()[3]};
      est_.step(frame, u);
    }
    fill(n);
    if (!out_w_.write(last_)) {
      ctx_.log.error("step {}: estimate out of range, not published (x {} y {} vx {})", n, last_.x(), last_.y(),
                     last_.vx());
    }
    done_ = n;
    ctx_.status.set_step(n);
  }

  void fill(std::uint64_t n) {
    const auto& x = est_.ekf().x();
    const auto& p = est_.ekf().P();
    last_.stamp(service::stamp_of(n));
    last_.x(x[plant::kX]);
    last_.y(x[plant::kY]);
    last_.theta(x[plant::kTheta]);
    last_.vx(x[plant::kVx]);
    last_.omega(x[plant::kOmega]);
    std::array<double, 11> err{};
    for (std::size_t i = 0; i < err.size(); ++i) err[i] = x[static_cast<int>(i) + 5];
    last_.error_states(err);
    std::array<double, 16> diag{};
    for (std::size_t i = 0; i < diag.size(); ++i) diag[i] = p(static_cast<int>(i), static_cast<int>(i));
    last_.covariance_diag(diag);
    last_.v_left(est_.output().v_left);
    last_.v_right(est_.output().v_right);
    std::uint8_t in_use = 0;
    for (int m = 0; m < plant::kSensorModules; ++m) {
      if (est_.sensor_r(static_cast<plant::SensorModule>(m)) < plant::kExcludedR) {
        in_use |= static_cast<std::uint8_t>(1u << m);
      }
    }
    last_.sensors_in_use(in_use);
  }

  void apply(const mission::SystemConfig& c) {
    config_ = c;
    reapply_config();
    ctx_.status.set_config_version(c.version());
  }
  void reapply_config() {
    if (!config_) return;
    const auto& c = *config_;
    for (int m = 0; m < plant::kSensorModules; ++m) {
      const auto mod = static_cast<plant::SensorModule>(m);
      const bool excluded = (c.excluded_mask() >> m) & 1u;
      const double r = excluded ? plant::kExcludedR : c.r()[static_cast<std::size_t>(m)];
      if (r == est_.sensor_r(mod)) continue;
      if (auto st = est_.set_sensor_r(mod, r); !st.ok) {
        ctx_.log.warn("system config {}: {}", c.version(), st.message);
        continue;
      }
      ctx_.log.info("step {}: R of {} = {:g}{} (system config {})", done_ ? *done_ : 0, plant::to_string(mod), r,
                    excluded ? " (excluded)" : "", c.version());
    }
  }

  service::Context& ctx_;
  plant::Estimator est_;
  bus::Writer<estimation::StateEstimate> out_w_;
  bus::Reader<sensors::PlantTick> tick_r_;
  bus::Reader<mission::SystemConfig> cfg_r_;
  std::optional<std::uint64_t> done_;
  service::StepGuard guard_;
  std::optional<std::uint32_t> run_id_;
  std::optional<mission::SystemConfig> config_;
  estimation::StateEstimate last_;
  std::uint64_t gaps_ = 0, restarts_ = 0;
};

Estimator::Estimator(service::Context& ctx) : impl_(std::make_unique<Impl>(ctx)) {}
Estimator::~Estimator() = default;
int Estimator::run() { return impl_->run(); }
void Estimator::pass() { impl_->pass(); }

}  // namespace marc::apps
