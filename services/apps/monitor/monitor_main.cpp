// marc-monitor: the monitor agent (thesis §4.3, SPEC §4): per step n, the sensor samples of n
// (named by the plant's tick) and the tracking errors of the estimate (reference n - estimate
// n) go into the 7-network monitor (db4 wavelet features + FuzzyART); every 64-step window it
// publishes the fault vector {f_enc1..4, f_gps, f_ins, f_unc} (TRANSIENT_LOCAL: a restarted
// planner sees the last one). Disabled by the planner during learning (CMD_MONITOR_DISABLE).
#include <array>
#include <optional>
#include <string>

#include "agents_common.hpp"
#include "marc/brains/monitor.hpp"
#include "marc/plant/sensors.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/frames.hpp"
#include "marc/train/monitor_input.hpp"

using namespace marc;

namespace {

constexpr std::size_t kRing = service::FrameAssembler::kRing;

// What else a step needs besides its sensor frame (FrameAssembler): the tick's mask, the
// estimate and the reference of the step.
struct Step {
  std::uint64_t n = UINT64_MAX;
  std::optional<std::uint8_t> mask;
  std::optional<estimation::StateEstimate> est;
  std::optional<estimation::Reference> ref;
  void reset(std::uint64_t k) {
    if (n == k) return;
    *this = Step{};
    n = k;
  }
};

class MonitorService {
 public:
  explicit MonitorService(service::Context& ctx)
      : ctx_(ctx),
        fv_w_(ctx.participant, std::string(topics::kFaultVector.name)),
        enc_r_(ctx.participant, std::string(topics::kEncoder.name), qos(topics::kEncoder.name), {&ctx.waker, {}}),
        gps_r_(ctx.participant, std::string(topics::kGps.name), qos(topics::kGps.name), {&ctx.waker, {}}),
        ins_r_(ctx.participant, std::string(topics::kIns.name), qos(topics::kIns.name), {&ctx.waker, {}}),
        tick_r_(ctx.participant, std::string(topics::kTick.name), qos(topics::kTick.name), {&ctx.waker, {}}),
        est_r_(ctx.participant, std::string(topics::kEstimate.name), qos(topics::kEstimate.name), {&ctx.waker, {}}),
        ref_r_(ctx.participant, std::string(topics::kReference.name), qos(topics::kReference.name), {&ctx.waker, {}}),
        cmd_r_(ctx.participant, std::string(topics::kAgentCommand.name), {&ctx.waker, {}}),
        cfg_r_(ctx.participant, std::string(topics::kSystemConfig.name), {&ctx.waker, {}}) {}

  int run() {
    ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "monitoring");
    while (!ctx_.stopping()) {
      drain();
      ctx_.status.set_ack(inbox_.ack());
      ctx_.status.set_rejected(service::rejected_of(enc_r_, gps_r_, ins_r_, tick_r_, est_r_, ref_r_, cmd_r_, cfg_r_));
      ctx_.status.tick();
      ctx_.waker.wait_for(std::chrono::milliseconds(200));
    }
    ctx_.log.info("summary: steps {}, windows {}, alarms {}", pushed_, monitor_.windows_analysed(), alarms_);
    return 0;
  }

 private:
  bus::QosProfile qos(std::string_view topic) const {
    return service::topic_qos(ctx_.participant.qos(), topic, ctx_.opt.clock);
  }
  bool stale(std::uint64_t n) const { return done_ && n <= *done_; }
  Step& at(std::uint64_t n) {
    Step& s = ring_[n % kRing];
    s.reset(n);
    return s;
  }

  void drain() {
    // The estimator's sensor configuration first: a window with an unhandled sensor fault, or in
    // which the configuration changed, keeps the unmodelled network out (brains::Monitor).
    mission::SystemConfig cfg;
    while (cfg_r_.take(cfg)) {
      if (cfg.excluded_mask() != excluded_) {
        ctx_.log.info("step {}: estimator excludes mask {:#x} (system config {})", done_ ? *done_ : 0,
                      cfg.excluded_mask(), cfg.version());
      }
      excluded_ = cfg.excluded_mask();
      monitor_.on_reconfigured(static_cast<std::uint8_t>(cfg.excluded_mask()));
    }
    agents::AgentCommand c;
    while (cmd_r_.take(c)) {
      if (agents_common::addressed_to(c, ctx_.opt.agent_id, common::Role::ROLE_MONITOR) && inbox_.accept(c)) apply(c);
    }
    sensors::EncoderSample e;
    while (enc_r_.take(e)) frames_.add(e);
    sensors::GpsSample g;
    while (gps_r_.take(g)) frames_.add(g);
    sensors::InsSample i;
    while (ins_r_.take(i)) frames_.add(i);
    sensors::PlantTick t;
    while (tick_r_.take(t)) {
      if (!stale(t.stamp().step())) at(t.stamp().step()).mask = t.samples_mask();
    }
    estimation::StateEstimate es;
    while (est_r_.take(es)) {
      if (!stale(es.stamp().step())) at(es.stamp().step()).est = es;
    }
    estimation::Reference r;
    while (ref_r_.take(r)) {
      if (!stale(r.stamp().step())) at(r.stamp().step()).ref = r;
    }
    // Steps are pushed in order once complete; a step older than the newest complete one by
    // more than the ring is given up (realtime loss).
    for (bool progress = true; progress;) {
      progress = false;
      for (auto& s : ring_) {
        if (s.n == UINT64_MAX || stale(s.n) || !s.mask || !s.est || !s.ref) continue;
        if (!frames_.complete(s.n, *s.mask)) continue;
        if (done_ && s.n != *done_ + 1 && !older_than_all_pending(s.n)) continue;
        push(s);
        progress = true;
      }
    }
  }

  bool older_than_all_pending(std::uint64_t n) const {
    for (const auto& s : ring_) {
      if (s.n != UINT64_MAX && !stale(s.n) && s.n < n) return false;
    }
    return true;
  }

  void push(Step& s) {
    frames_.consumed(s.n);
    if (s.n == 0) {  // the initial state: nothing sampled yet (in-process runs start at step 1)
      done_ = 0;
      return;
    }
    const double e_v = s.ref->v_ref() - s.est->vx();
    const double e_w = s.ref->omega_ref() - s.est->omega();
    last_ = train::monitor_input(frames_.at(s.n).frame, e_v, e_w, last_);
    done_ = s.n;
    ++pushed_;
    ctx_.status.set_step(s.n);
    if (!monitor_.push(last_)) return;
    const brains::FaultVector& f = monitor_.last();
    monitor::FaultVector out;
    out.stamp(service::stamp_of(s.n));
    out.window(static_cast<std::uint32_t>(f.window_index));
    std::array<std::int32_t, 7> st{};
    for (std::size_t k = 0; k < st.size(); ++k) st[k] = f.f[k];
    out.status(st);
    out.enabled(monitor_.enabled());
    fv_w_.write(out);
    if (!f.all_default()) {
      ++alarms_;
      std::string which;
      for (std::size_t k = 0; k < st.size(); ++k) {
        if (st[k] != 1) which += (which.empty() ? "" : ", ") + service::network_name(k);
      }
      ctx_.log.warn("step {}: window {}: fault vector [{}] — {}{}", s.n, f.window_index,
                    fmt::join(st, " "), which,
                    monitor_.last_isolated() ? " (sensor fault being handled: unmodelled network held)" : "");
    }
  }

  void apply(const agents::AgentCommand& c) {
    using K = agents::CommandKind;
    if (c.kind() == K::CMD_MONITOR_DISABLE && monitor_.enabled()) {
      monitor_.set_enabled(false);
      ctx_.status.set_mode(agents::AgentMode::MODE_DISABLED, "disabled by " + std::string(c.issuer()));
      ctx_.log.info("step {}: disabled ({})", done_ ? *done_ : 0, std::string(c.reason()));
    } else if (c.kind() == K::CMD_MONITOR_ENABLE && !monitor_.enabled()) {
      monitor_.set_enabled(true);
      ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "monitoring");
      ctx_.log.info("step {}: enabled ({})", done_ ? *done_ : 0, std::string(c.reason()));
    }
  }

  service::Context& ctx_;
  brains::Monitor monitor_{};
  bus::Writer<monitor::FaultVector> fv_w_;
  bus::Reader<sensors::EncoderSample> enc_r_;
  bus::Reader<sensors::GpsSample> gps_r_;
  bus::Reader<sensors::InsSample> ins_r_;
  bus::Reader<sensors::PlantTick> tick_r_;
  bus::Reader<estimation::StateEstimate> est_r_;
  bus::Reader<estimation::Reference> ref_r_;
  bus::Reader<agents::AgentCommand> cmd_r_;
  bus::Reader<mission::SystemConfig> cfg_r_;
  std::array<Step, kRing> ring_{};
  service::FrameAssembler frames_;
  std::optional<std::uint64_t> done_;
  brains::MonitorSample last_{};
  agents_common::CommandInbox inbox_;
  std::uint64_t pushed_ = 0, alarms_ = 0;
  std::uint8_t excluded_ = 0;
};

}  // namespace

int main(int argc, char** argv) {
  service::Options opt{"monitor", common::Role::ROLE_MONITOR};
  return service::run(argc, argv, "marc-monitor: the monitor agent (wavelets + FuzzyART, 7 networks) on DDS",
                      opt, {}, [&](service::Context& ctx) {
                        MonitorService s(ctx);
                        return s.run();
                      });
}
