// marc_plant: the simulated rover as a DDS participant. Publishes the sensor streams, the
// ground truth and the step tick; applies the wheel commands; takes fault injections and
// answers each one (applied or refused, with the reason) on marc/mission/fault_result.
//
//   realtime  steps every T_s = 10 ms of wall time with the latest command of each wheel; a
//             wheel whose command is older than --watchdog-ms gets 0 (the motor driver's
//             watchdog), and recovers when commands come back.
//   lockstep  step n advances when the commands for step n of all four wheels arrived; until
//             then step n's samples are re-sent every --resend-ms (a late or restarted stage
//             catches up); after --lockstep-timeout-ms the missing wheels get 0. Step 0 waits up
//             to --start-timeout-s for the first complete set (the system is starting).
#include "marc/apps/plant.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <thread>

#include "marc/plant/faults.hpp"
#include "marc/plant/simulation.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/runtime.hpp"

using Clock = std::chrono::steady_clock;
using std::chrono::milliseconds;

namespace marc::apps {

namespace {

std::string shortest(double v) {  // 12.345 -> "12.345" (not "12.345000")
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// Control-path latency (realtime): sensors of step n published -> the 4 wheel commands of step
// n back here. A histogram of 10 us bins up to 100 ms (no allocation per step); a period whose
// 4 commands were not all back before the next step is missed.
class LatencyMeter {
 public:
  void published(std::uint64_t n, Clock::time_point t) {
    if (have_ && got_ != 0xf) ++missed_;  // the previous step's commands did not all come back
    step_ = n;
    at_ = t;
    got_ = 0;
    have_ = true;
  }
  void command(std::uint64_t n, int wheel, Clock::time_point t) {
    if (!have_ || n != step_ || got_ == 0xf) return;
    got_ |= static_cast<std::uint8_t>(1u << (wheel - 1));
    if (got_ != 0xf) return;
    const double us = std::chrono::duration<double, std::micro>(t - at_).count();
    const auto bin = std::min<std::size_t>(static_cast<std::size_t>(us / kBinUs), kBins - 1);
    ++hist_[bin];
    ++count_;
    max_us_ = std::max(max_us_, us);
  }
  double percentile(double p) const {
    if (count_ == 0) return -1;
    const auto target = static_cast<std::uint64_t>(std::ceil(p * static_cast<double>(count_)));
    std::uint64_t seen = 0;
    for (std::size_t i = 0; i < kBins; ++i) {
      seen += hist_[i];
      if (seen >= target) return (static_cast<double>(i) + 0.5) * kBinUs;
    }
    return max_us_;
  }
  std::uint64_t count() const { return count_; }
  std::uint64_t missed() const { return missed_; }
  double max_us() const { return max_us_; }

 private:
  static constexpr double kBinUs = 10.0;
  static constexpr std::size_t kBins = 10000;
  std::array<std::uint64_t, kBins> hist_{};
  std::uint64_t count_ = 0, missed_ = 0;
  double max_us_ = 0;
  std::uint64_t step_ = 0;
  Clock::time_point at_{};
  std::uint8_t got_ = 0;
  bool have_ = false;
};

}  // namespace

class Plant::Impl {
 public:
  Impl(service::Context& ctx, const PlantArgs& a)
      : ctx_(ctx),
        a_(a),
        world_(plant::Simulation::world_config(sim_config(ctx.opt.seed))),
        enc_w_(service::make_writer(ctx.participant, topics::kEncoder, ctx.opt.clock)),
        gps_w_(service::make_writer(ctx.participant, topics::kGps, ctx.opt.clock)),
        ins_w_(service::make_writer(ctx.participant, topics::kIns, ctx.opt.clock)),
        truth_w_(service::make_writer(ctx.participant, topics::kGroundTruth, ctx.opt.clock)),
        tick_w_(service::make_writer(ctx.participant, topics::kTick, ctx.opt.clock)),
        result_w_(ctx.participant, std::string(topics::kFaultResult.name)),
        cmd_r_(ctx.participant, std::string(topics::kWheelCommand.name),
               service::reader_qos(ctx.participant.qos(), topics::kWheelCommand.name, ctx.opt.clock),
               service::command_hooks(ctx, ctx.drive.hooks())),
        inj_r_(ctx.participant, std::string(topics::kFaultInjection.name), service::command_hooks(ctx)) {
    run_id_ = static_cast<std::uint32_t>(Clock::now().time_since_epoch().count() & 0xffffffffu);
    if (!a.thesis_case.empty() && plant::is_named_fault(a.thesis_case)) {
      // A named fault of issue 19 (plant::named_faults), from the same start step.
      const plant::NamedFault nf = plant::named_fault(a.thesis_case, a.fault_start);
      for (const auto& f : nf.faults) world_.faults().add(f);
      ctx.log.info("step 0: preset faults of {}: {} ({} faults)", nf.name, nf.what, world_.faults().size());
    } else if (!a.thesis_case.empty()) {
      plant::ThesisCase c{};
      try {
        c = plant::parse_thesis_case(a.thesis_case);
      } catch (const std::invalid_argument& e) {
        throw bus::ConfigError(std::string("--case: ") + e.what() + ", or a named fault (marc_fault_sweep --list)");
      }
      for (const auto& f : plant::thesis_case_faults(c, a.delay_steps, a.fault_start)) {
        world_.faults().add(f);
      }
      ctx.log.info("step 0: preset faults of thesis case {} ({} faults)", plant::to_string(c), world_.faults().size());
    }
  }

  ~Impl() { ctx_.drive.stop(); }  // before the members a listener's pass uses go

  int run() {
    {
      service::Drive::Pass p(ctx_.drive);
      ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, service::to_string(ctx_.opt.clock));
      publish_step();
    }
    // A wheel command's listener takes it at once (realtime: its arrival time is the control
    // path's end; the step itself stays on this thread's 10 ms timer). Lockstep: the pass that
    // takes the fourth command of step n runs step n at once (advance_if_complete), on the
    // listener thread with the listener delivery; this thread keeps the deadlines (re-sends, the
    // timeout, the start gate) and is woken only when the run is done.
    const bool lockstep = ctx_.opt.clock == service::ClockMode::kLockstep;
    ctx_.drive.start([this, lockstep] {
      drain();
      return lockstep && advance_if_complete() && done();
    });
    const int rc = lockstep ? run_lockstep() : run_realtime();
    ctx_.drive.stop();
    if (!lockstep && ctx_.stopping()) bring_to_rest();
    report_latency(first_step_at_ ? std::chrono::duration<double>(Clock::now() - *first_step_at_).count() : 0.0);
    ctx_.log.info(
        "summary: steps {}, sim time {:.2f} s, watchdog zeroed {} wheel-steps, lockstep timeouts {}, "
        "overruns {}, faults injected {} refused {}, rejected samples {}, late commands {}, commands for "
        "future steps {}, invalid commands {}, outputs refused {}",
        world_.output().step, world_.output().time, watchdog_wheel_steps_, lockstep_timeouts_, overruns_, injected_,
        refused_, service::rejected_of(cmd_r_, inj_r_), late_commands_, future_commands_,
        world_.invalid_action_count() + world_.clamped_action_count(), refused_outputs_);
    const auto& t = world_.output().truth;
    std::printf("plant: final step %lld x %.17g y %.17g theta %.17g vx %.17g omega %.17g\n",
                static_cast<long long>(world_.output().step), t[plant::kX], t[plant::kY], t[plant::kTheta],
                t[plant::kVx], t[plant::kOmega]);
    std::fflush(stdout);
    return rc;
  }

 private:
  static plant::SimulationConfig sim_config(std::uint64_t seed) {
    plant::SimulationConfig c;
    c.seed = seed;
    return c;
  }
  bool done() const {
    return ctx_.stopping() || (a_.max_steps && static_cast<std::uint64_t>(world_.output().step) >= a_.max_steps);
  }

  // Commands and injections that arrived.
  void drain() {
    control::WheelCommand c;
    const auto n = static_cast<std::uint64_t>(world_.output().step);  // the step the commands are for
    while (cmd_r_.take(c)) {
      auto& slot = cmd_[c.wheel() - 1u];  // wheel validated to 1..4 at the edge
      const auto k = c.stamp().step();
      // Only the current step's command drives (issue 23 §3, §2): one for a step not yet
      // published cannot be an answer to it (a forged far-future step would make every real
      // command look old and stall the wheel); in realtime one older than the watchdog's budget
      // is a backlog (a resumed agent sent 115-123 commands for steps 772..997 within 100 ms).
      if (k > n + 1) {
        ++future_commands_;
        continue;
      }
      if (ctx_.opt.clock == service::ClockMode::kRealtime && k + late_steps() < n) {
        ++late_commands_;
        continue;
      }
      if (slot.have && k < slot.step) continue;  // a late re-send of an old step
      const auto now = Clock::now();
      if (slot.have && k > slot.step) {  // the wheel's longest silence (failover gaps)
        auto& g = max_gap_ms_[c.wheel() - 1u];
        g = std::max(g, std::chrono::duration<double, std::milli>(now - slot.at).count());
      }
      slot.u = c.torque();
      slot.step = k;
      slot.at = now;
      slot.have = true;
      latency_->command(k, c.wheel(), slot.at);
    }
    mission::FaultInjection f;
    while (inj_r_.take(f)) apply(f);
    ctx_.status.set_rejected(service::rejected_of(cmd_r_, inj_r_) + late_commands_ + future_commands_);
  }
  // How many steps old a realtime command may be: what the watchdog would still apply.
  std::uint64_t late_steps() const { return static_cast<std::uint64_t>(std::max(1, a_.watchdog_ms / 10)); }

  // Each injection is answered on marc/mission/fault_result with its id: applied (what was
  // scheduled) or refused (why). `marc inject` waits for the answer to its own id.
  void apply(const mission::FaultInjection& f) {
    ctx_.status.set_ack(f.id());  // the last injection taken (the answer is the FaultResult)
    const auto step = world_.output().step;
    auto conv = service::to_fault_request(f, step);
    if (!conv.request) {
      refuse(f.id(), step, conv.error);
      return;
    }
    if (conv.request->clear) {
      const int n = world_.faults().clear_target(conv.request->spec.target);
      const std::string what =
          "cleared " + std::to_string(n) + " fault(s) on " + std::string(plant::to_string(conv.request->spec.target));
      ctx_.log.info("step {}: {} (injection {})", step, what, f.id());
      answer(f.id(), step, mission::FaultOutcome::OUTCOME_APPLIED, 0, what);
      return;
    }
    const auto& s = conv.request->spec;
    if (auto st = world_.inject(s); !st.ok) {
      refuse(f.id(), step, st.message);
      return;
    }
    ++injected_;
    const std::string what =
        std::string(plant::to_string(s.kind)) + " on " + std::string(plant::to_string(s.target)) + " from step " +
        std::to_string(s.start_step) +
        (f.start_time() > 0 ? " (t >= " + shortest(f.start_time()) + " s)" : std::string()) + " (" +
        (s.duration_steps ? std::to_string(s.duration_steps) + " steps" : std::string("permanent")) + ")";
    ctx_.log.info("step {}: fault {}, magnitude {}, delay {} (injection {})", step, what, s.magnitude, s.delay_steps,
                  f.id());
    answer(f.id(), step, mission::FaultOutcome::OUTCOME_APPLIED, s.start_step, what);
  }

  void refuse(std::uint32_t id, std::int64_t step, const std::string& why) {
    ++refused_;
    ctx_.log.warn("step {}: fault injection {} refused: {}", step, id, why);
    answer(id, step, mission::FaultOutcome::OUTCOME_REFUSED, 0, why);
  }

  void answer(std::uint32_t id, std::int64_t step, mission::FaultOutcome outcome, std::int64_t start,
              const std::string& detail) {
    mission::FaultResult r;
    r.stamp(service::stamp_of(static_cast<std::uint64_t>(step)));
    r.id(id);
    r.outcome(outcome);
    r.start_step(static_cast<std::uint64_t>(std::max<std::int64_t>(start, 0)));
    r.detail(detail.substr(0, 192));
    if (!result_w_.write(r)) ctx_.log.error("fault result of injection {} not written", id);
  }

  void report_latency(double wall_s) {
    const auto steps = static_cast<double>(world_.output().step > 0 ? world_.output().step - 1 : 0);
    ctx_.log.info(
        "timing: {} steps in {:.3f} s of wall time ({:.0f} steps/s); control path (sensors published -> "
        "4 commands back) p50 {:.0f} us p99 {:.0f} us max {:.0f} us over {} steps, missed periods {}",
        world_.output().step, wall_s, wall_s > 0 ? steps / wall_s : 0.0, latency_->percentile(0.5),
        latency_->percentile(0.99), latency_->max_us(), latency_->count(), latency_->missed());
    ctx_.log.info("timing: longest gap between two commands of wheel 1..4: {:.1f} {:.1f} {:.1f} {:.1f} ms",
                  max_gap_ms_[0], max_gap_ms_[1], max_gap_ms_[2], max_gap_ms_[3]);
    const double n = std::max<double>(1.0, static_cast<double>(world_.output().step));
    ctx_.log.info(
        "effort: mean |u| taken by the motors of wheel 1..4 (before a motor's fault gain: an off motor takes "
        "its command and gives no torque): {:.3f} {:.3f} {:.3f} {:.3f}; steps at full command (|u| >= 0.999): {} "
        "{} {} {} of {}",
        effort_sum_[0] / n, effort_sum_[1] / n, effort_sum_[2] / n, effort_sum_[3] / n, saturated_[0], saturated_[1],
        saturated_[2], saturated_[3], world_.output().step);
    if (a_.latency_json.empty()) return;
    std::FILE* f = std::fopen(a_.latency_json.c_str(), "w");
    if (f == nullptr) {
      ctx_.log.error("cannot write {}", a_.latency_json);
      return;
    }
    std::fprintf(f,
                 "{\"clock\":\"%s\",\"steps\":%lld,\"wall_s\":%.6f,\"steps_per_s\":%.1f,\"latency_p50_us\":%.1f,"
                 "\"latency_p99_us\":%.1f,\"latency_max_us\":%.1f,\"latency_count\":%llu,\"missed_periods\":%llu,"
                 "\"overruns\":%llu,\"max_gap_ms\":[%.2f,%.2f,%.2f,%.2f]}\n",
                 std::string(service::to_string(ctx_.opt.clock)).c_str(), static_cast<long long>(world_.output().step),
                 wall_s, wall_s > 0 ? steps / wall_s : 0.0, latency_->percentile(0.5), latency_->percentile(0.99),
                 latency_->max_us(), static_cast<unsigned long long>(latency_->count()),
                 static_cast<unsigned long long>(latency_->missed()), static_cast<unsigned long long>(overruns_),
                 max_gap_ms_[0], max_gap_ms_[1], max_gap_ms_[2], max_gap_ms_[3]);
    std::fclose(f);
  }

  void publish_step() {
    const auto& o = world_.output();
    const auto n = static_cast<std::uint64_t>(o.step);
    const auto stamp = service::stamp_of(n);
    // The tick carries the step's readings too (the estimator's and the monitor's input): the
    // per-sensor samples are for whoever reads one sensor (tools, a recording, a replay).
    sensors::PlantTick k;
    std::uint8_t mask = 0;
    for (int i = 0; i < plant::kWheels; ++i) {
      const auto& e = o.sensors.enc[static_cast<std::size_t>(i)];
      if (!e.valid) continue;
      sensors::EncoderSample s;
      s.wheel(static_cast<std::uint8_t>(i + 1));
      s.stamp(stamp);
      s.omega(e.omega);
      if (enc_w_.write(s)) {  // validated: a reading out of its range is in neither sample
        mask |= static_cast<std::uint8_t>(1u << i);
        k.enc_omega()[static_cast<std::size_t>(i)] = e.omega;
      }
    }
    if (o.sensors.gps.valid) {
      sensors::GpsSample g;
      g.stamp(stamp);
      g.position({o.sensors.gps.enu[0], o.sensors.gps.enu[1], o.sensors.gps.enu[2]});
      if (gps_w_.write(g)) {
        mask |= 1u << 4;
        k.gps_position(g.position());
      }
    }
    if (o.sensors.ins.valid) {
      sensors::InsSample s;
      s.stamp(stamp);
      s.position({o.sensors.ins.enu[0], o.sensors.ins.enu[1], o.sensors.ins.enu[2]});
      s.heading(o.sensors.ins.heading);
      if (ins_w_.write(s)) {
        mask |= 1u << 5;
        k.ins_position(s.position());
        k.ins_heading(s.heading());
      }
    }
    sensors::GroundTruth t;
    t.stamp(stamp);
    t.x(o.truth[plant::kX]);
    t.y(o.truth[plant::kY]);
    t.theta(o.truth[plant::kTheta]);
    t.vx(o.truth[plant::kVx]);
    t.omega(o.truth[plant::kOmega]);
    const auto ws = world_.rover().wheel_speeds();
    t.wheel_omega({ws[0], ws[1], ws[2], ws[3]});
    t.torque({o.torques[0], o.torques[1], o.torques[2], o.torques[3]});
    std::uint32_t active = 0;
    for (int i = 0; i < world_.faults().size(); ++i) {
      const auto& f = world_.faults().at(i);
      if (f.active_at(o.step)) active |= 1u << (static_cast<unsigned>(f.kind) + 1u);
    }
    t.active_faults(active);
    if (!truth_w_.write(t)) ++refused_outputs_;  // out of range (a diverged run): counted, in the summary
    k.stamp(stamp);
    k.samples_mask(mask);
    k.command({o.commanded[0], o.commanded[1], o.commanded[2], o.commanded[3]});
    k.watchdog_mask(watchdog_mask_);
    k.clock(static_cast<std::uint8_t>(ctx_.opt.clock));
    k.run_id(run_id_);
    if (!tick_w_.write(k)) ++refused_outputs_;
    if (ctx_.opt.clock == service::ClockMode::kRealtime) latency_->published(n, Clock::now());
    ctx_.status.set_step(n);
    ctx_.status.tick();
  }

  void step_with(const plant::Motor4& u) {
    const plant::WorldOutput& o = world_.step(u);
    for (std::size_t i = 0; i < plant::kWheels; ++i) {  // how hard each motor is driven
      const double a = std::abs(o.applied[i]);
      effort_sum_[i] += a;
      if (a >= 0.999) ++saturated_[i];
    }
    if (!first_step_at_) first_step_at_ = Clock::now();  // the run proper (after the start gate)
    publish_step();
  }

  // Which wheels have their command of step n.
  std::uint8_t have_mask(std::uint64_t n) const {
    std::uint8_t have = 0;
    for (int i = 0; i < plant::kWheels; ++i) {
      const auto& c = cmd_[static_cast<std::size_t>(i)];
      if (c.have && c.step == n) have |= static_cast<std::uint8_t>(1u << i);
    }
    return have;
  }

  // Lockstep, under the pass: step n when its four commands are here. True when it stepped.
  bool advance_if_complete() {
    if (done()) return false;
    const std::uint8_t have = have_mask(static_cast<std::uint64_t>(world_.output().step));
    if (have != 0xf) return false;
    advance(have);
    return true;
  }

  // Lockstep, under the pass: step with the commands of `have`, 0 for the others (a timeout).
  void advance(std::uint8_t have) {
    const auto n = world_.output().step;
    plant::Motor4 u{};
    const std::uint8_t zeroed = static_cast<std::uint8_t>(~have & 0xf);
    if (zeroed) {
      ++lockstep_timeouts_;
      if (zeroed != watchdog_mask_) {
        ctx_.log.warn("step {}: lockstep timeout ({} ms): wheels mask {:#x} get 0", n, a_.lockstep_timeout_ms, zeroed);
      }
    } else if (watchdog_mask_) {
      ctx_.log.info("step {}: all four wheel commands back", n);
    }
    watchdog_mask_ = zeroed;
    for (int i = 0; i < plant::kWheels; ++i) {
      const auto si = static_cast<std::size_t>(i);
      u[si] = (have >> i) & 1u ? cmd_[si].u : 0.0;
      if (!((have >> i) & 1u)) ++watchdog_wheel_steps_;
    }
    step_with(u);
    step_began_ = Clock::now();
    next_resend_ = step_began_ + milliseconds(a_.resend_ms);
  }

  // This thread's part of lockstep: the step when its own pass completes it (the waker
  // delivery), and the deadlines of the step in progress, which may be a newer one than at the
  // last wake-up (a listener's pass stepped meanwhile).
  int run_lockstep() {
    const auto start_by =
        Clock::now() + std::chrono::duration_cast<Clock::duration>(std::chrono::duration<double>(a_.start_timeout_s));
    {
      service::Drive::Pass p(ctx_.drive);
      step_began_ = Clock::now();
      next_resend_ = step_began_ + milliseconds(a_.resend_ms);
    }
    while (!ctx_.stopping()) {
      Clock::time_point wake_at;
      {
        service::Drive::Pass p(ctx_.drive);
        drain();
        if (done()) break;
        if (advance_if_complete()) continue;
        const auto n = world_.output().step;
        const auto timeout = n == 0 ? start_by : step_began_ + milliseconds(a_.lockstep_timeout_ms);
        const auto now = Clock::now();
        if (now >= timeout) {
          const std::uint8_t have = have_mask(static_cast<std::uint64_t>(n));
          if (n == 0) {
            ctx_.log.error(
                "step 0: no complete set of wheel commands within {} s (have mask {:#x}); "
                "is a controller running on this domain with --clock lockstep?",
                a_.start_timeout_s, have);
            return 3;
          }
          advance(have);
          continue;
        }
        if (now >= next_resend_) {  // a stage may have missed step n (late joiner, restart)
          publish_step();
          next_resend_ = now + milliseconds(a_.resend_ms);
        }
        wake_at = std::min(next_resend_, timeout);
      }
      ctx_.waker.wait_until(wake_at);
    }
    return 0;
  }

  // Realtime, asked to stop (SIGTERM: the supervisor ending the run, or its death through the
  // parent-death signal): the rover is not left rolling. Zero torque on every wheel, 10 ms steps
  // as before, published, until it is at rest (|vx| < 1 cm/s, |omega| < 0.01 rad/s) or 5 s of
  // sim time pass (issue 23 §4: the plant used to exit with the rover at 2.45 m/s). From 2.4 m/s
  // this takes ~133 steps. The agents are stopping too: no command is taken any more. Lockstep
  // runs are left as they are (nothing moves between steps, and their last step is the
  // reproducible end of a run).
  void bring_to_rest() {
    const auto at_rest = [this] {
      const auto& t = world_.output().truth;
      return std::abs(t[plant::kVx]) < 0.01 && std::abs(t[plant::kOmega]) < 0.01;
    };
    if (at_rest()) return;
    service::StopSignal::phase("bringing the rover to rest");
    service::StopSignal::extend_deadline(std::chrono::milliseconds(5000));  // the loop below: 500 steps at most
    const auto& t0 = world_.output().truth;
    const double v0 = t0[plant::kVx];
    const auto from = world_.output().step;
    auto next = Clock::now();
    for (int k = 0; k < 500 && !at_rest(); ++k) {
      step_with(plant::Motor4{});
      next += milliseconds(10);
      std::this_thread::sleep_until(next);
    }
    const auto& t = world_.output().truth;
    ctx_.log.info(
        "step {}: stop requested at {:.2f} m/s: the rover {} with zero torque in {} steps, at ({:.2f}, {:.2f}) m",
        world_.output().step, v0, at_rest() ? "is at rest" : "is NOT at rest (5 s passed)", world_.output().step - from,
        t[plant::kX], t[plant::kY]);
    ctx_.status.set_mode(agents::AgentMode::MODE_STOPPED,
                         at_rest() ? "stopped: rover at rest" : "stopped: rover moving");
    ctx_.status.publish_now();
  }

  int run_realtime() {
    auto next = Clock::now() + milliseconds(10);
    while (!done()) {
      ctx_.waker.wait_until(next);
      service::Drive::Pass p(ctx_.drive);
      drain();
      const auto now = Clock::now();
      if (now < next) continue;
      plant::Motor4 u{};
      std::uint8_t mask = 0;
      for (int i = 0; i < plant::kWheels; ++i) {
        const auto si = static_cast<std::size_t>(i);
        const auto& c = cmd_[si];
        if (c.have && now - c.at <= milliseconds(a_.watchdog_ms)) {
          u[si] = c.u;
        } else {
          mask |= static_cast<std::uint8_t>(1u << i);
          ++watchdog_wheel_steps_;
        }
      }
      if (mask != watchdog_mask_) {
        ctx_.log.info("step {}: watchdog ({} ms): wheels zeroed mask {:#x} (was {:#x})", world_.output().step,
                      a_.watchdog_ms, mask, watchdog_mask_);
      }
      watchdog_mask_ = mask;
      step_with(u);
      next += milliseconds(10);
      if (now - next > milliseconds(10)) {  // fell behind by more than a period: do not catch up
        ++overruns_;
        next = now + milliseconds(10);
      }
    }
    return 0;
  }

  struct Cmd {
    double u = 0.0;
    std::uint64_t step = 0;
    Clock::time_point at{};
    bool have = false;
  };

  service::Context& ctx_;
  PlantArgs a_;
  plant::World world_;
  bus::Writer<sensors::EncoderSample> enc_w_;
  bus::Writer<sensors::GpsSample> gps_w_;
  bus::Writer<sensors::InsSample> ins_w_;
  bus::Writer<sensors::GroundTruth> truth_w_;
  bus::Writer<sensors::PlantTick> tick_w_;
  bus::Writer<mission::FaultResult> result_w_;
  bus::Reader<control::WheelCommand> cmd_r_;
  bus::Reader<mission::FaultInjection> inj_r_;
  std::array<Cmd, plant::kWheels> cmd_{};
  std::uint8_t watchdog_mask_ = 0;
  std::uint32_t run_id_ = 0;
  std::uint64_t watchdog_wheel_steps_ = 0, lockstep_timeouts_ = 0, overruns_ = 0;
  std::uint64_t late_commands_ = 0, future_commands_ = 0;  // refused by their step (drain())
  std::uint64_t refused_outputs_ = 0;  // tick / ground truth samples the writer refused (out of range)
  std::uint64_t injected_ = 0, refused_ = 0;
  std::optional<Clock::time_point> first_step_at_;
  Clock::time_point step_began_{}, next_resend_{};  // lockstep: the step in progress
  std::array<double, plant::kWheels> max_gap_ms_{};
  std::array<double, plant::kWheels> effort_sum_{};                           // sum of |applied command| per wheel
  std::array<std::uint64_t, plant::kWheels> saturated_{};                     // steps with |applied| >= 0.999
  std::unique_ptr<LatencyMeter> latency_ = std::make_unique<LatencyMeter>();  // 80 kB: not on the stack
};

Plant::Plant(service::Context& ctx, const PlantArgs& a) : impl_(std::make_unique<Impl>(ctx, a)) {}
Plant::~Plant() = default;
int Plant::run() { return impl_->run(); }

}  // namespace marc::apps
