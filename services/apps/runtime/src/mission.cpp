#include "marc/service/mission.hpp"

#include <cmath>
#include <cstdio>

namespace marc::service {

Outcome wait_for_goal(bus::Participant& p, ClockMode clock,
                      std::optional<std::pair<double, double>> goal,
                      std::chrono::milliseconds timeout, const std::function<bool()>& stop) {
  using Clock = std::chrono::steady_clock;
  bus::Waker waker;
  StopSignal::attach(&waker);
  bus::Reader<estimation::Reference> ref_r(p, std::string(topics::kReference.name),
                                           topic_qos(p.qos(), topics::kReference.name, clock),
                                           {&waker, {}});
  bus::Reader<sensors::GroundTruth> truth_r(p, std::string(topics::kGroundTruth.name),
                                            topic_qos(p.qos(), topics::kGroundTruth.name, clock),
                                            {&waker, {}});
  bus::Reader<mission::Goal> goal_r(p, std::string(topics::kGoal.name), {&waker, {}});
  Outcome o;
  std::optional<estimation::Reference> reached;
  sensors::GroundTruth last{};
  const auto end = Clock::now() + timeout;
  while (Clock::now() < end && !(stop && stop())) {
    mission::Goal g;
    while (goal_r.take(g)) goal = std::make_pair(g.x(), g.y());
    sensors::GroundTruth t;
    while (truth_r.take(t)) {
      last = t;
      o.have_truth = true;
      o.steps = t.stamp().step();
    }
    estimation::Reference r;
    while (ref_r.take(r)) {
      if (r.goal_reached() && !reached) reached = r;
    }
    // The error is taken on the truth of the step the goal was reached at (or a later one).
    if (reached && o.have_truth && last.stamp().step() >= reached->stamp().step()) break;
    waker.wait_until(std::min(end, Clock::now() + std::chrono::milliseconds(200)));
  }
  o.have_goal = goal.has_value();
  if (o.have_goal && o.have_truth) {
    o.final_error = std::hypot(last.x() - goal->first, last.y() - goal->second);
  }
  if (reached && o.have_goal && o.have_truth) {
    o.reached = true;
    o.time_to_goal = reached->stamp().sim_time();
  }
  return o;
}

std::string outcome_header() {
  char b[128];
  std::snprintf(b, sizeof b, "%-12s %-14s %-16s %-10s", "outcome", "time to goal", "final error", "steps");
  return b;
}

std::string outcome_row(const Outcome& o) {
  char t[32] = "-", e[32] = "-", b[160];
  if (o.reached) std::snprintf(t, sizeof t, "%.2f s", o.time_to_goal);
  if (o.final_error >= 0) std::snprintf(e, sizeof e, "%.3f m", o.final_error);
  std::snprintf(b, sizeof b, "%-12s %-14s %-16s %-10llu", o.reached ? "reached" : "NOT REACHED", t, e,
                static_cast<unsigned long long>(o.steps));
  return b;
}

}  // namespace marc::service
