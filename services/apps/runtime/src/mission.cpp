#include "marc/service/mission.hpp"

#include "marc/service/convert.hpp"

#include <cmath>
#include <cstdio>
#include <optional>

namespace marc::service {

namespace {

// The judge of both tasks: a goal (the navigator's claim checked on the truth) or a track (the
// truth scored against the trajectory; no claim is needed).
Outcome watch(bus::Participant& p, ClockMode clock, std::optional<std::pair<double, double>> goal,
              const plant::TrackTask* track, const plant::TrackingCriterion& criterion,
              std::chrono::milliseconds timeout, const std::function<bool()>& stop) {
  using Clock = std::chrono::steady_clock;
  bus::Waker waker;
  StopSignal::Scoped attached(&waker);
  // The judge believes only the writers that hold each topic's role (the truth: the plant's).
  const bus::ReaderHooks by_role{&waker, {}, {}, true};
  bus::Reader<estimation::Reference> ref_r(p, std::string(topics::kReference.name),
                                           reader_qos(p.qos(), topics::kReference.name, clock), by_role);
  bus::Reader<sensors::GroundTruth> truth_r(p, std::string(topics::kGroundTruth.name),
                                            reader_qos(p.qos(), topics::kGroundTruth.name, clock), by_role);
  bus::Reader<mission::Goal> goal_r(p, std::string(topics::kGoal.name), by_role);
  bus::Reader<monitor::FaultVector> fv_r(p, std::string(topics::kFaultVector.name), by_role);
  bus::Reader<agents::AgentCommand> cmd_r(p, std::string(topics::kAgentCommand.name), by_role);
  bus::Reader<mission::SystemConfig> cfg_r(p, std::string(topics::kSystemConfig.name), by_role);
  Outcome o;
  std::uint8_t excluded = 0;
  std::optional<Clock::time_point> shutdown_at;
  auto add_action = [&](const std::string& a) {
    if (o.actions.find(a) == std::string::npos) o.actions += (o.actions.empty() ? "" : ", ") + a;
  };
  std::optional<estimation::Reference> reached;  // the claim being checked against the truth
  double tolerance = kDefaultGoalTolerance;
  sensors::GroundTruth last{};
  std::optional<plant::Trajectory> trajectory;
  if (track) trajectory.emplace(track->trajectory);
  plant::TrackingScore score(criterion);
  const double x_icr = plant::RoverParams{}.x_icr;
  std::optional<std::uint64_t> scored;  // the last truth step scored (a re-sent step counts once)
  bool track_ended = false;
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end && !(stop && stop())) {
    mission::Goal g;
    while (goal_r.take(g)) {
      if (track) continue;  // a goal beside a track is not the mission's
      goal = std::make_pair(g.x(), g.y());
      tolerance = g.tolerance();
    }
    sensors::GroundTruth t;
    while (truth_r.take(t)) {
      last = t;
      o.have_truth = true;
      o.steps = t.stamp().step();
      if (track && !track_ended && (!scored || t.stamp().step() > *scored)) {
        scored = t.stamp().step();
        const double time = t.stamp().sim_time();
        const plant::TrajectoryPoint c = plant::com_reference(trajectory->at(time), x_icr);
        score.add(time, std::hypot(t.x() - c.x, t.y() - c.y));
        if (time >= track->duration - 1e-9) {
          track_ended = true;
          o.time_to_goal = time;
        }
      }
    }
    estimation::Reference r;
    while (ref_r.take(r)) {
      // A learning session's test goals are not the mission's.
      const bool session =
          r.phase() == estimation::LearnPhase::PHASE_LEARN || r.phase() == estimation::LearnPhase::PHASE_TEST;
      if (r.goal_reached() && !session && !reached && goal && !track) reached = r;
    }
    monitor::FaultVector f;
    while (fv_r.take(f)) {
      if (o.first_alarm_time >= 0) continue;
      for (std::size_t k = 0; k < 7; ++k) {
        if (f.status()[k] != 1) o.alarm_networks += (o.alarm_networks.empty() ? "" : "+") + network_name(k);
      }
      if (!o.alarm_networks.empty()) o.first_alarm_time = f.stamp().sim_time();
    }
    mission::SystemConfig c;
    while (cfg_r.take(c)) {
      const std::uint8_t added = static_cast<std::uint8_t>(c.excluded_mask() & ~excluded);
      for (int k = 0; k < 6; ++k) {
        if ((added >> k) & 1u) add_action("exclude " + network_name(static_cast<std::size_t>(k)));
      }
      excluded = c.excluded_mask();
    }
    agents::AgentCommand a;
    while (cmd_r.take(a)) {
      if (a.kind() == agents::CommandKind::CMD_LEARN) add_action("learn");
      if (a.kind() == agents::CommandKind::CMD_SHUTDOWN) {
        add_action("shutdown");
        if (!o.shutdown) o.shutdown_reason = a.reason();
        o.shutdown = true;
        if (!shutdown_at) shutdown_at = Clock::now();
      }
    }
    // After a safe shutdown the mission is over (give the bus a moment for the last truth).
    if (shutdown_at && Clock::now() - *shutdown_at > std::chrono::milliseconds(1000)) break;
    // A claim is checked on the truth of the step it names (or a later one): the rover is there,
    // or the claim is refused (counted) and the wait goes on. Whoever wrote it (a forged
    // reference said "reached" at 5.7 s, 38 m from the goal: issue 23 §2).
    if (reached && o.have_truth && last.stamp().step() >= reached->stamp().step()) {
      const double err = std::hypot(last.x() - goal->first, last.y() - goal->second);  // a claim has a goal
      if (err <= tolerance + kReachedTruthMargin) break;
      ++o.refused_claims;
      std::fprintf(stderr,
                   "mission: a reference claimed the goal reached at %.2f s (step %llu) with the rover "
                   "%.2f m from it (accepted within %.2f m): refused\n",
                   reached->stamp().sim_time(), static_cast<unsigned long long>(reached->stamp().step()), err,
                   tolerance + kReachedTruthMargin);
      reached.reset();
    }
    if (track_ended) break;  // after this pass's alarms and commands
    waker.wait_until(std::min(end, Clock::now() + std::chrono::milliseconds(200)));
  }
  if (track) {
    o.tracking = true;
    o.have_goal = true;
    o.track_samples = score.samples();
    if (score.samples() > 0) {
      o.max_error_all = score.max_all();
      o.final_error = score.final();
    }
    if (score.settled_samples() > 0 || !score.finite()) {  // else no figure: nothing after the settle time
      o.rms_error = score.rms();
      o.max_error = score.max();
    }
    o.reached = track_ended && score.passed() && !o.shutdown;  // time_to_goal: set where it ended
    return o;
  }
  o.have_goal = goal.has_value();
  if (o.have_goal && o.have_truth) {
    o.final_error = std::hypot(last.x() - goal->first, last.y() - goal->second);
  }
  if (reached && o.have_goal && o.have_truth && o.final_error <= tolerance + kReachedTruthMargin) {
    o.reached = true;
    o.time_to_goal = reached->stamp().sim_time();
  }
  return o;
}

}  // namespace

Outcome wait_for_goal(bus::Participant& p, ClockMode clock, std::optional<std::pair<double, double>> goal,
                      std::chrono::milliseconds timeout, const std::function<bool()>& stop) {
  return watch(p, clock, goal, nullptr, plant::TrackingCriterion{}, timeout, stop);
}

Outcome wait_for_track(bus::Participant& p, ClockMode clock, const plant::TrackTask& track,
                       const plant::TrackingCriterion& criterion, std::chrono::milliseconds timeout,
                       const std::function<bool()>& stop) {
  return watch(p, clock, std::nullopt, &track, criterion, timeout, stop);
}

std::string outcome_header(bool tracking) {
  char b[128];
  std::snprintf(b, sizeof b, "%-12s %-14s %-16s %-10s", "outcome", tracking ? "error after 20s" : "time to goal",
                tracking ? "" : "final error", "steps");
  return b;
}

std::string scenario_header(bool tracking) {
  char b[200];
  std::snprintf(b, sizeof b, "%s %-12s %-10s %-26s %-8s", outcome_header(tracking).c_str(), "detected at", "by",
                "planner action", "shutdown");
  return b;
}

std::string scenario_row(const Outcome& o) {
  char d[32] = "-", b[320];
  if (o.first_alarm_time >= 0) std::snprintf(d, sizeof d, "%.2f s", o.first_alarm_time);
  std::snprintf(b, sizeof b, "%s %-12s %-10s %-26s %-8s", outcome_row(o).c_str(), d,
                o.alarm_networks.empty() ? "-" : o.alarm_networks.c_str(), o.actions.empty() ? "-" : o.actions.c_str(),
                o.shutdown ? "yes" : "no");
  return b;
}

std::string outcome_row(const Outcome& o) {
  char t[32] = "-", e[32] = "-", b[200];
  if (o.tracking) {
    // "tracked  rms 0.93 m  max 1.41 m  final 0.88 m  6000"
    char rms[32] = "-", mx[32] = "-";
    if (o.rms_error >= 0) std::snprintf(rms, sizeof rms, "rms %.3f m", o.rms_error);
    if (o.max_error >= 0) std::snprintf(mx, sizeof mx, "max %.3f m", o.max_error);
    std::snprintf(b, sizeof b, "%-12s %-14s %-16s %-10llu", o.reached ? "tracked" : "NOT TRACKED", rms, mx,
                  static_cast<unsigned long long>(o.steps));
    return b;
  }
  if (o.reached) std::snprintf(t, sizeof t, "%.2f s", o.time_to_goal);
  if (o.final_error >= 0) std::snprintf(e, sizeof e, "%.3f m", o.final_error);
  std::snprintf(b, sizeof b, "%-12s %-14s %-16s %-10llu", o.reached ? "reached" : "NOT REACHED", t, e,
                static_cast<unsigned long long>(o.steps));
  return b;
}

}  // namespace marc::service
