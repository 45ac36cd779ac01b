// marc-planner: the planner agent (thesis §4.2, SPEC §1): the reactive rule table of
// brains::decide over DDS. Fault vectors, agent statuses (g1) and learned controllers in;
// agent commands (sequence-numbered, retried until acknowledged through the agents' status),
// the estimator's system config (R per module: M_r), the active controller and the controller
// memory (M_s, TRANSIENT_LOCAL keyed by id) out. Memories persist in SQLite (WAL): a restarted
// planner comes back with what it had stored.
#include "marc/apps/planner.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <deque>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "agents_common.hpp"
#include "marc/base/utc.hpp"
#include "marc/brains/memory_store.hpp"
#include "marc/brains/monitor.hpp"
#include "marc/brains/planner.hpp"
#include "marc/brains/planner_ft.hpp"
#include "marc/brains/write_ahead.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/step_guard.hpp"
#include "marc/train/controller_check.hpp"

using Clock = std::chrono::steady_clock;

namespace marc::apps {

class Planner::Impl {
 public:
  Impl(service::Context& ctx, const PlannerArgs& a)
      : ctx_(ctx),
        a_(a),
        strength_(
            a.strength > 0
                ? a.strength
                : ctx.participant.qos().profile_for_topic(std::string(topics::kSystemConfig.name)).ownership_strength),
        hold_(ctx.opt.clock == service::ClockMode::kRealtime ? a.alarm_hold_ms : 0),
        loss_hold_(std::chrono::milliseconds(a.loss_hold_ms)),
        launch_(std::getenv("MARC_LAUNCH_ID") ? std::getenv("MARC_LAUNCH_ID") : ""),
        // Command sequence numbers go on from the last instance's: a restarted or standby planner
        // starts from the clock (microseconds), above anything an earlier instance sent, so
        // the agents' per-issuer inbox does not take its commands for old ones.
        seq_(static_cast<std::uint64_t>(
            std::chrono::duration_cast<std::chrono::microseconds>(std::chrono::system_clock::now().time_since_epoch())
                .count())),
        store_(a.memory),
        cmd_w_(ctx.participant, std::string(topics::kAgentCommand.name)),
        config_w_(ctx.participant, std::string(topics::kSystemConfig.name), owned(topics::kSystemConfig.name)),
        active_w_(ctx.participant, std::string(topics::kActiveController.name), owned(topics::kActiveController.name)),
        memory_w_(ctx.participant, std::string(topics::kControllerMemory.name), owned(topics::kControllerMemory.name)),
        config_r_(ctx.participant, std::string(topics::kSystemConfig.name), service::command_hooks(ctx)),
        active_r_(ctx.participant, std::string(topics::kActiveController.name), service::command_hooks(ctx)),
        memory_r_(ctx.participant, std::string(topics::kControllerMemory.name), service::command_hooks(ctx)),
        fv_r_(ctx.participant, std::string(topics::kFaultVector.name), service::command_hooks(ctx)),
        status_r_(ctx.participant, std::string(topics::kAgentStatus.name),
                  {&ctx.waker, [this](const bus::Event& e) { on_status_event(e); }}),
        learned_r_(ctx.participant, std::string(topics::kLearnedController.name), service::command_hooks(ctx)),
        command_r_(ctx.participant, std::string(topics::kAgentCommand.name), service::command_hooks(ctx)),
        commands_(std::chrono::milliseconds(a.retry_ms), a.retries) {
    // Real time: the wheel commands as the plant gets them, evidence that a side still has torque
    // when its agents' status leases lapse (brains::LossHold::due). Taken on the listener thread,
    // only the time of the last one per wheel is kept; the planner's loop is not woken. Not in
    // lockstep: there every sample is a datagram per step more (docs/benchmarks.md).
    if (ctx.opt.clock == service::ClockMode::kRealtime) {
      wheel_r_.emplace(ctx.participant, std::string(topics::kWheelCommand.name),
                       service::reader_qos(ctx.participant.qos(), topics::kWheelCommand.name, ctx.opt.clock),
                       service::command_hooks(ctx, bus::ReaderHooks{}),
                       [this](const control::WheelCommand& c, const bus::SampleInfo&) {
                         const auto k = static_cast<std::size_t>(c.wheel()) - 1;  // 1..4 at the edge
                         if (k < wheel_at_.size()) {
                           wheel_at_[k].store(Clock::now().time_since_epoch().count(), std::memory_order_relaxed);
                         }
                       });
    }
  }

  int run() {
    ctx_.status.set_strength(static_cast<std::uint32_t>(strength_));
    started_ = Clock::now();
    // How the last run on this memory ended (a launcher killed mid-mission leaves it here).
    if (const auto last = store_.stops(1); !last.empty()) {
      const auto& l = last.back();
      ctx_.log.info("step 0: the last stop on record: {} (launch {}), step {}, mode {}: {}", l.time,
                    l.launch.empty() ? "-" : l.launch, l.step, l.mode, l.cause);
    }
    if (a_.peer.empty()) {
      take_over("");
    } else {
      ctx_.status.set_mode(agents::AgentMode::MODE_STANDBY, "standby of " + a_.peer + " (deciding)");
      ctx_.log.info("step 0: hot standby pair with {} (strength {}): passive until the role is settled", a_.peer,
                    strength_);
    }
    while (!ctx_.stopping()) {
      pass();
      ctx_.waker.wait_until(wake_);
    }
    record_stop();
    return 0;
  }

  // The stop on record (issue 23 §4): when, where, in which mode, and why — a signal, and whether
  // the launcher that started this planner is gone (its parent-death signal is a SIGTERM too).
  void record_stop() {
    brains::StopRecord r;
    r.time = marc::utc_now();
    r.launch = launch_;
    r.step = step();
    r.mode = active_ ? std::string(brains::to_string(planner_.state().mode)) : std::string("standby");
    const int sig = service::StopSignal::signal_number();
    r.cause = sig != 0 ? "signal " + std::to_string(sig) + " (" + ::strsignal(sig) + ")" : std::string("stopped");
    if (const pid_t parent = ::getppid(); parent != parent_) {
      r.cause += "; its launcher is gone (parent " + std::to_string(parent_) + " -> " + std::to_string(parent) + ")";
    }
    if (const auto st = store_.record_stop(r); !st) {
      ctx_.log.error("step {}: {}", step(), st.message);
    } else {
      ctx_.log.info("step {}: stop recorded in {}: mode {}, {}", step(), a_.memory, r.mode, r.cause);
    }
  }

  // One pass: what came on every reader, the leases, the holds, the standby arbitration and the
  // retries due; sets wake_, when the next one is due at the latest.
  void pass() {
    // A planner that ran far later than it meant to (starved of the CPU, stopped) sees every
    // lease it watches expire at once: said in the log, as the cause of what follows.
    if (const auto late = Clock::now() - wake_; wake_ != Clock::time_point{} && late > std::chrono::milliseconds(200)) {
      const auto until = Clock::now() + late + std::chrono::milliseconds(500);
      loss_hold_.stretch(until);
      ctx_.log.warn(
          "step {}: this planner ran {} ms late (starved of the CPU or stopped): the leases it watches "
          "may all expire at once; a loss of a side is held {} ms",
          step(), std::chrono::duration_cast<std::chrono::milliseconds>(late).count(),
          std::chrono::duration_cast<std::chrono::milliseconds>(until - Clock::now()).count());
    }
    monitor::FaultVector f;
    bus::SampleInfo fi;
    while (fv_r_.take(f, &fi)) {
      if (!fi.valid_data || !active_) continue;
      const bool alarm = std::any_of(f.status().begin(), f.status().end(), [](std::int32_t v) { return v != 1; });
      if (hold_.count() > 0 && (alarm || !held_fv_.empty())) {
        held_fv_.push_back({f, Clock::now() + hold_});  // in order behind a held alarm
      } else {
        on_fault_vector(f);
      }
    }
    agents::AgentStatus s;
    bus::SampleInfo si;
    while (status_r_.take(s, &si)) {
      if (!si.valid_data) continue;
      // The step from statuses: no one source moves it (service::StepQuorum, issue 23 §2).
      if (!steps_.offer(s.agent_id().c_str(), s.stamp().step()) && service::worth_logging(steps_.refused())) {
        ctx_.log.warn(
            "step {}: status of {} stamped step {}, more than {} ahead of every other agent: its step "
            "is not taken ({} so far)",
            step(), s.agent_id().to_string(), s.stamp().step(), service::StepGuard::kDefaultMaxJump, steps_.refused());
      }
      note_writer(s, si.writer);
      if (std::string(s.agent_id()) == a_.peer) {
        peer_ = s;
        peer_seen_ = true;
      }
      if (active_) on_status(s);
    }
    check_liveliness();
    std::vector<brains::LossHold::Held> held_again;
    for (auto& h : loss_hold_.due(Clock::now(), wheels_driven(), &held_again)) {
      ctx_.log.warn("step {}: {} still lost after the loss hold ({} ms): the rules see it now", step(), h.loss.name,
                    std::chrono::duration_cast<std::chrono::milliseconds>(h.due - h.since).count());
      handle(h.loss, h.loss.name + " lost");
    }
    for (const auto& h : held_again) {
      ctx_.log.warn(
          "step {}: {} still lost after the loss hold, but its side is still driven (wheel commands at "
          "the plant in the last {} ms: a hot standby, or an agent whose status lease lapsed): not a "
          "side without torque; held until the agent is back or the side is not driven",
          step(), h.loss.name, kDrivenMs);
    }
    while (!held_fv_.empty() && held_fv_.front().due <= Clock::now()) {
      const auto h = held_fv_.front();
      held_fv_.pop_front();
      if (active_) on_fault_vector(h.f);
    }
    mirror();
    if (!a_.peer.empty()) arbitrate();
    control::Controller c;
    while (learned_r_.take(c)) {
      if (active_) on_learned(c);
    }
    agents::AgentCommand cmd;
    while (command_r_.take(cmd)) {
      if (active_) on_operator(cmd);
    }
    if (active_) retry();
    agents_common::report_acks(ctx_.status, inbox_, acks_reported_);
    ctx_.status.set_rejected(service::rejected_of(fv_r_, status_r_, learned_r_, command_r_) + inbox_.refused() +
                             implausible_ + unstamped_ + window_guard_.refused() + steps_.refused());
    ctx_.status.tick();
    wake_ = Clock::now() + std::chrono::milliseconds(std::max(50, a_.retry_ms / 2));
    if (!held_fv_.empty()) wake_ = std::min(wake_, held_fv_.front().due);
    if (const auto due = loss_hold_.next_due()) wake_ = std::min(wake_, *due);
  }

 private:
  // ---- hot standby ------------------------------------------------------------------------
  bus::QosProfile owned(std::string_view topic) const {
    auto q = ctx_.participant.qos().profile_for_topic(std::string(topic));
    if (a_.strength > 0) q.ownership_strength = a_.strength;
    return q;
  }

  // A version counter: 0 is "none yet".
  static std::optional<std::uint64_t> known(std::uint64_t v) {
    return v ? std::optional<std::uint64_t>(v) : std::nullopt;
  }

  // Passive: what the active instance publishes goes into this one's own memory (M_s and M_r in
  // its SQLite file), so that it takes over with the same state, on any host.
  void mirror() {
    mission::SystemConfig cfg;
    bus::SampleInfo i;
    while (config_r_.take(cfg, &i)) {
      if (!i.valid_data || active_ || cfg.version() <= mirrored_config_) continue;
      if (!agents_common::plausible_successor(known(mirrored_config_), cfg.version(), agents_common::kMaxVersionJump)) {
        ++implausible_;  // a version 2^32-1 would latch (and wrap this planner's next one to 0)
        continue;
      }
      mirrored_config_ = cfg.version();
      config_version_ = std::max(config_version_, cfg.version());
      brains::ResourceMemory r = store_.load_resources();
      for (std::size_t k = 0; k < r.r.size(); ++k) {
        r.r[k] = cfg.r()[k];
        r.excluded[k] = (cfg.excluded_mask() >> k) & 1u;
      }
      if (auto st = store_.save_resources(r); !st.ok) {
        ctx_.log.error("step {}: mirrored M_r not saved: {}", step(), st.message);
      } else {
        ctx_.log.info("step {}: mirrored system config {} (excluded mask {:#x})", step(), cfg.version(),
                      cfg.excluded_mask());
      }
    }
    control::Controller m;
    while (memory_r_.take(m, &i)) {
      if (!i.valid_data || active_) continue;
      const std::string id = std::to_string(m.id());
      if (store_.get_controller(id)) continue;
      try {
        auto c = agents_common::from_idl(m);
        c.id = id;
        if (auto st = store_.put_controller(c); !st.ok) throw std::runtime_error(st.message);
        ctx_.log.info("step {}: mirrored controller {} into M_s", step(), id);
      } catch (const std::exception& e) {
        ctx_.log.error("step {}: controller {} not mirrored: {}", step(), id, e.what());
      }
    }
    control::ActiveController ac;
    while (active_r_.take(ac, &i)) {
      if (!i.valid_data || active_) continue;
      if (!agents_common::plausible_successor(known(active_version_), ac.version(), agents_common::kMaxVersionJump)) {
        ++implausible_;
        continue;
      }
      active_version_ = std::max(active_version_, ac.version());
    }
  }

  // The role goes to the strongest live instance: a passive one takes over when its peer is
  // lost (liveliness), stands by with less strength, or never showed up within the grace; an
  // active one steps down when a stronger peer is active (the primary taking the role back).
  void arbitrate() {
    using Mode = brains::PeerView::Mode;
    brains::PeerView pv;
    pv.seen = peer_seen_;
    pv.lost = liveness_.is_lost(a_.peer);
    const auto pm = peer_.mode();
    pv.mode = pm == agents::AgentMode::MODE_STANDBY    ? Mode::kStandby
              : pm == agents::AgentMode::MODE_STARTING ? Mode::kStarting
              : pm == agents::AgentMode::MODE_LEARNING ? Mode::kLearning
                                                       : Mode::kActive;
    pv.strength = static_cast<int>(peer_.ownership_strength());
    const auto since = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - started_);
    const auto d = brains::arbitrate(
        active_, strength_, pv, [this] { return in_sync(); }, since, std::chrono::milliseconds(a_.grace_ms), a_.peer);
    if (d.kind == brains::StandbyDecision::Kind::kTakeOver) take_over(d.why, d.from_peer);
    if (d.kind == brains::StandbyDecision::Kind::kStepDown) step_down(d.why);
  }

  // Mirrored what the active peer announces: its config version and its active controller.
  bool in_sync() {
    if (mirrored_config_ < peer_.config_version()) return false;
    const auto id = peer_.active_controller_id();
    return id == 0 || store_.get_controller(std::to_string(id)).has_value();
  }

  // from_peer: the role is taken from a peer that was active (taken back, or the peer is lost),
  // whose mode (its last status), not this instance's stored one, is the system's.
  void take_over(const std::string& why, bool from_peer = false) {
    active_ = true;
    if (!why.empty()) ctx_.log.warn("step {}: active: {}", step(), why);
    boot(from_peer);
  }

  void step_down(const std::string& why) {
    active_ = false;
    commands_.clear();
    mirrored_config_ = 0;
    ctx_.status.set_mode(agents::AgentMode::MODE_STANDBY, "standby of " + a_.peer);
    ctx_.log.warn("step {}: standing by: {}", step(), why);
  }

  // The controllers of M_s whose id is a wire id (a number: this planner numbers what it
  // stores); a row edited by hand to another id is left out, said once, and stays in the file.
  std::vector<brains::ControllerSummary> numbered(std::vector<brains::ControllerSummary> all) const {
    std::vector<brains::ControllerSummary> out;
    for (auto& c : all) {
      if (agents_common::wire_id(c.id)) {
        out.push_back(std::move(c));
      } else {
        ctx_.log.error(
            "step 0: memory {}: controller id '{}' is not a number (1..4294967295): left out of M_s; "
            "give it a free number or delete it",
            a_.memory, c.id);
      }
    }
    return out;
  }
  static std::uint32_t id_number(const std::string& id) { return agents_common::wire_id(id).value_or(0u); }

  void boot(bool from_peer = false) {
    brains::PlannerState st;
    st.resources = store_.load_resources();
    st.max_learning_attempts = a_.max_learning_attempts;
    st.max_relearns = a_.max_relearns;
    st.solutions = numbered(store_.list_controllers());
    if (st.solutions.empty() && !a_.controller_file.empty()) {
      brains::Controller c = brains::load_controller_file(a_.controller_file);
      // It drives only once it has passed the simulated test (issue 23 §2): a file that fails it
      // is a configuration error (the next start fails the same way).
      if (const auto chk = simulated_test(c); !chk.passed) {
        throw bus::ConfigError(a_.controller_file + ": " + chk.message);
      }
      c.provenance.notes = "marc train " + c.id;
      c.id = "1";
      if (auto r = store_.put_controller(c); !r.ok) throw std::runtime_error("memory: " + r.message);
      st.solutions = numbered(store_.list_controllers());
      ctx_.log.info("step 0: M_s was empty: stored controller 1 from {}", a_.controller_file);
    }
    planner_ = brains::Planner(st);
    ctx_.log.info("step {}: memory {} (revision {}): {} controller(s), excluded sensors mask {:#x}", step(), a_.memory,
                  store_.revision(), st.solutions.size(), excluded_mask());
    for (const auto& s : st.solutions) publish_controller(s.id);
    publish_config();
    ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "planning");
    std::optional<brains::ModeRecord> rec;
    if (from_peer) rec = peer_mode();
    // A peer lost in the middle of its learning session: its order is not known here (see
    // docs/fault-tolerance.md, "Not built"), and this instance's own record is older: a start.
    if (!rec && !(from_peer && peer_.mode() == agents::AgentMode::MODE_LEARNING)) rec = stored_mode();
    if (!rec) {
      handle(brains::StartTask{}, "start");
      return;
    }
    saved_mode_ = *rec;
    saved_mode_.launch = launch_;
    if (rec->mode == brains::PlannerMode::kLearning && rec->order_seq != 0) resume_order_ = *rec;
    handle(brains::Resume{*rec}, from_peer ? "the mode of " + a_.peer : "resume after a restart");
    resume_order_.reset();
  }

  // The mode record of M_r's file, if this boot is a restart that resumes it (PlannerArgs::resume).
  std::optional<brains::ModeRecord> stored_mode() {
    std::optional<brains::ModeRecord> rec;
    try {
      rec = store_.load_mode();
    } catch (const std::exception& e) {
      ctx_.log.error("step {}: {}: the stored mode is not resumed", step(), e.what());
      return std::nullopt;
    }
    if (!rec) return std::nullopt;
    const std::string what =
        std::string("stored mode ") + brains::to_string(rec->mode) + " (launch '" + rec->launch + "')";
    if (a_.resume == "never" || (a_.resume == "auto" && (rec->launch.empty() || rec->launch != launch_))) {
      ctx_.log.info("step {}: {} not resumed: {}", step(), what,
                    a_.resume == "never"
                        ? std::string("--resume never")
                        : "this is launch '" + launch_ + "', a new mission (--resume always resumes it)");
      return std::nullopt;
    }
    ctx_.log.info(
        "step {}: {} resumed: a restart{}", step(), what,
        rec->mode == brains::PlannerMode::kLearning && rec->order_seq != 0
            ? ", learning order " + std::to_string(rec->order_seq) + " of step " + std::to_string(rec->order_step)
            : std::string());
    return rec;
  }

  // The mode of the peer this instance takes the role from, as its last status said: running
  // with its controller, or shut down (nothing for a peer that was passive, or learning:
  // arbitrate() does not take the role back from a learning peer).
  std::optional<brains::ModeRecord> peer_mode() const {
    brains::ModeRecord r;
    switch (peer_.mode()) {
      case agents::AgentMode::MODE_SHUTDOWN:
        r.mode = brains::PlannerMode::kShutdown;
        break;
      case agents::AgentMode::MODE_RUNNING:
        r.mode = brains::PlannerMode::kRunning;
        break;
      default:
        return std::nullopt;
    }
    if (peer_.active_controller_id() != 0) {
      r.active_controller = std::to_string(peer_.active_controller_id());
      for (const auto& c : planner_.state().solutions) {
        if (c.id == r.active_controller) r.faults = c.fault_signature;
      }
    }
    return r;
  }

  std::uint8_t excluded_mask() const {
    std::uint8_t m = 0;
    const auto& r = planner_.state().resources;
    for (std::size_t i = 0; i < r.excluded.size(); ++i) {
      if (r.excluded[i]) m |= static_cast<std::uint8_t>(1u << i);
    }
    return m;
  }

  void publish_config() {
    mission::SystemConfig c;
    c.stamp(service::stamp_of(step()));
    c.version(++config_version_);
    std::array<double, 6> r{};
    for (std::size_t i = 0; i < r.size(); ++i) r[i] = planner_.state().resources.r[i];
    c.r(r);
    c.excluded_mask(excluded_mask());
    if (!config_w_.write(c)) ctx_.log.error("step {}: system config {} refused, not published", step(), c.version());
    ctx_.status.set_config_version(c.version());
  }

  void publish_controller(const std::string& id) {
    const auto c = store_.get_controller(id);
    if (!c) return;
    if (!memory_w_.write(agents_common::to_idl(*c, id_number(id)))) {
      ctx_.log.error("step {}: controller {} of M_s refused, not published", step(), id);
    }
  }

  // "control.1".."control.4" -> 0..3; anything else (a standby, another id) -> -1.
  brains::LossHold::Driven wheels_driven() const {
    brains::LossHold::Driven d{};
    const auto now = Clock::now();
    for (std::size_t k = 0; k < d.size(); ++k) {
      const Clock::rep at = wheel_at_[k].load(std::memory_order_relaxed);
      d[k] = at != 0 && now - Clock::time_point(Clock::duration(at)) < std::chrono::milliseconds(kDrivenMs);
    }
    return d;
  }

  // ---- failure detector: the liveliness of every agent's status writer (lease in qos/) ----
  // Called on the vendor's listener thread: only queue.
  void on_status_event(const bus::Event& e) {
    if (e.kind != bus::EventKind::kLivelinessChanged || e.change == 0) return;
    std::lock_guard<std::mutex> lk(events_mu_);
    events_.push_back(e);
  }

  // A status sample names its writer: the agent it stands for (a restarted agent has a new one).
  void note_writer(const agents::AgentStatus& s, const bus::Guid& g) {
    const std::string id(s.agent_id());
    if (id == ctx_.opt.agent_id) return;
    const auto e = liveness_.sample(id, s.role(), g, s.pid());
    if (!e) return;
    if (e->change == Liveness::Change::kBack) {
      ctx_.log.info("step {}: {} back: {}", step(), id, e->how);
      liveness(id, s.role(), true);
    } else {
      // Restarted faster than the lease: the old instance was not declared lost yet (its
      // expiry comes later and is ignored). An outage all the same.
      ctx_.log.warn("step {}: {} restarted: {} before its predecessor's lease expired", step(), id, e->how);
      liveness(id, s.role(), false);
      liveness(id, s.role(), true);
    }
  }

  void check_liveliness() {
    std::vector<bus::Event> ev;
    {
      std::lock_guard<std::mutex> lk(events_mu_);
      ev.swap(events_);
    }
    for (const auto& e : ev) {
      const auto x = liveness_.liveliness(e.remote, e.change);
      if (!x) continue;
      if (x->change == Liveness::Change::kLost) {
        ctx_.log.warn("step {}: {} lost: the liveliness of its status writer expired (or it left)", step(), x->id);
        liveness(x->id, x->role, false);
      } else {
        ctx_.log.info("step {}: {} back: {}", step(), x->id, x->how);
        liveness(x->id, x->role, true);
      }
    }
  }

  void liveness(const std::string& id, common::Role role, bool alive) {
    if (!active_) return;  // a standby only watches
    brains::LivenessEvent ev;
    ev.alive = alive;
    ev.step = step();
    ev.name = id;
    if (const int k = agents_common::control_index(id); role == common::Role::ROLE_CONTROL && k >= 0) {
      ev.who = brains::LivenessEvent::Who::kControl;
      ev.agent = k;
    } else if (role == common::Role::ROLE_MONITOR) {
      ev.who = brains::LivenessEvent::Who::kMonitor;
    } else if (role == common::Role::ROLE_ESTIMATOR || role == common::Role::ROLE_NAVIGATOR) {
      ev.who = brains::LivenessEvent::Who::kOther;
    } else {
      if (!alive) {
        ctx_.log.warn("step {}: {} ({}) is gone: its outputs stop until the supervisor restarts it", step(), id,
                      service::short_name(role));
      }
      return;
    }
    bool to_rules = true;
    if (ev.who == brains::LivenessEvent::Who::kControl && !alive &&
        loss_hold_.hold(planner_.state(), ev, Clock::now())) {
      ctx_.log.warn(
          "step {}: {} lost with its partner on the same side: held before the rules see it (its motor "
          "is zeroed by the plant's watchdog meanwhile)",
          step(), id);
      to_rules = false;
    } else if (ev.who == brains::LivenessEvent::Who::kControl && alive) {
      if (const auto h = loss_hold_.cancel(ev.agent)) {
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - h->since).count();
        ctx_.log.info("step {}: {} back after {} ms, within the loss hold: the rules never saw it lost", step(), id,
                      ms);
        // Its outage still disturbed the windows around it (the motor was zeroed): an outage to the rules.
        brains::LivenessEvent o = h->loss;
        o.who = brains::LivenessEvent::Who::kOther;
        o.name = id + " (lost " + std::to_string(ms) + " ms, within the loss hold)";
        handle(o, id + " outage");
        to_rules = false;
      }
    }
    if (to_rules) handle(ev, id + (alive ? " alive" : " lost"));
    std::string lost;
    for (const auto& l : liveness_.lost()) lost += (lost.empty() ? "" : ", ") + l;
    if (!lost.empty()) ctx_.status.set_mode(mode_of(planner_.state().mode), "lost: " + lost);
  }

  // Operator commands to the planner (`marc operator`): start the task, order learning, reset.
  void on_operator(const agents::AgentCommand& c) {
    if (!agents_common::addressed_to(c, ctx_.opt.agent_id, common::Role::ROLE_PLANNER) || !inbox_.accept(c)) return;
    const std::string who = "operator command " + std::to_string(c.seq()) + " from " + std::string(c.issuer());
    using K = agents::CommandKind;
    switch (c.kind()) {
      case K::CMD_TASK_ENABLE:
        handle(brains::StartTask{}, who + ": start");
        break;
      case K::CMD_OPERATOR_RESET:
        handle(brains::OperatorReset{}, who + ": reset");
        break;
      case K::CMD_LEARN:
        // The operator's budget holds for the learning order this request makes, if it makes one.
        if (c.time_budget() > 0.0) operator_budget_ = c.time_budget();
        handle(brains::LearnRequest{std::string(c.reason()).empty() ? "no reason given" : std::string(c.reason())},
               who + ": learn");
        operator_budget_.reset();
        break;
      default:
        ctx_.log.warn("step {}: {}: {} is not a planner command (start, learn, reset)", step(), who,
                      service::short_name(c.kind()));
    }
  }

  void on_fault_vector(const monitor::FaultVector& f) {
    // A window is stamped with its last step (64 w) by every monitor; one that is not, or that
    // is more than kMaxWindowJump windows past the last taken (service::StepGuard: a stream that
    // really resumed that far on is taken from its next window), is refused and counted: taken,
    // window 2^32-1 made every real later one look old (issue 23 §2).
    const bool stamped = f.stamp().step() == static_cast<std::uint64_t>(f.window()) * brains::kMonitorWindow;
    if (!stamped || !window_guard_.admit(last_window_, f.window())) {
      if (!stamped) ++unstamped_;
      if (const auto k = unstamped_ + window_guard_.refused(); service::worth_logging(k)) {
        ctx_.log.warn("step {}: fault vector of window {} (stamp step {}) refused: {} ({} so far)", step(), f.window(),
                      f.stamp().step(),
                      stamped ? "more than " + std::to_string(agents_common::kMaxWindowJump) + " windows after " +
                                    std::to_string(last_window_.value_or(0))
                              : std::string("not stamped with its window's last step"),
                      k);
      }
      return;
    }
    steps_.set(f.stamp().step());
    // Windows are numbered by their steps (window w: steps 64(w-1)+1 .. 64w) by every monitor
    // instance, so a window is taken once whoever sends it: a restarted monitor publishes the
    // last vector of the killed one again (for planners that start later: that sample died
    // with its writer), which this planner may have taken already.
    if (last_window_ && f.window() <= *last_window_) return;
    last_window_ = f.window();
    brains::FaultVectorEvent ev;
    for (std::size_t i = 0; i < ev.f.size(); ++i) ev.f[i] = f.status()[i];
    ev.window_index = f.window();
    ev.end_step = f.stamp().step();
    handle(ev, "fault vector of window " + std::to_string(f.window()));
  }

  void on_status(const agents::AgentStatus& s) {
    const std::string id(s.agent_id());
    // Acks: this planner's own entry only (a higher seq of the other planner of a hot-standby
    // pair, or of an operator, acknowledges none of its commands: issue 23 §2).
    for (const auto seq : commands_.acknowledged(id, service::acked_seq(s, issuer_))) {
      ctx_.log.debug("command {} acknowledged by all", seq);
    }
    // g1 of the control agents ("control.k" exactly: a hot standby "control.k.standby" only
    // stands by).
    const int k = agents_common::control_index(id);
    if (s.role() != common::Role::ROLE_CONTROL || k < 0) return;
    brains::AgentStatus b = brains::AgentStatus::kIdle;
    switch (s.learning()) {
      case agents::LearningStatus::LEARN_LEARNED:
        b = brains::AgentStatus::kLearned;
        break;
      case agents::LearningStatus::LEARN_FAILED:
        b = brains::AgentStatus::kFailed;
        break;
      case agents::LearningStatus::LEARN_LEARNING:
        b = brains::AgentStatus::kLearning;
        break;
      default:
        b = s.mode() == agents::AgentMode::MODE_RUNNING ? brains::AgentStatus::kRunning : brains::AgentStatus::kIdle;
    }
    if (b == learning_[static_cast<std::size_t>(k)]) return;
    learning_[static_cast<std::size_t>(k)] = b;
    if (b == brains::AgentStatus::kFailed && planner_.state().mode == brains::PlannerMode::kLearning) {
      // A learning session that ended without a controller: the rule for an unlearnable fault.
      brains::LearningResult r;
      r.detail = id + ": " + std::string(s.detail());
      handle(r, id + " reports learning failed");
      return;
    }
    if (b == brains::AgentStatus::kLearned || b == brains::AgentStatus::kFailed) {
      handle(brains::AgentStatusEvent{k, b},
             id + " reports " + service::short_name(s.learning()) +
                 (std::string(s.detail()).empty() ? "" : ": " + std::string(s.detail())));
    }
  }

  // A control agent's result (id 0 on the wire until stored): it gets the next free id of M_s
  // here, so the rule's kStoreController / kSendController name the id it will have.
  void on_learned(const control::Controller& c) {
    auto part = parts_.add(c);
    using K = agents_common::LearnedParts::Kind;
    switch (part.kind) {
      case K::kIgnored:
        ctx_.log.debug("step {}: learned part {} of session {} from {} ignored: {}", step(), c.part(), c.session(),
                       part.from, part.why);
        return;
      case K::kWaiting:
        ctx_.log.info("step {}: learned part {} of session {} from {} ({} of 4)", step(), c.part(), c.session(),
                      part.from, part.have);
        return;
      case K::kRefused:
      case K::kComplete:
        break;
    }
    brains::LearningResult r;
    if (part.kind == K::kRefused) {
      r.detail = part.why;
    } else {
      brains::Controller learned = std::move(*part.controller);
      learned.id = std::to_string(next_controller_id());
      learned.provenance.fault_signature = planner_.state().current_faults;
      // Stored and activated only once it has passed the simulated test; a failed one is a failed
      // session (the planner's rules retry or shut down), and the agents keep what they run.
      if (const auto chk = simulated_test(learned); !chk.passed) {
        r.detail = chk.message;
      } else {
        r.controller = std::move(learned);
        r.success = true;
      }
    }
    learned_ = r.controller;
    handle(r, "learned controller from " + part.from);
  }

  // train::check_controller, logged with its figures and its cost (the planner's pass waits).
  train::ControllerCheck simulated_test(const brains::Controller& c) {
    const auto t0 = std::chrono::steady_clock::now();
    train::ControllerCheck chk = train::check_controller(c);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (chk.passed) {
      ctx_.log.info(
          "step {}: controller {} passed its simulated test: MSE v {:.4f}, omega {:.4f} over {} steps "
          "({:.0f} ms)",
          step(), c.id, chk.mse_v, chk.mse_omega, chk.steps, ms);
    } else {
      ctx_.log.error("step {}: {} ({:.0f} ms)", step(), chk.message, ms);
    }
    return chk;
  }

  std::uint32_t next_controller_id() const {
    std::uint32_t max_id = 0;
    for (const auto& s : planner_.state().solutions) {
      max_id = std::max(max_id, id_number(s.id));
    }
    return max_id + 1;
  }

  template <class E>
  void handle(const E& ev, const std::string& what) {
    const auto actions = planner_.handle(ev);
    ctx_.log.info("step {}: {}: {}", step(), what, planner_.last_reason());
    execute(actions);
    ctx_.status.set_mode(mode_of(planner_.state().mode), brains::to_string(planner_.state().mode));
  }

  static agents::AgentMode mode_of(brains::PlannerMode m) {
    switch (m) {
      case brains::PlannerMode::kRunning:
        return agents::AgentMode::MODE_RUNNING;
      case brains::PlannerMode::kLearning:
        return agents::AgentMode::MODE_LEARNING;
      case brains::PlannerMode::kShutdown:
        return agents::AgentMode::MODE_SHUTDOWN;
      default:
        return agents::AgentMode::MODE_IDLE;
    }
  }

  void execute(const std::vector<brains::Action>& actions) {
    using AK = brains::ActionKind;
    using CK = agents::CommandKind;
    // Write-ahead: a decision that changes M_r is in SQLite before any of its actions is done or
    // logged, so a planner killed at any point after "action set_sensor_r" restarts with it
    // (the save used to come after the commands; a SIGKILL right after the log line lost it).
    // The learned controller to store and the mode record go in the same transaction: a planner
    // killed after it has decided restarts with the controller and in the mode that runs it.
    const brains::WriteAhead w =
        brains::write_ahead(actions, planner_.state(), saved_mode_, launch_, resume_order_.has_value(), learned_);
    bool stored = false;
    if (!w.empty()) {
      if (auto r = brains::commit(store_, w); !r.ok) {
        ctx_.log.error("step {}: {}{}{} not saved: {}", step(), w.resources ? "M_r " : "",
                       w.controller ? "controller " + w.controller->id + " " : std::string(), w.mode ? "mode" : "",
                       r.message);
      } else {
        stored = w.controller != nullptr;
        if (w.mode) saved_mode_ = *w.mode;
      }
    }
    for (const auto& a : actions) {
      ctx_.log.info("step {}: action {}: {}", step(), brains::to_string(a.kind), a.reason);
      switch (a.kind) {
        case AK::kSendController: {
          control::ActiveController ac;
          ac.stamp(service::stamp_of(step()));
          ac.controller_id(id_number(a.controller_id));
          ac.version(++active_version_);
          if (!active_w_.write(ac)) ctx_.log.error("step {}: active controller {} refused", step(), ac.controller_id());
          ctx_.status.set_active_controller(ac.controller_id());  // a standby mirrors it before taking back
          break;
        }
        case AK::kTaskEnable:
          command(CK::CMD_TASK_ENABLE, common::Role::ROLE_CONTROL, a);
          break;
        case AK::kTaskDisable:
          command(CK::CMD_TASK_DISABLE, common::Role::ROLE_CONTROL, a);
          break;
        case AK::kSafeShutdown:
          command(CK::CMD_SHUTDOWN, common::Role::ROLE_CONTROL, a);
          break;
        case AK::kStartLearning:
          learning_order(a);
          break;
        case AK::kEnableMonitor:
          command(CK::CMD_MONITOR_ENABLE, common::Role::ROLE_MONITOR, a);
          break;
        case AK::kDisableMonitor:
          command(CK::CMD_MONITOR_DISABLE, common::Role::ROLE_MONITOR, a);
          break;
        case AK::kSetSensorR:
          break;  // saved above, published below
        case AK::kStoreController:
          if (!learned_ || learned_->id != a.controller_id) {
            ctx_.log.error("step {}: no learned controller {} to store", step(), a.controller_id);
          } else if (!stored) {
            ctx_.log.error("step {}: M_s: controller {} not stored (above)", step(), a.controller_id);
          } else {
            publish_controller(a.controller_id);  // before kSendController names it
          }
          break;
        case AK::kAwaitOperator:
          ctx_.log.warn("step {}: waiting for an operator reset", step());
          break;
      }
    }
    if (w.resources) publish_config();
  }

  // The learning order, its sequence number and step in the mode record before it is sent. A
  // resumed order goes out again with its own number: the agents and the navigator that have it
  // take it for the duplicate it is (their inbox is per issuer and in order, and it is the
  // first command to the control role of a restarted planner), the others begin it.
  void learning_order(const brains::Action& a) {
    brains::ModeRecord rec = brains::mode_record(planner_.state());  // (not saved_mode_: a failed save leaves it old)
    rec.launch = launch_;
    if (resume_order_) {
      rec.order_seq = resume_order_->order_seq;
      rec.order_step = resume_order_->order_step;
      rec.order_budget = resume_order_->order_budget;
      ctx_.log.info("step {}: learning order {} of step {} again (budget {:.1f} s)", step(), rec.order_seq,
                    rec.order_step, rec.order_budget);
    } else {
      rec.order_seq = ++seq_;
      rec.order_step = step();
      rec.order_budget = operator_budget_.value_or(a_.learn_budget);
    }
    if (!(rec == saved_mode_)) {
      if (auto r = store_.save_mode(rec); !r.ok) {
        ctx_.log.error("step {}: learning order {} not saved: {}", step(), rec.order_seq, r.message);
      } else {
        saved_mode_ = rec;
      }
    }
    parts_.new_order(rec.order_step);
    command(agents::CommandKind::CMD_LEARN, common::Role::ROLE_CONTROL, a, rec.order_seq, rec.order_budget);
  }

  void command(agents::CommandKind k, common::Role role, const brains::Action& a,
               std::optional<std::uint64_t> seq = std::nullopt, double budget = 0.0) {
    agents::AgentCommand c;
    c.stamp(service::stamp_of(step()));
    c.seq(seq ? *seq : ++seq_);
    c.issuer(issuer_);
    c.target("*");
    c.target_role(role);
    c.kind(k);
    c.controller_id(id_number(a.controller_id));
    c.reason(a.reason.substr(0, 128));
    if (k == agents::CommandKind::CMD_LEARN) {
      c.time_budget(budget);
      c.max_episodes(static_cast<std::uint32_t>(a_.learn_max_episodes));
      c.mse_v_threshold(a_.xi_v);
      c.mse_omega_threshold(a_.xi_omega);
    }
    if (!cmd_w_.write(c)) {
      ctx_.log.error("step {}: command {} refused by validation", step(), c.seq());
      return;
    }
    std::set<std::string> waiting;
    if (role == common::Role::ROLE_CONTROL) {
      for (int w = 1; w <= brains::kNumControlAgents; ++w) waiting.insert("control." + std::to_string(w));
    } else {
      waiting.insert("monitor");
    }
    commands_.sent(c.seq(), c, std::move(waiting), Clock::now());
  }

  // Re-send what is not acknowledged; after the last try, report who never answered.
  void retry() {
    auto d = commands_.due(Clock::now());
    for (const auto& g : d.given_up) {
      std::string who;
      for (const auto& w : g.missing) who += (who.empty() ? "" : ", ") + w;
      ctx_.log.warn("step {}: command {} ({}) not acknowledged by {} after {} tries", step(), g.seq,
                    service::short_name(g.cmd.kind()), who, g.tries);
      ctx_.status.set_mode(mode_of(planner_.state().mode),
                           "unacknowledged command " + std::to_string(g.seq) + ": " + who);
    }
    for (const auto& c : d.resend) {
      if (!cmd_w_.write(c)) ctx_.log.error("step {}: command {} not re-sent: refused by validation", step(), c.seq());
    }
  }

  std::mutex events_mu_;  // before status_r_: its listener may call on_status_event at once
  std::vector<bus::Event> events_;
  using Liveness = brains::LivenessTracker<bus::Guid, common::Role>;
  Liveness liveness_;  // which agents are lost (their status writers' liveliness)
  service::Context& ctx_;
  Clock::time_point wake_{};  // the next pass at the latest (none run yet: zero)
  PlannerArgs a_;
  int strength_;
  std::chrono::milliseconds hold_;
  brains::LossHold loss_hold_;
  struct HeldVector {
    monitor::FaultVector f;
    Clock::time_point due;
  };
  std::deque<HeldVector> held_fv_;    // alarms waiting for hold_ (and the vectors behind them)
  std::string launch_;                // MARC_LAUNCH_ID
  const pid_t parent_ = ::getppid();  // the launcher's PID while it lives
  std::uint64_t seq_;
  brains::ModeRecord saved_mode_;                   // what the store holds (as far as this instance wrote it)
  std::optional<brains::ModeRecord> resume_order_;  // during a resume: the stored learning order
  bool active_ = false;
  bool peer_seen_ = false;
  agents::AgentStatus peer_;
  Clock::time_point started_{};
  std::uint32_t mirrored_config_ = 0;
  brains::MemoryStore store_;
  brains::Planner planner_;
  bus::Writer<agents::AgentCommand> cmd_w_;
  bus::Writer<mission::SystemConfig> config_w_;
  bus::Writer<control::ActiveController> active_w_;
  bus::Writer<control::Controller> memory_w_;
  bus::Reader<mission::SystemConfig> config_r_;
  bus::Reader<control::ActiveController> active_r_;
  bus::Reader<control::Controller> memory_r_;
  bus::Reader<monitor::FaultVector> fv_r_;
  bus::Reader<agents::AgentStatus> status_r_;
  bus::Reader<control::Controller> learned_r_;
  bus::Reader<agents::AgentCommand> command_r_;
  // The last wheel command seen per wheel (steady clock ticks; 0: none yet), real time only.
  static constexpr int kDrivenMs = 100;  // the plant's motor watchdog is 30 ms
  std::array<std::atomic<Clock::rep>, brains::kNumControlAgents> wheel_at_{};
  std::optional<bus::Reader<control::WheelCommand>> wheel_r_;
  agents_common::CommandInbox inbox_;                           // operator commands to the planner
  std::uint64_t acks_reported_ = 0;                             // CommandInbox::accepted() last put in the status
  const std::string issuer_ = ctx_.opt.agent_id.substr(0, 32);  // of its commands
  std::optional<double> operator_budget_;                       // of an operator's learning order
  brains::CommandTracker<agents::AgentCommand> commands_;       // sent, not yet acknowledged by all
  std::optional<brains::Controller> learned_;                   // the last learning result, until stored
  agents_common::LearnedParts parts_;                           // of the learning order in force
  std::array<brains::AgentStatus, brains::kNumControlAgents> learning_{};
  std::optional<std::uint32_t> last_window_;
  std::uint64_t implausible_ = 0;  // mirrored versions refused (too far ahead)
  std::uint64_t unstamped_ = 0;    // fault vectors not stamped with their window's last step
  service::StepGuard window_guard_{agents_common::kMaxWindowJump};
  service::StepQuorum steps_;  // the step the agents' statuses show
  std::uint64_t step() const { return steps_.step(); }
  std::uint32_t config_version_ = 0, active_version_ = 0;
};

void add_planner_options(CLI::App& app, PlannerArgs& a) {
  app.add_option("--memory", a.memory, "SQLite file of M_r and M_s (created if missing)")->capture_default_str();
  app.add_option("--controller", a.controller_file, "controller file of `marc train`: stored when M_s is empty");
  app.add_option("--retry-ms", a.retry_ms, "re-send an unacknowledged command after this")
      ->check(CLI::Range(20, 60000))
      ->capture_default_str();
  app.add_option("--retries", a.retries, "then report it")->check(CLI::Range(1, 1000))->capture_default_str();
  app.add_option("--max-learning-attempts", a.max_learning_attempts)->check(CLI::Range(1, 100))->capture_default_str();
  app.add_option("--max-relearns", a.max_relearns,
                 "learned controllers in a row that f_unc rejects within 8 windows before the fault counts "
                 "as unlearnable (safe shutdown)")
      ->check(CLI::Range(0, 100))
      ->capture_default_str();
  app.add_option("--learn-budget", a.learn_budget, "time budget of a learning order [s of sim time]")
      ->check(CLI::Range(0.01, 1.0e5))
      ->capture_default_str();
  app.add_option("--learn-max-episodes", a.learn_max_episodes,
                 "learning episodes of a learning order (0: navigator's default)")
      ->check(CLI::Range(0, 100000))
      ->capture_default_str();
  app.add_option("--xi-v", a.xi_v, "test MSE(v) threshold of a learning order [(m/s)^2] (0: navigator's default)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
  app.add_option("--peer", a.peer, "hot standby: the other instance of the planner (its agent id)");
  app.add_option("--strength", a.strength,
                 "ownership strength of the state outputs (default: the QoS file's, 100; a standby 50)")
      ->check(CLI::Range(1, 1000000));
  app.add_option("--alarm-hold-ms", a.alarm_hold_ms,
                 "realtime: hold an alarm this long so that an agent's liveliness loss that explains it comes first")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  app.add_option("--loss-hold-ms", a.loss_hold_ms,
                 "hold the loss of a control agent whose side partner is lost this long before acting on it "
                 "(0: at once)")
      ->check(CLI::Range(0, 10000))
      ->capture_default_str();
  app.add_option("--standby-grace-ms", a.grace_ms, "hot standby: take the role when the peer is not seen in this")
      ->check(CLI::Range(0, 600000))
      ->capture_default_str();
  app.add_option("--resume", a.resume,
                 "the mode stored in --memory at start: auto resumes it after a restart within one marc "
                 "launch (MARC_LAUNCH_ID), always, never")
      ->check(CLI::IsMember({"auto", "always", "never"}))
      ->capture_default_str();
  app.add_option("--xi-omega", a.xi_omega, "test MSE(omega) threshold [(rad/s)^2] (0: navigator's default)")
      ->check(CLI::Range(0.0, 100.0))
      ->capture_default_str();
}

Planner::Planner(service::Context& ctx, const PlannerArgs& a) : impl_(std::make_unique<Impl>(ctx, a)) {}
Planner::~Planner() = default;
int Planner::run() { return impl_->run(); }
void Planner::pass() { impl_->pass(); }

}  // namespace marc::apps
