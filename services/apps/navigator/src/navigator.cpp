// marc_navigator: the kinematic loop (reference generator + proportional controller, SPEC §5)
// as a DDS participant. Goal + state estimate -> reference (v_ref, omega_ref, X/Y/theta_ref).
// Without a goal the reference holds the rover at rest (realtime) or is not given (lockstep:
// the run starts with its goal). A goal with a new id restarts the task
// from the current estimate, and the navigator latches it on the goal topic (TRANSIENT_LOCAL:
// `marc goal` may exit, late joiners still see what is pursued). A re-sent estimate of the step
// just done re-sends its reference.
//
// Online learning (docs/agents.md): a CMD_LEARN to the control agents also starts a learning
// session here (brains::OnlineSession): the mission is suspended, the reference of every step
// carries the session, its episode and phase (learning: held random references; test: the
// kinematic loop to an end position near the vehicle), and when the session converges the
// mission goal is pursued again from where the vehicle is; when it fails the rover is held at
// rest. A shutdown or an operator reset ends a running session.
#include "marc/apps/navigator.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <cstring>
#include <optional>
#include <string>
#include <type_traits>

#include "agents_common.hpp"
#include "marc/brains/online_learning.hpp"
#include "marc/plant/fbl.hpp"
#include "marc/plant/navigator.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/runtime.hpp"
#include "marc/service/step_guard.hpp"

namespace marc::apps {

namespace {

// --state FILE: the task's progress, rewritten every step with one pwrite of a checksummed
// record (no rename, no fsync: it has to survive the process being killed, not the machine). A
// restarted navigator that gets the same goal resumes the task where its predecessor was
// instead of starting the reference generator again from the rover's position (which the
// monitor sees as an unmodelled fault: found by `marc chaos`).
class TaskStateFile {
 public:
  struct Record {
    std::uint64_t magic;
    std::uint32_t version;
    std::uint32_t goal_id;
    std::uint64_t step;
    plant::NavigatorState nav;
    std::uint64_t checksum;
  };
  static_assert(std::is_trivially_copyable_v<Record>);

  explicit TaskStateFile(const std::string& path) : path_(path) {
    if (path.empty()) return;
    fd_ = ::open(path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd_ < 0) throw bus::ConfigError("--state " + path + ": cannot open: " + std::strerror(errno));
  }
  ~TaskStateFile() {
    if (fd_ >= 0) ::close(fd_);
  }
  TaskStateFile(const TaskStateFile&) = delete;
  TaskStateFile& operator=(const TaskStateFile&) = delete;

  bool enabled() const { return fd_ >= 0; }
  // The last record written, if the file holds a whole, valid one.
  std::optional<Record> load() const {
    if (fd_ < 0) return std::nullopt;
    Record r;
    if (::pread(fd_, &r, sizeof r, 0) != static_cast<ssize_t>(sizeof r)) return std::nullopt;
    if (r.magic != kMagic || r.version != 1 || r.checksum != sum(r)) return std::nullopt;
    return r;
  }
  void save(std::uint32_t goal_id, std::uint64_t step, const plant::NavigatorState& nav) {
    if (fd_ < 0) return;
    Record r;
    std::memset(static_cast<void*>(&r), 0, sizeof r);  // padding too: the checksum covers every byte
    r.magic = kMagic;
    r.version = 1;
    r.goal_id = goal_id;
    r.step = step;
    r.nav = nav;
    r.checksum = sum(r);
    if (::pwrite(fd_, &r, sizeof r, 0) != static_cast<ssize_t>(sizeof r) && !warned_) {
      warned_ = true;
      std::fprintf(stderr, "navigator: cannot write the state file %s: %s\n", path_.c_str(), std::strerror(errno));
    }
  }

 private:
  static constexpr std::uint64_t kMagic = 0x4d4152434e415631ULL;  // "MARCNAV1"
  static std::uint64_t sum(const Record& r) {
    const auto* b = reinterpret_cast<const unsigned char*>(&r);
    std::uint64_t h = 1469598103934665603ULL;  // FNV-1a over everything before the checksum
    for (std::size_t i = 0; i < offsetof(Record, checksum); ++i) h = (h ^ b[i]) * 1099511628211ULL;
    return h;
  }
  std::string path_;
  int fd_ = -1;
  bool warned_ = false;
};

}  // namespace

class Navigator::Impl {
 public:
  Impl(service::Context& ctx, std::optional<mission::Goal> initial, const brains::OnlineLearningParams& learn,
       const std::string& state_path, std::optional<plant::TrackTask> track)
      : ctx_(ctx),
        track_(track),
        state_(state_path),
        saved_(state_.load()),
        learn_(learn),
        steady_(plant::RoverParams{}, plant::MotorParams{}),
        nav_(cfg_),
        out_w_(service::make_writer(ctx.participant, topics::kReference, ctx.opt.clock)),
        goal_w_(ctx.participant, std::string(topics::kGoal.name)),
        est_r_(ctx.participant, std::string(topics::kEstimate.name),
               service::reader_qos(ctx.participant.qos(), topics::kEstimate.name, ctx.opt.clock), ctx.drive.hooks()),
        goal_r_(ctx.participant, std::string(topics::kGoal.name), service::command_hooks(ctx)),
        command_r_(ctx.participant, std::string(topics::kAgentCommand.name), service::command_hooks(ctx)) {
    nav_.start(0, 0, 0, 0);
    (void)nav_.hold(0.0, 0.0);
    if (track_) {
      if (initial) throw bus::ConfigError("navigator: a goal and a track were both given; give one task");
      trajectory_.emplace(track_->trajectory);
      goal_id_ = kTrackId;
    } else if (initial) {
      goal_ = *initial;
      start(*initial, 0.0, 0.0);
    }
  }

  ~Impl() { ctx_.drive.stop(); }  // before the members a listener's pass uses go

  int run() {
    {
      service::Drive::Pass p(ctx_.drive);
      if (track_) {
        ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "track " + plant::to_string(*track_));
      } else {
        ctx_.status.set_mode(agents::AgentMode::MODE_IDLE, "no goal");
      }
    }
    service::serve(
        ctx_, [this] { pass(); }, std::chrono::milliseconds(500));
    return 0;
  }

  // One pass (on this thread or the estimate's listener: service::Drive).
  void pass() {
    mission::Goal g;
    while (goal_r_.take(g)) {
      if (track_) {
        if (g.id() != ignored_goal_) {
          ignored_goal_ = g.id();
          ctx_.log.warn("goal {} ({:.2f}, {:.2f}) m ignored: this navigator runs the track {}", g.id(), g.x(), g.y(),
                        plant::to_string(*track_));
        }
        continue;
      }
      if (g.id() != goal_id_) {
        // Latched at once when it is not started now: `marc goal` waits for this copy (it is how
        // it knows a navigator took the goal), and this reader gets it back (not fresh then).
        const bool fresh = !goal_ || goal_->id() != g.id();
        goal_ = g;
        if (in_session()) {
          if (fresh) {
            ctx_.log.info("step {}: goal {} noted; pursued when the learning session ends", done_.value_or(0), g.id());
            if (!goal_w_.write(g)) ctx_.log.error("goal {}: not published (refused)", g.id());
          }
        } else if (!done_) {
          pending_start_ = true;  // from the first estimate's position (not from 0, 0)
          if (fresh) {
            ctx_.log.info("goal {} ({:.2f}, {:.2f}) m taken; the task starts at the next estimate", g.id(), g.x(),
                          g.y());
            if (!goal_w_.write(g)) ctx_.log.error("goal {}: not published (refused)", g.id());
          }
        } else {
          start(g, x_, y_);
        }
      }
    }
    agents::AgentCommand cmd;
    while (command_r_.take(cmd)) on_command(cmd);
    estimation::StateEstimate e;
    while (est_r_.take(e)) on_estimate(e);
    agents_common::report_acks(ctx_.status, inbox_, acks_reported_);
    ctx_.status.set_rejected(service::rejected_of(est_r_, goal_r_, command_r_) + guard_.refused() + inbox_.refused());
    ctx_.status.tick();
  }

  void start(const mission::Goal& g, double x0, double y0) {
    cfg_.goal_tolerance = g.tolerance();
    nav_ = plant::Navigator(cfg_);
    if (saved_ && saved_->goal_id == g.id()) {
      // A predecessor pursued this goal: resume its task (docs/fault-tolerance.md).
      nav_.restore(saved_->nav);
      goal_id_ = g.id();
      reached_logged_ = saved_->nav.out.goal_reached;
      if (!goal_w_.write(g)) ctx_.log.error("goal {}: not re-published (refused)", g.id());
      ctx_.log.warn("step {}: goal {} resumed from the state file of step {}: reference at ({:.2f}, {:.2f}) m{}",
                    done_ ? *done_ : 0, g.id(), saved_->step, saved_->nav.out.x_ref, saved_->nav.out.y_ref,
                    reached_logged_ ? ", already reached" : "");
      saved_.reset();
      ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "goal " + std::to_string(g.id()) + " (resumed)");
      return;
    }
    saved_.reset();
    nav_.start(x0, y0, g.x(), g.y());
    goal_id_ = g.id();
    reached_logged_ = false;
    // Latched: late joiners (`marc outcome`, a recorder) see the goal pursued.
    if (!goal_w_.write(g)) ctx_.log.error("goal {}: not published (refused)", g.id());
    ctx_.log.info("step {}: goal {} ({:.2f}, {:.2f}) m, tolerance {:.2f} m, from ({:.2f}, {:.2f})", done_ ? *done_ : 0,
                  g.id(), g.x(), g.y(), g.tolerance(), x0, y0);
    ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "goal " + std::to_string(g.id()));
  }

  bool in_session() const { return session_ && !session_->finished(); }

  // CMD_LEARN to the control agents starts a session; shutdown / operator reset end one.
  void on_command(const agents::AgentCommand& c) {
    using K = agents::CommandKind;
    if (c.target_role() != common::Role::ROLE_CONTROL || std::string(c.target()) != "*") return;
    if (!inbox_.accept(c)) return;
    if (c.kind() == K::CMD_LEARN) {
      brains::OnlineLearningParams p = learn_;
      if (c.max_episodes() > 0) p.max_episodes = static_cast<int>(c.max_episodes());
      if (c.mse_v_threshold() > 0.0) p.xi_v = c.mse_v_threshold();
      if (c.mse_omega_threshold() > 0.0) p.xi_omega = c.mse_omega_threshold();
      if (c.time_budget() > 0.0) p.time_budget = c.time_budget();
      p.seed = learn_.seed * 1000003u + c.seq();
      try {
        // Learning references the motors can hold (as marc train's PlantEnvironment: |u_ss| <= 0.9).
        session_.emplace(p, [this](double v, double w) { return steady_.can_hold(v, w, 0.9); });
      } catch (const std::exception& ex) {
        ctx_.log.error("step {}: learning session refused: {}", done_.value_or(0), ex.what());
        return;
      }
      ++session_id_;
      begin_episode(session_->start(x_, y_, theta_));
      ctx_.log.info(
          "step {}: learning session {} (command {} from {}): budget {:.1f} s, at most {} learning "
          "episodes of {} steps, a test every {}{}, thresholds MSE v {:.3g} omega {:.3g}",
          done_.value_or(0), session_id_, c.seq(), std::string(c.issuer()), p.time_budget, p.max_episodes, p.horizon,
          p.test_every, p.test_first ? " (the starting controller first)" : "", p.xi_v, p.xi_omega);
      ctx_.status.set_mode(agents::AgentMode::MODE_LEARNING, "learning session " + std::to_string(session_id_));
    } else if ((c.kind() == K::CMD_SHUTDOWN || c.kind() == K::CMD_OPERATOR_RESET) && in_session()) {
      ctx_.log.warn("step {}: learning session {} ended by {}", done_.value_or(0), session_id_,
                    service::short_name(c.kind()));
      phase_ = estimation::LearnPhase::PHASE_FAILED;
      session_.reset();
      track_held_ = true;
      (void)nav_.hold(0.0, 0.0);
    }
  }

  void begin_episode(const brains::OnlineEpisode& ep) {
    using P = brains::OnlinePhase;
    episode_ = static_cast<std::uint32_t>(ep.index);
    const auto n = done_.value_or(0);
    switch (ep.phase) {
      case P::kLearn:
        phase_ = estimation::LearnPhase::PHASE_LEARN;
        nav_.start(x_, y_, x_, y_);
        (void)nav_.hold(ep.v_ref, ep.omega_ref);
        ctx_.log.info("step {}: session {} episode {}: learning, hold v_ref {:.3f} m/s omega_ref {:.3f} rad/s", n,
                      session_id_, ep.index, ep.v_ref, ep.omega_ref);
        break;
      case P::kTest:
        phase_ = estimation::LearnPhase::PHASE_TEST;
        nav_ = plant::Navigator(cfg_);
        nav_.start(x_, y_, ep.goal_x, ep.goal_y);
        ctx_.log.info("step {}: session {} episode {}: test after {} learning episodes, to ({:.2f}, {:.2f}) m", n,
                      session_id_, ep.index, ep.learning_done, ep.goal_x, ep.goal_y);
        break;
      case P::kConverged:
        phase_ = estimation::LearnPhase::PHASE_CONVERGED;
        ctx_.log.info("step {}: session {} converged: {}", n, session_id_, session_->why());
        if (track_) {
          ctx_.log.info("step {}: the track is followed again from where the trajectory is now", n);
          ctx_.status.set_mode(agents::AgentMode::MODE_RUNNING, "track (resumed after learning)");
        } else if (goal_) {
          start(*goal_, x_, y_);
        } else {
          nav_.start(x_, y_, x_, y_);
          (void)nav_.hold(0.0, 0.0);
          ctx_.status.set_mode(agents::AgentMode::MODE_IDLE, "learning converged, no goal");
        }
        break;
      case P::kFailed:
        phase_ = estimation::LearnPhase::PHASE_FAILED;
        ctx_.log.warn("step {}: session {} failed: {}; the rover is held at rest", n, session_id_, session_->why());
        track_held_ = true;
        nav_.start(x_, y_, x_, y_);
        (void)nav_.hold(0.0, 0.0);
        ctx_.status.set_mode(agents::AgentMode::MODE_IDLE, "learning failed");
        break;
    }
  }

  void on_estimate(const estimation::StateEstimate& e) {
    const auto n = e.stamp().step();
    if (!guard_.admit(done_, n)) return;  // far ahead: it would make every real later one look old
    if (done_ && n <= *done_) {
      if (n == *done_ && !out_w_.write(last_)) ctx_.log.error("step {}: re-sent reference refused", n);
      return;
    }
    x_ = e.x();
    y_ = e.y();
    theta_ = e.theta();
    if (pending_start_ && goal_) {
      pending_start_ = false;
      start(*goal_, x_, y_);
    }
    // Lockstep: no reference before a goal, so nothing moves before the mission is given and a
    // run starts at step 0 with its goal, as in-process, whenever the goal arrives (the plant's
    // start gate waits; its re-sent step 0 brings the estimate back once the goal is here). Seen
    // without it: a goal discovered 127 steps late across two hosts (22.80 s instead of 21.35 s).
    if (!done_ && goal_id_ == 0 && !in_session() && ctx_.opt.clock == service::ClockMode::kLockstep) return;
    // Step 0 is the initial state: the reference as the task starts (as in-process).
    const bool tracking = track_ && !in_session() && !track_held_;
    const plant::NavigatorOutput& o = tracking ? track_step(e)
                                      : n == 0 ? nav_.output()
                                               : nav_.update(e.x(), e.y(), e.theta());
    last_.stamp(e.stamp());
    last_.v_ref(o.v_ref);
    last_.omega_ref(o.omega_ref);
    last_.x_ref(o.x_ref);
    last_.y_ref(o.y_ref);
    last_.theta_ref(o.theta_ref);
    const bool learning = in_session();
    last_.goal_id(learning ? 0 : goal_id_);  // a test goal is not the mission's
    last_.goal_reached(o.goal_reached);
    last_.session(session_id_);
    last_.episode(episode_);
    last_.phase(phase_);
    if (!out_w_.write(last_)) ctx_.log.error("step {}: reference refused (out of range), not published", n);
    done_ = n;
    ctx_.status.set_step(n);
    if (learning) {
      if (session_->record(o.v_ref - e.vx(), o.omega_ref - e.omega(), o.goal_reached, e.x(), e.y(), e.theta())) {
        const auto& res = *session_->last_result();
        ctx_.log.info("step {}: session {} episode {} ({}) done: {} steps, MSE v {:.5g} omega {:.5g}{}", n, session_id_,
                      res.episode.index, brains::to_string(res.episode.phase), res.steps, res.mse_v, res.mse_omega,
                      res.goal_reached ? ", at its goal" : "");
        begin_episode(session_->episode());
      }
      return;
    }
    if (goal_id_ != 0 && !track_) state_.save(goal_id_, n, nav_.state());
    if (o.goal_reached && !reached_logged_) {
      reached_logged_ = true;
      ctx_.log.info("step {}: goal {} reached at t = {:.2f} s, distance {:.3f} m", n, goal_id_, e.stamp().sim_time(),
                    o.distance_to_goal);
      ctx_.status.set_mode(agents::AgentMode::MODE_IDLE, "goal " + std::to_string(goal_id_) + " reached");
    }
  }

  // The tracking task's reference at the estimate's time (as train's in-process task: the
  // navigator's law toward the COM reference); at the duration the task ends and the rover stops.
  // A function of time alone, so a restarted navigator needs no state to resume it.
  const plant::NavigatorOutput& track_step(const estimation::StateEstimate& e) {
    const double t = e.stamp().sim_time();
    const plant::TrajectoryPoint c = plant::com_reference(trajectory_->at(t), x_icr_);
    plant::NavigatorOutput& o = track_out_;
    o.x_ref = c.x;
    o.y_ref = c.y;
    o.theta_ref = c.theta;
    o.distance_to_goal = std::hypot(c.x - e.x(), c.y - e.y());
    o.goal_reached = o.reference_at_end = t >= track_->duration - 1e-9;
    if (o.goal_reached) {
      o.v_ref = o.omega_ref = 0.0;
    } else {
      const std::array<double, 2> vw = plant::navigator_law(cfg_, e.x(), e.y(), e.theta(), c.x, c.y);
      o.v_ref = vw[0];
      o.omega_ref = vw[1];
    }
    return o;
  }

  static constexpr std::uint32_t kTrackId = 1;  // the reference's goal_id while tracking
  service::Context& ctx_;
  std::optional<plant::TrackTask> track_;
  std::optional<plant::Trajectory> trajectory_;
  plant::NavigatorOutput track_out_{};
  double x_icr_ = plant::RoverParams{}.x_icr;
  bool track_held_ = false;         // a failed or ended learning session stopped the track
  std::uint32_t ignored_goal_ = 0;  // the last goal logged as ignored while tracking
  TaskStateFile state_;
  std::optional<TaskStateFile::Record> saved_;  // what a predecessor left, until a goal uses it
  bool pending_start_ = false;
  brains::OnlineLearningParams learn_;
  plant::FblController steady_;  // inverse model: which learning references can be held
  plant::NavigatorConfig cfg_{};
  plant::Navigator nav_;
  bus::Writer<estimation::Reference> out_w_;
  bus::Writer<mission::Goal> goal_w_;
  bus::Reader<estimation::StateEstimate> est_r_;
  bus::Reader<mission::Goal> goal_r_;
  bus::Reader<agents::AgentCommand> command_r_;
  agents_common::CommandInbox inbox_;
  std::uint64_t acks_reported_ = 0;  // CommandInbox::accepted() last put in the status
  service::StepGuard guard_;         // the estimates' steps
  std::optional<brains::OnlineSession> session_;
  std::optional<mission::Goal> goal_;  // the mission's goal (resumed after a session)
  std::uint32_t session_id_ = 0;
  std::uint32_t episode_ = 0;
  estimation::LearnPhase phase_ = estimation::LearnPhase::PHASE_MISSION;
  double theta_ = 0.0;
  estimation::Reference last_;
  std::optional<std::uint64_t> done_;
  std::uint32_t goal_id_ = 0;
  double x_ = 0.0, y_ = 0.0;
  bool reached_logged_ = false;
};

std::optional<mission::Goal> goal_option(const std::vector<double>& xy, double tolerance) {
  if (xy.empty()) return std::nullopt;
  if (xy.size() != 2) throw bus::ConfigError("--goal: give X Y in metres");
  mission::Goal g;
  g.id(1);
  g.x(xy[0]);
  g.y(xy[1]);
  g.tolerance(tolerance);
  if (!types::validate(g)) throw bus::ConfigError("--goal: X and Y must be within +-1e5 m");
  return g;
}

std::optional<plant::TrackTask> track_option(const std::string& text) {
  if (text.empty()) return std::nullopt;
  try {
    return plant::parse_track(text);
  } catch (const std::invalid_argument& e) {
    throw bus::ConfigError(std::string("--track: ") + e.what());
  }
}

Navigator::Navigator(service::Context& ctx, std::optional<mission::Goal> initial,
                     const brains::OnlineLearningParams& learn, const std::string& state_path,
                     std::optional<plant::TrackTask> track)
    : impl_(std::make_unique<Impl>(ctx, std::move(initial), learn, state_path, track)) {}
Navigator::~Navigator() = default;
int Navigator::run() { return impl_->run(); }
void Navigator::pass() { impl_->pass(); }

}  // namespace marc::apps
