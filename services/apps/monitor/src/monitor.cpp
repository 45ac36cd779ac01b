// marc-monitor: the monitor agent (thesis §4.3, SPEC §4): per step n, the sensor frame of n (the
// readings the plant's tick carries) and the tracking errors of the estimate (reference n -
// estimate n) go into the 7-network monitor (db4 wavelet features + FuzzyART); every 64-step window it
// publishes the fault vector {f_enc1..4, f_gps, f_ins, f_unc} (TRANSIENT_LOCAL: a restarted
// planner sees the last one). Disabled by the planner during learning (CMD_MONITOR_DISABLE).
// --state FILE: the FuzzyART networks and the calibration are saved after every window and
// restored at start, so a restarted monitor knows the default mode it had learned instead of
// learning whatever it sees first as "normal"; with them the file keeps the last fault vector
// published, which a restarted instance publishes again at once (reassert()).
#include "marc/apps/monitor.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <deque>
#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "agents_common.hpp"
#include "marc/brains/monitor.hpp"
#include "marc/plant/sensors.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/step_guard.hpp"
#include "marc/train/monitor_input.hpp"

namespace marc::apps {

namespace {

// What the monitor takes of step n: the sensor frame its tick carries, the estimate and the
// reference of the step.
struct Step {
  std::uint64_t n = UINT64_MAX;
  std::optional<plant::SensorFrame> frame;
  std::uint32_t run = 0;                    // the plant's run id (its tick's)
  bool held_est = false, held_ref = false;  // the step before's (Monitor::hold)
  std::optional<estimation::StateEstimate> est;
  std::optional<estimation::Reference> ref;
  void reset(std::uint64_t k) {
    if (n == k) return;
    *this = Step{};
    n = k;
  }
};

// The window being filled: its index and the steps it has. At namespace scope, not nested in
// Impl: clang (clang-tidy) cannot default-construct a nested struct with member initializers
// inside its enclosing class's definition (optional::emplace()).
struct Window {
  std::uint64_t index = 0;
  std::size_t have = 0;
  std::array<std::optional<brains::MonitorSample>, brains::kMonitorWindow> at{};
};

}  // namespace

class Monitor::Impl {
 public:
  Impl(service::Context& ctx, std::string state, const brains::MonitorConfig& config)
      : ctx_(ctx),
        state_(std::move(state)),
        give_up_(qos(topics::kTick.name).reliability == bus::Reliability::kReliable ? 64 : 16),
        monitor_(config),
        fv_w_(ctx.participant, std::string(topics::kFaultVector.name)),
        tick_r_(ctx.participant, std::string(topics::kTick.name), qos(topics::kTick.name), ctx.drive.hooks()),
        est_r_(ctx.participant, std::string(topics::kEstimate.name), qos(topics::kEstimate.name), ctx.drive.hooks()),
        ref_r_(ctx.participant, std::string(topics::kReference.name), qos(topics::kReference.name), ctx.drive.hooks()),
        cmd_r_(ctx.participant, std::string(topics::kAgentCommand.name), service::command_hooks(ctx)),
        cfg_r_(ctx.participant, std::string(topics::kSystemConfig.name), service::command_hooks(ctx)) {
    hold_ = qos(topics::kEstimate.name).reliability == bus::Reliability::kReliable &&
            qos(topics::kReference.name).reliability == bus::Reliability::kReliable;
    restore();
  }

  ~Impl() { ctx_.drive.stop(); }  // before the members a listener's pass uses go

  // The networks and the last output of the state file, before any pass (the constructor).
  void restore() {
    ctx_.log.info(std::string("step 0: the unmodelled network's default mode starts at ") +
                  (monitor_.config().unmodelled_from_zero ? "zero tracking error" : "the first window") +
                  (monitor_.config().calmer_is_default ? "; a calmer window is default"
                                                       : "; a calmer window is new (--thesis-unmodelled)"));
    if (!state_.empty() && std::filesystem::exists(state_)) {
      try {
        const brains::Monitor::Snapshot snap = brains::Monitor::load(state_);
        monitor_.restore(snap);
        std::size_t categories = 0;
        for (std::size_t k = 0; k < brains::kNumMonitorNetworks; ++k) {
          categories += monitor_.network(static_cast<brains::MonitorNetwork>(k)).num_categories();
        }
        ctx_.log.warn("step 0: restored the networks from {} ({} categories in all): a restart, not a new run", state_,
                      categories);
        if (snap.last_published) {
          reassert(*snap.last_published);
          // The networks have learned up to that window: its steps, and those before it, come
          // again with the writers' history (stream_kept) and are not analysed twice.
          done_ = snap.last_published->window_index * brains::kMonitorWindow;
          resumed_ = done_;
          resumed_run_ = snap.last_run;
          ctx_.log.info("step 0: resuming after step {} (window {}, the last analysed)", *done_,
                        snap.last_published->window_index);
        }
      } catch (const std::exception& e) {
        ctx_.log.error("step 0: {}: starting from the defaults", e.what());
      }
    }
  }

  int run() {
    ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "monitoring");
    // With the listener delivery a stream sample runs the pass on the vendor's listener thread
    // (no wake-up of this thread per sample: three samples a step); commands, the configuration
    // and the status stay on this thread, which a command's reader still wakes.
    ctx_.drive.start([this] {
      drain();
      return false;
    });
    while (!ctx_.stopping()) {
      bool held = false;
      {
        service::Drive::Pass p(ctx_.drive);
        pass();
        held = !fv_held_.empty();
      }
      // A fault vector held for an acknowledgement goes out within 10 ms of it.
      ctx_.waker.wait_for(std::chrono::milliseconds(held ? 10 : 200));
    }
    ctx_.drive.stop();
    for (; !fv_held_.empty(); fv_held_.pop_front()) write_fault_vector(fv_held_.front());  // not lost at a stop
    ctx_.log.info(
        "summary: steps {}, windows {}, alarms {}, steps lost on the way {}, skipped at the start {}, "
        "windows not analysed (over {} steps missing) {}, missing steps held in analysed windows {}, steps "
        "analysed with the estimate or reference of the step before (not written) {}, fault vectors held "
        "for the acknowledgement of the one before {} (written unacknowledged after 100 ms {})",
        pushed_, monitor_.windows_analysed(), alarms_, gaps_, joined_late_, kMaxMissing, windows_skipped_, held_,
        held_inputs_, fv_held_total_, fv_unacked_);
    if (pushed_ == 0) ctx_.log.warn("summary: no step analysed: {}", pending_summary());
    return 0;
  }

  // One pass of this thread: what came (a listener runs drain() alone), then the status.
  void pass() {
    drain();
    agents_common::report_acks(ctx_.status, inbox_, acks_reported_);
    ctx_.status.set_rejected(service::rejected_of(tick_r_, est_r_, ref_r_, cmd_r_, cfg_r_) + tick_guard_.refused() +
                             est_guard_.refused() + ref_guard_.refused() + inbox_.refused());
    ctx_.status.tick();
  }

 private:
  // The writers' profile (stream_kept: reliable, their last 256 steps for a late joiner), with a
  // reader history eight windows deep: the 256 steps of the history and the live ones after them
  // arrive before the first take (the state file is loaded meanwhile), and a reader as deep as
  // the writers' history dropped the oldest of them (steps of the restart's window lost).
  bus::QosProfile qos(std::string_view topic) const {
    bus::QosProfile q = service::topic_qos(ctx_.participant.qos(), topic, ctx_.opt.clock);
    if (q.history == bus::HistoryKind::kKeepLast)
      q.depth = std::max(q.depth, 8 * static_cast<int>(brains::kMonitorWindow));
    return q;
  }
  bool stale(std::uint64_t n) const { return done_ && n <= *done_; }
  // Whether step n (of the plant's run `run`, 0 when the sample does not say) is still to be
  // analysed. After a restore the steps up to the last window analysed are not, unless they are
  // of another run than that window (the state file of an earlier launch: a new run, analysed
  // from its start with the networks restored). Without the run's id (a state file of an older
  // version), a step further back than the writers' history reaches is taken for a new run.
  bool fresh(std::uint64_t n, std::uint32_t run = 0) {
    if (resumed_) {
      const bool other_run = run != 0 && resumed_run_ != 0 && run != resumed_run_;
      const bool far_back = resumed_run_ == 0 && n + history_reach() <= *resumed_;
      if (other_run || far_back) {
        ctx_.log.warn(
            "step {}: {} the saved state's last window (its step {}): a new run, analysed from its "
            "start with the networks restored",
            n,
            other_run ? fmt::format("the plant's run {:#x} is not that of", run)
                      : fmt::format("the streams are at step {}, far before", n),
            *resumed_);
        done_.reset();
        resumed_.reset();
      } else if (n > *resumed_) {
        resumed_.reset();
      }
    }
    return !stale(n);
  }
  // Steps the writers' history can bring from before a restart, and two windows of margin.
  std::uint64_t history_reach() const {
    const auto kept =
        service::topic_qos(ctx_.participant.qos(), topics::kTick.name, ctx_.opt.clock).durability_service_depth;
    return static_cast<std::uint64_t>(std::max(0, kept)) + 2 * brains::kMonitorWindow;
  }
  Step& at(std::uint64_t n) {
    Step& s = steps_[n];
    s.n = n;
    return s;
  }

  void drain() {
    flush_fault_vectors();
    // The planner's system configuration: logged only. Which sensors the estimator excludes is
    // taken from each step's estimate (sensors_in_use, in push()): the configuration arrives
    // whenever this loop happens to drain it, the estimate says at which step it took effect,
    // so a replay of the same steps isolates the same windows (brains::Monitor).
    mission::SystemConfig cfg;
    while (cfg_r_.take(cfg)) {
      ctx_.log.info("step {}: system config {} (excluded mask {:#x})", done_ ? *done_ : 0, cfg.version(),
                    cfg.excluded_mask());
    }
    agents::AgentCommand c;
    while (cmd_r_.take(c)) {
      if (agents_common::addressed_to(c, ctx_.opt.agent_id, common::Role::ROLE_MONITOR) && inbox_.accept(c)) apply(c);
    }
    sensors::PlantTick t;  // the step's sensor frame: its readings and which were sampled
    // A step far ahead of the last one analysed is refused (service::StepGuard): three forged
    // samples of one far step would complete it, give up every real pending step before it and
    // make all later real ones stale.
    while (tick_r_.take(t)) {
      const auto n = t.stamp().step();
      if (fresh(n, t.run_id()) && tick_guard_.admit(n)) {
        at(n).frame = service::sensor_frame(t);
        at(n).run = t.run_id();
      }
    }
    estimation::StateEstimate es;
    while (est_r_.take(es)) {
      const auto n = es.stamp().step();
      if (fresh(n) && est_guard_.admit(n)) at(n).est = es;
    }
    estimation::Reference r;
    while (ref_r_.take(r)) {
      const auto n = r.stamp().step();
      if (fresh(n) && ref_guard_.admit(n)) at(n).ref = r;
    }
    // Steps are pushed in order once complete. Every stream is one writer delivering in order,
    // so once a later step is complete an incomplete one will not complete any more; it is
    // given up once a step more than give_up_ newer is complete (the margin covers a writer
    // replaced by a restarted stage). Before the first step is pushed there is no margin: a
    // monitor that matched some streams later than others (a late joiner, a restart, slower
    // discovery between vendors) starts at the first step it has whole, instead of waiting
    // give_up_ steps for a step whose samples were written before it matched.
    for (;;) {
      while (!steps_.empty() && stale(steps_.begin()->first)) steps_.erase(steps_.begin());
      if (steps_.empty()) break;
      Step& next = steps_.begin()->second;  // the oldest pending step
      if (!ready(next)) hold(next);
      if (ready(next)) {
        if (!done_ && next.n > 0) {
          ctx_.log.info("step {}: joined: first whole step{}", next.n,
                        joined_late_ ? fmt::format(" ({} earlier steps were partly published before this "
                                                   "monitor matched their writers: skipped)",
                                                   joined_late_)
                                     : std::string());
        }
        if (done_ && next.n != *done_ + 1) gap(next.n);
        push(next);
        continue;
      }
      bool later_complete = false;
      for (auto it = steps_.upper_bound(done_ ? next.n + give_up_ : next.n); it != steps_.end() && !later_complete;
           ++it) {
        later_complete = ready(it->second);
      }
      if (!later_complete) break;
      if (done_) {
        gap(next.n + 1, &next);  // next never completes: skip it
        done_ = next.n;
      } else {
        ++joined_late_;  // before the first push: not a loss, a late start
      }
      steps_.erase(steps_.begin());
    }
  }

  // What the oldest pending step still lacks (logged at the end of a run that pushed nothing).
  std::string pending_summary() const {
    if (steps_.empty()) return "nothing received";
    const Step& s = steps_.begin()->second;
    return fmt::format("{} steps pending, the oldest (step {}) lacks {}", steps_.size(), s.n, lacks(s));
  }
  static std::string lacks(const Step& s) {
    std::string out;
    const auto add = [&](const char* what) { out += (out.empty() ? "" : ", ") + std::string(what); };
    if (!s.frame) add("plant tick");
    if (!s.est) add("estimate");
    if (!s.ref) add("reference");
    return out.empty() ? std::string("nothing") : out;
  }

  bool ready(const Step& s) const { return s.frame && s.est && s.ref; }

  // A step whose sensor frame came but whose estimate (or reference) never will — the stage
  // that writes it skipped the step (the estimator did not get that tick, the navigator that
  // estimate: under 20 % loss between the hosts the estimator skips ~20 % of the steps and the
  // navigator ~36 %), and a later one of that stream is here (each stream is one writer, in
  // order) — takes the last step's estimate (reference), as the controllers do. Not before a
  // first step was pushed (nothing to hold), and only on the monitor's reliable streams
  // (stream_kept), where a later sample means this one was never written, not lost on the way.
  // At most kMaxHeld steps in a row per stream: a longer hole is a stage that was gone (a
  // restart), whose steps are not made up (given up as before).
  void hold(Step& s) {
    if (!hold_ || !s.frame || !done_ || *done_ + 1 != s.n || !last_est_ || !last_ref_) return;
    const bool est_never = !s.est && est_guard_.newest && *est_guard_.newest > s.n && est_held_ < kMaxHeld;
    const bool ref_never = !s.ref && ref_guard_.newest && *ref_guard_.newest > s.n && ref_held_ < kMaxHeld;
    if ((!s.est && !est_never) || (!s.ref && !ref_never)) return;
    if (est_never) s.est = *last_est_;
    if (ref_never) s.ref = *last_ref_;
    s.held_est = est_never;
    s.held_ref = ref_never;
    ++held_inputs_;
  }

  // Steps done+1 .. upto-1 are skipped; `last` is upto-1's pending step if there is one (what
  // it lacked is logged; the text is made only for the lines logged).
  void gap(std::uint64_t upto, const Step* last = nullptr) {
    const std::uint64_t from = done_ ? *done_ + 1 : 1;
    if (upto <= from) return;
    gaps_ += upto - from;
    if (gap_logs_ < 10) {
      ++gap_logs_;
      ctx_.log.warn(
          "step {}: steps {}..{} never complete here (lost on the way; the last lacks {}): skipped ({} in "
          "all)",
          upto, from, upto - 1, last ? lacks(*last) : std::string("everything"), gaps_);
    }
  }

  void push(Step& s) {
    if (s.n == 0) {  // the initial state: nothing sampled yet (in-process runs start at step 1)
      done_ = 0;
      return;
    }
    const double e_v = s.ref->v_ref() - s.est->vx();
    const double e_w = s.ref->omega_ref() - s.est->omega();
    last_ = train::monitor_input(*s.frame, e_v, e_w, s.ref->v_ref() == 0.0 && s.ref->omega_ref() == 0.0, last_);
    // A window with an unhandled sensor fault, or in which the estimator's configuration
    // changed, keeps the unmodelled network out (brains::Monitor).
    const auto excluded = static_cast<std::uint8_t>(~s.est->sensors_in_use() & 0x3fu);
    if (excluded != excluded_) {
      ctx_.log.info("step {}: estimator excludes mask {:#x} (the estimate's sensors in use {:#x})", s.n, excluded,
                    s.est->sensors_in_use());
      excluded_ = excluded;
      monitor_.on_reconfigured(excluded);
    }
    done_ = s.n;
    run_ = s.run;
    last_est_ = s.est;
    last_ref_ = s.ref;
    est_held_ = s.held_est ? est_held_ + 1 : 0;
    ref_held_ = s.held_ref ? ref_held_ + 1 : 0;
    ctx_.status.set_step(s.n);
    ++pushed_;
    if (!monitor_.enabled()) {  // disabled during learning: nothing is gathered
      window_.reset();
      return;
    }
    // Windows are steps 64(w-1)+1 .. 64w, whenever this monitor started: a restarted monitor,
    // a replay into a fresh one and the original analyse the same windows, under the same
    // index. A window is analysed when its last step came, or when a step of a later one did.
    const std::uint64_t w = (s.n - 1) / brains::kMonitorWindow + 1;
    if (window_ && window_->index != w) close_window();
    if (!window_) {
      window_.emplace();
      window_->index = w;
    }
    auto& slot = window_->at[(s.n - 1) % brains::kMonitorWindow];
    if (!slot) ++window_->have;
    slot = last_;
    if ((s.n - 1) % brains::kMonitorWindow == brains::kMonitorWindow - 1) close_window();
  }

  // The window gathered so far goes to the networks if at most kMaxMissing of its steps are
  // missing (each takes the sample of the step before it, a leading one the first present):
  // a window of scattered samples — a late start mid-window, heavy loss on the network — is
  // not the signal the networks learned, and analysing it raised false sensor alarms (20 %
  // frame loss: windows of whole steps only spanned ~500 steps, and the networks flagged enc1,
  // enc2 and enc4 once the loss stopped). Such a window is not analysed and is counted: the
  // system runs without fault detection while it lasts, and the status says so.
  void close_window() {
    Window& win = *window_;
    const std::size_t missing = brains::kMonitorWindow - win.have;
    if (missing > kMaxMissing) {
      ++windows_skipped_;
      if (windows_skipped_ <= 10 || windows_skipped_ % 50 == 0) {
        ctx_.log.warn("step {}: window {} not analysed: {} of its {} steps missing ({} windows so far)",
                      win.index * brains::kMonitorWindow, win.index, missing, brains::kMonitorWindow, windows_skipped_);
      }
      ctx_.status.set_mode(ctx_.status.current().mode(), "window " + std::to_string(win.index) + " not analysed: " +
                                                             std::to_string(missing) + " steps missing");
      window_.reset();
      return;
    }
    held_ += missing;
    const brains::MonitorSample* prev = nullptr;
    for (const auto& x : win.at) {
      if (x) {
        prev = &*x;
        break;
      }
    }
    bool analysed = false;
    for (auto& x : win.at) {
      if (!x) x = *prev;
      prev = &*x;
      analysed = monitor_.push(*x);
    }
    const std::uint64_t index = win.index;  // (win dies with the reset)
    const std::uint64_t end = index * brains::kMonitorWindow;
    window_.reset();
    if (!analysed) return;
    const brains::FaultVector& f = monitor_.last();
    const auto unc = monitor_.last_input(brains::MonitorNetwork::kUnc);
    ctx_.log.debug("step {}: window {}: a_v {:.4f} a_omega {:.4f}{}", end, index, unc[0], unc[1],
                   monitor_.last_without_task() ? " (no task: at rest, or standstill before the default mode)" : "");
    const monitor::FaultVector out = publish(index, f);
    const auto& st = out.status();
    if (!state_.empty()) {
      std::string why;
      brains::Monitor::Snapshot snap = monitor_.snapshot();
      snap.last_published = f;
      snap.last_published->window_index = index;
      snap.last_run = run_;
      if (!brains::Monitor::save(snap, state_, &why) && !state_warned_) {
        state_warned_ = true;
        ctx_.log.error("step {}: state not saved: {}", end, why);
      }
    }
    if (!f.all_default()) {
      ++alarms_;
      std::string which;
      for (std::size_t k = 0; k < st.size(); ++k) {
        if (st[k] != 1) which += (which.empty() ? "" : ", ") + service::network_name(k);
      }
      ctx_.log.warn("step {}: window {}: fault vector [{}] — {}{}", end, out.window(), fmt::join(st, " "), which,
                    monitor_.last_isolated() ? " (sensor fault being handled: unmodelled network held)" : "");
    }
  }

  // The fault vector the killed instance published last, published again by this one: that
  // TRANSIENT_LOCAL sample died with its writer, so without this a planner (re)started now would
  // see no fault vector until this monitor's first whole window (up to two windows away: the
  // window of the restart misses the steps of the outage and is not analysed). The planner
  // takes a window once (by its number), so one that already had it ignores this.
  void reassert(const brains::FaultVector& v) {
    const monitor::FaultVector out = publish(v.window_index, v);
    ctx_.log.warn("step 0: re-published the restored output of window {} ([{}]): the killed instance's last",
                  v.window_index, fmt::join(out.status(), " "));
  }

  // Window w (steps 64(w-1)+1 .. 64w) on the fault vector topic, stamped with its last step.
  monitor::FaultVector publish(std::uint64_t window, const brains::FaultVector& f) {
    monitor::FaultVector out;
    out.stamp(service::stamp_of(window * brains::kMonitorWindow));
    out.window(static_cast<std::uint32_t>(window));
    std::array<std::int32_t, 7> st{};
    for (std::size_t k = 0; k < st.size(); ++k) st[k] = f.f[k];
    out.status(st);
    out.enabled(monitor_.enabled());
    send(out);
    return out;
  }

  // The writer keeps one window (a late joiner gets the current one only), reliable: a window no
  // reader has acknowledged yet — lost on the way, or a reader still fetching the writer's
  // history just after matching — is replaced by the next one and never reaches it. Seen: the
  // window published 20 ms after a restart's re-published one, lost to the chaos observer under
  // 10 % loss ("1 window(s) lost"). So a window is held while the one before is unacknowledged,
  // and written once it is (checked at every pass, never waited for: a pass runs on the
  // participant's receive thread, which is also the one that takes the acknowledgements — a
  // bounded wait there always ran out and stalled the lockstep monitor), or after 100 ms (a
  // reader that died). 640 ms apart in real time, a window's predecessor has long been acked.
  void send(const monitor::FaultVector& out) {
    if (fv_held_.empty() && fv_w_.wait_for_acks(bus::Duration(0))) {  // (nothing written yet: acked)
      write_fault_vector(out);
      return;
    }
    if (fv_held_.empty()) fv_head_since_ = std::chrono::steady_clock::now();
    fv_held_.push_back(out);
    ++fv_held_total_;
  }
  void flush_fault_vectors() {
    while (!fv_held_.empty()) {
      const bool acked = fv_w_.wait_for_acks(bus::Duration(0));
      if (!acked && std::chrono::steady_clock::now() - fv_head_since_ < std::chrono::milliseconds(100)) return;
      if (!acked) ++fv_unacked_;
      write_fault_vector(fv_held_.front());
      fv_held_.pop_front();
      fv_head_since_ = std::chrono::steady_clock::now();
    }
  }
  void write_fault_vector(const monitor::FaultVector& out) {
    if (!fv_w_.write(out)) ctx_.log.error("window {}: fault vector refused (not published)", out.window());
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
  std::string state_;
  // Steps: a window (64) when the streams come reliably (the writers' kept history, or
  // lockstep), where a step that is late is a repair on the way; 16 when they come best effort.
  std::uint64_t give_up_ = 16;
  bool state_warned_ = false;
  std::deque<monitor::FaultVector> fv_held_;             // waiting for the one before's acknowledgement
  std::chrono::steady_clock::time_point fv_head_since_;  // when the first held one became first
  std::uint64_t fv_held_total_ = 0, fv_unacked_ = 0;
  static constexpr std::size_t kMaxMissing = 6;  // steps of a window that may be missing (~10 %)
  std::optional<Window> window_;
  brains::Monitor monitor_;
  bus::Writer<monitor::FaultVector> fv_w_;
  bus::Reader<sensors::PlantTick> tick_r_;
  bus::Reader<estimation::StateEstimate> est_r_;
  bus::Reader<estimation::Reference> ref_r_;
  bus::Reader<agents::AgentCommand> cmd_r_;
  bus::Reader<mission::SystemConfig> cfg_r_;
  std::map<std::uint64_t, Step> steps_;  // pending steps (not pushed yet), in order
  std::optional<std::uint64_t> done_;
  std::optional<std::uint64_t> resumed_;               // done_ as restored, until a later step comes
  std::uint32_t resumed_run_ = 0;                      // the run of the restored window (0: unknown)
  std::uint32_t run_ = 0;                              // the run of the last step analysed
  bool hold_ = false;                                  // hold() on: the streams come reliably
  std::optional<estimation::StateEstimate> last_est_;  // of the last step pushed
  std::optional<estimation::Reference> last_ref_;
  std::uint64_t held_inputs_ = 0;                // steps analysed with the estimate or reference of the step before
  std::uint64_t est_held_ = 0, ref_held_ = 0;    // steps held in a row up to the last pushed, per stream
  static constexpr std::uint64_t kMaxHeld = 16;  // 160 ms in real time
  brains::MonitorSample last_{};
  agents_common::CommandInbox inbox_;
  std::uint64_t acks_reported_ = 0;  // CommandInbox::accepted() last put in the status
  // Per stream: the guard against the newest step the stream brought (the steps analysed move
  // only once a step is whole).
  struct StreamGuard {
    service::StepGuard guard;
    std::optional<std::uint64_t> newest;
    bool admit(std::uint64_t n) {
      if (!guard.admit(newest, n)) return false;
      if (!newest || n > *newest) newest = n;
      return true;
    }
    std::uint64_t refused() const { return guard.refused(); }
  };
  StreamGuard tick_guard_, est_guard_, ref_guard_;
  std::uint64_t pushed_ = 0, alarms_ = 0, gaps_ = 0, joined_late_ = 0, windows_skipped_ = 0, held_ = 0;
  int gap_logs_ = 0;
  std::uint8_t excluded_ = 0;
};

Monitor::Monitor(service::Context& ctx, std::string state, const brains::MonitorConfig& config)
    : impl_(std::make_unique<Impl>(ctx, std::move(state), config)) {}
Monitor::~Monitor() = default;
int Monitor::run() { return impl_->run(); }
void Monitor::pass() { impl_->pass(); }

}  // namespace marc::apps
