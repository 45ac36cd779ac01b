// marc goal | inject | operator | outcome: what an operator does to a running system.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <memory>
#include <optional>

#include <unistd.h>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "marc/bus/roles.hpp"
#include "marc/bus/topics.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/mission.hpp"

namespace marc::cli {
namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

// A default id: the wall clock in ms mixed with the process id (two CLI runs in the same
// second get different ids; the plant answers each injection by its id).
std::uint32_t fresh_id() {
  const auto ms = static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count());
  std::uint64_t z = ms ^ (static_cast<std::uint64_t>(::getpid()) << 42);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;  // splitmix64 finalizer
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  z ^= z >> 31;
  const auto id = static_cast<std::uint32_t>(z & 0x7fffffffu);
  return id ? id : 1u;
}

// Writes one durable sample and stays until `min_readers` readers matched and acknowledged it
// (TRANSIENT_LOCAL data lives as long as its writer: the reader must have it before we go).
template <class T>
void publish_and_confirm(bus::Writer<T>& w, bus::Participant& p, std::string_view topic, const T& sample,
                         int min_readers, double wait_s, const char* what) {
  if (!w.write(sample)) {
    throw bus::ConfigError(std::string(what) + ": the sample is out of range (see `marc types`)");
  }
  const auto end = Clock::now() + std::chrono::milliseconds(static_cast<int>(wait_s * 1000));
  bus::Waker idle;
  while (w.matched_count() < min_readers && Clock::now() < end) idle.wait_for(50ms);
  if (w.matched_count() < min_readers) {
    throw std::runtime_error(std::string(what) + ": no reader of " + std::string(topic) + " on domain " +
                             std::to_string(p.domain()) + " within " + std::to_string(wait_s) +
                             " s (is the system running? check --domain and `marc topic list`)");
  }
  const auto left = std::max<Clock::duration>(end - Clock::now(), 500ms);
  if (!w.wait_for_acks(std::chrono::duration_cast<bus::Duration>(left))) {
    throw std::runtime_error(std::string(what) + ": not acknowledged by every reader within " + std::to_string(wait_s) +
                             " s");
  }
  std::printf("%s: delivered to %d reader(s) of %s\n", what, w.matched_count(), std::string(topic).c_str());
}

struct GoalArgs {
  double x = 0, y = 0, tolerance = 0.25, wait_s = 10;
  std::uint32_t id = 0;
};

// "12.5" -> "12.5"; shows what the user typed (NaN, -1) in a message without 6 fixed decimals.
std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

// The navigator latches the goal it pursues on the same topic: the goal is taken when that copy
// (same id, another writer) comes back. An acknowledgement alone was not enough: one in eight
// runs under load (Cyclone, a navigator started 0.1 s before), the navigator's reader acked the
// goal and never delivered it — historical data still being caught up when this writer left —
// and the rover never moved (Record.KilledWithSigkill…, 2026-12-24). Until the copy comes the
// goal is written again every second (the navigator takes an id once: a repeat is harmless).
bool wait_until_taken(bus::Participant& p, bus::Writer<mission::Goal>& w, const mission::Goal& g, Clock::time_point end,
                      int* rewrites) {
  bus::Waker waker;
  bus::Reader<mission::Goal> r(p, std::string(topics::kGoal.name), {&waker, {}});
  auto next = Clock::now() + 1s;
  while (Clock::now() < end) {
    mission::Goal got;
    bus::SampleInfo si;
    while (r.take(got, &si)) {
      if (got.id() == g.id() && si.writer != w.guid()) return true;
    }
    if (Clock::now() >= next) {
      if (w.write(g)) ++*rewrites;
      next = Clock::now() + 1s;
    }
    waker.wait_for(50ms);
  }
  return false;
}

void cmd_goal(BusOptions& o, const GoalArgs& a) {
  mission::Goal g;
  g.id(a.id ? a.id : fresh_id());
  g.x(a.x);
  g.y(a.y);
  g.tolerance(a.tolerance);
  std::string why;
  if (!types::validate(g, &why)) {
    throw bus::ConfigError("goal: " + why + " (X and Y within +-1e5 m, tolerance 0.01..100 m)");
  }
  auto p = o.connect("marc-operator", std::string(bus::kOperatorRole));
  std::printf("goal %u: (%.3f, %.3f) m, tolerance %.3f m\n", g.id(), g.x(), g.y(), g.tolerance());
  const auto end = Clock::now() + std::chrono::milliseconds(static_cast<int>(a.wait_s * 1000));
  bus::Writer<mission::Goal> w(*p, std::string(topics::kGoal.name));
  publish_and_confirm(w, *p, topics::kGoal.name, g, 1, a.wait_s, "goal");
  int rewrites = 0;
  if (!wait_until_taken(*p, w, g, std::max(end, Clock::now() + 500ms), &rewrites)) {
    throw std::runtime_error("goal: acknowledged by " + std::to_string(w.matched_count()) +
                             " reader(s), but no navigator took it within " + number(a.wait_s) +
                             " s (a navigator re-publishes the goal it pursues; is it running on domain " +
                             std::to_string(p->domain()) + ", and does it get estimates? see `marc topic info " +
                             std::string(topics::kGoal.name) + "`)");
  }
  std::printf("goal: taken by the navigator%s\n",
              rewrites ? (" (after " + std::to_string(rewrites) + " repeat(s))").c_str() : "");
}

struct InjectArgs {
  std::string kind, target;
  std::uint64_t at = 0;
  double at_time = 0;  // s of sim time (with at_time_given)
  bool at_given = false, at_time_given = false;
  double magnitude = 0, duration = 0, wait_s = 10;
  std::uint32_t id = 0;
};

// Exit status: 0 applied by the plant; 2 refused here before sending (name or range);
// 3 refused by the plant (its reason on stderr); 1 no plant answered.
int cmd_inject(BusOptions& o, const InjectArgs& a) {
  const auto kind = service::parse_short_name<mission::FaultKind>(a.kind);
  if (!kind) {
    throw bus::ConfigError("inject: unknown fault kind '" + a.kind +
                           "'; valid: " + service::short_names<mission::FaultKind>());
  }
  const auto target = service::parse_short_name<mission::FaultTarget>(a.target);
  if (!target) {
    throw bus::ConfigError("inject: unknown target '" + a.target +
                           "'; valid: " + service::short_names<mission::FaultTarget>());
  }
  // Ranges checked here with messages that say what is expected (CLI11's NonNegativeNumber
  // printed DBL_MAX in full).
  if (!std::isfinite(a.duration) || a.duration < 0 || a.duration > 1.0e6) {
    throw bus::ConfigError("inject: --duration: seconds, > 0 (0: permanent), at most 1e+06; got " + number(a.duration));
  }
  if (a.at_given && a.at_time_given) {
    throw bus::ConfigError(
        "inject: --at STEP and --at-time S are exclusive: the fault starts at a step "
        "or at a sim time, give one");
  }
  if (a.at_time_given && plant::first_step_at(a.at_time) < 0) {
    throw bus::ConfigError("inject: --at-time: seconds of sim time, finite, >= 0 and <= " +
                           number(plant::kMaxStartTime) + "; got " + number(a.at_time));
  }
  mission::FaultInjection f;
  f.id(a.id ? a.id : fresh_id());
  f.kind(*kind);
  f.target(*target);
  f.start_step(a.at);
  f.start_time(a.at_time_given ? a.at_time : 0.0);
  f.magnitude(a.magnitude);
  f.duration(a.duration);
  std::string why;
  if (!types::validate(f, &why)) throw bus::ConfigError("inject: " + why);
  // The plant's own rules (kind vs target, gain in [0, 1], delay 0..63), checked here first.
  if (auto conv = service::to_fault_request(f, 0); !conv.request) {
    throw bus::ConfigError("inject: " + conv.error);
  }
  auto p = o.connect("marc-operator", std::string(bus::kOperatorRole));
  std::string when = "now";
  if (a.at_time_given && a.at_time > 0) {
    when = "at t = " + number(a.at_time) + " s (step " + std::to_string(plant::first_step_at(a.at_time)) + ")";
  } else if (a.at > 0) {
    when = "at step " + std::to_string(a.at);
  }
  std::printf("fault %u: %s on %s %s, magnitude %g, duration %g s\n", f.id(), a.kind.c_str(), a.target.c_str(),
              when.c_str(), a.magnitude, a.duration);
  std::fflush(stdout);
  // The plant answers every injection on the result topic with its id: applied or refused (with
  // the reason). A DDS ack alone is not enough: between vendors a reader's first ACKNACK may
  // cover a sample it does not have yet (seen once, Cyclone writer -> Fast DDS reader under
  // load: the plant never got it). Our writer stays alive until the answer, so the sample is
  // repaired if needed. The result reader exists before the injection is written, and the
  // results are TRANSIENT_LOCAL: an answer written before the plant's writer matched us still
  // arrives.
  bus::Waker w;
  bus::Reader<mission::FaultResult> results(*p, std::string(topics::kFaultResult.name), {&w, {}});
  bus::Writer<mission::FaultInjection> inj(*p, std::string(topics::kFaultInjection.name));
  if (!inj.write(f)) throw bus::ConfigError("inject: the sample is out of range (see `marc types`)");
  const auto end = Clock::now() + std::chrono::milliseconds(static_cast<int>(a.wait_s * 1000));
  while (Clock::now() < end) {
    mission::FaultResult r;
    while (results.take(r)) {
      if (r.id() != f.id()) continue;  // another injection's answer
      const std::string detail(r.detail());
      if (r.outcome() == mission::FaultOutcome::OUTCOME_APPLIED) {
        std::printf("inject: applied by the plant at step %llu: %s\n",
                    static_cast<unsigned long long>(r.stamp().step()), detail.c_str());
        return 0;
      }
      std::fprintf(stderr, "marc: inject: refused by the plant at step %llu: %s\n",
                   static_cast<unsigned long long>(r.stamp().step()), detail.c_str());
      return 3;
    }
    w.wait_for(100ms);
  }
  throw std::runtime_error("inject: no plant answered injection " + std::to_string(f.id()) + " within " +
                           std::to_string(a.wait_s) + " s (is marc-plant running on domain " +
                           std::to_string(p->domain()) + "? `marc topic list`)");
}

struct OperatorArgs {
  std::string action;     // start | learn | reset
  double budget_s = 0.0;  // learn: time budget [s of sim time] (0: the planner's)
  std::string reason;
  double wait_s = 10;
};

// An operator command to the planner, sequence-numbered from the clock (strictly increasing per
// issuer across invocations), delivered until the planner acknowledges it in its status.
void cmd_operator(BusOptions& o, const OperatorArgs& a) {
  using K = agents::CommandKind;
  agents::AgentCommand c;
  if (a.action == "start") {
    c.kind(K::CMD_TASK_ENABLE);
  } else if (a.action == "learn") {
    c.kind(K::CMD_LEARN);
  } else if (a.action == "reset") {
    c.kind(K::CMD_OPERATOR_RESET);
  } else {
    throw bus::ConfigError("operator: unknown action '" + a.action + "'; use start, learn or reset");
  }
  c.seq(static_cast<std::uint64_t>(
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::system_clock::now().time_since_epoch())
          .count()));
  c.issuer("cli");
  c.target("planner");
  c.target_role(common::Role::ROLE_PLANNER);
  c.time_budget(a.budget_s);
  c.reason(a.reason.substr(0, 128));
  std::string why;
  if (!types::validate(c, &why)) throw bus::ConfigError("operator: " + why);
  auto p = o.connect("marc-operator", std::string(bus::kOperatorRole));
  bus::Waker w;
  bus::Reader<agents::AgentStatus> status(*p, std::string(topics::kAgentStatus.name), {&w, {}});
  bus::Writer<agents::AgentCommand> cmd(*p, std::string(topics::kAgentCommand.name));
  if (!cmd.write(c)) throw bus::ConfigError("operator: the command is out of range (see `marc types`)");
  const auto end = Clock::now() + std::chrono::milliseconds(static_cast<int>(a.wait_s * 1000));
  auto resent = Clock::now();
  while (Clock::now() < end) {
    agents::AgentStatus s;
    while (status.take(s)) {
      if (s.role() == common::Role::ROLE_PLANNER && service::acked_seq(s, c.issuer().c_str()) >= c.seq()) {
        std::printf("operator: %s acknowledged by %s (pid %u): %s\n", a.action.c_str(),
                    std::string(s.agent_id()).c_str(), s.pid(), std::string(s.detail()).c_str());
        return;
      }
    }
    if (Clock::now() - resent > 1s) {  // the planner applies a seq once: re-sending is safe
      (void)cmd.write(c);
      resent = Clock::now();
    }
    w.wait_for(100ms);
  }
  throw std::runtime_error("operator: no planner acknowledged command " + std::to_string(c.seq()) + " within " +
                           std::to_string(a.wait_s) + " s (is marc-planner running on domain " +
                           std::to_string(p->domain()) + "? `marc topic list`)");
}

struct OutcomeArgs {
  double timeout_s = 120;
  std::vector<double> goal;
  std::string clock = "realtime";
  bool json = false;
};

// Waits for the navigator's goal_reached, then prints time to goal and the final position error
// (ground truth against the goal). Exit 0 when reached, 1 otherwise.
int cmd_outcome(BusOptions& o, const OutcomeArgs& a) {
  auto p = o.connect("marc-operator", std::string(bus::kOperatorRole));
  std::optional<std::pair<double, double>> goal;
  if (a.goal.size() == 2) goal = std::make_pair(a.goal[0], a.goal[1]);
  const auto r = service::wait_for_goal(*p, service::parse_clock(a.clock), goal,
                                        std::chrono::milliseconds(static_cast<int>(a.timeout_s * 1000)), {});
  if (a.json) {
    std::printf("%s\n", outcome_json(r).dump().c_str());
  } else {
    std::printf("%s\n%s\n", service::outcome_header().c_str(), service::outcome_row(r).c_str());
  }
  return r.reached ? 0 : 1;
}

}  // namespace

void add_mission_commands(CLI::App& app, BusOptions& opts, int& exit_code) {
  auto ga = std::make_shared<GoalArgs>();
  auto* goal = app.add_subcommand("goal", "send the rover to X Y (navigator restarts from the current estimate)");
  goal->add_option("X", ga->x, "east [m]")->required();
  goal->add_option("Y", ga->y, "north [m]")->required();
  goal->add_option("--tolerance", ga->tolerance, "goal reached within this distance [m]")->capture_default_str();
  goal->add_option("--id", ga->id, "goal id (default: from the clock; a new id restarts the task)");
  goal->add_option("--wait", ga->wait_s, "seconds to wait for the navigator to take it")->capture_default_str();
  opts.add_to(*goal);
  goal->callback([&opts, ga] { cmd_goal(opts, *ga); });

  auto ia = std::make_shared<InjectArgs>();
  auto* inj =
      app.add_subcommand("inject", "inject a fault into the plant: KIND " + service::short_names<mission::FaultKind>() +
                                       "; TARGET " + service::short_names<mission::FaultTarget>());
  inj->add_option("KIND", ia->kind, "fault kind")->required();
  inj->add_option("TARGET", ia->target, "sensor module or motor")->required();
  auto* at = inj->add_option("--at", ia->at, "first faulty step (0: now)");
  auto* at_time = inj->add_option("--at-time", ia->at_time,
                                  "start at this sim time [s] (the first step with step * T_s >= S; 0: now); "
                                  "not with --at");
  inj->add_option("--magnitude", ia->magnitude,
                  "bias [sample units], noise std, gain in [0, 1] (motor_gain) or delay in periods (actuator_delay)");
  inj->add_option("--duration", ia->duration, "seconds, > 0 (0: permanent), at most 1e6");
  inj->add_option("--id", ia->id, "injection id (default: from the clock)");
  inj->add_option("--wait", ia->wait_s, "seconds to wait for the plant to take it")->capture_default_str();
  opts.add_to(*inj);
  inj->callback([&opts, ia, at, at_time, &exit_code] {
    ia->at_given = at->count() > 0;
    ia->at_time_given = at_time->count() > 0;
    exit_code = cmd_inject(opts, *ia);
  });

  auto opa = std::make_shared<OperatorArgs>();
  auto* op = app.add_subcommand("operator",
                                "operator commands to the planner: start the task, order learning, reset a shutdown");
  op->add_option("ACTION", opa->action, "start | learn | reset")
      ->required()
      ->check(CLI::IsMember({"start", "learn", "reset"}));
  op->add_option("--budget", opa->budget_s, "learn: time budget [s of sim time] (0: the planner's --learn-budget)")
      ->check(CLI::Range(0.0, 1.0e5));
  op->add_option("--reason", opa->reason, "logged by the planner and the agents (up to 128 characters)");
  op->add_option("--wait", opa->wait_s, "seconds to wait for the planner's acknowledgement")->capture_default_str();
  opts.add_to(*op);
  op->callback([&opts, opa] { cmd_operator(opts, *opa); });

  auto oa = std::make_shared<OutcomeArgs>();
  auto* out = app.add_subcommand("outcome", "wait until the goal is reached; print time to goal and final error");
  out->add_option("--timeout", oa->timeout_s, "give up after S seconds (exit 1)")->capture_default_str();
  out->add_option("--goal", oa->goal, "the goal X Y if it was not sent on the goal topic")->expected(2);
  out->add_option("--clock", oa->clock, "realtime | lockstep (the system's)")->capture_default_str();
  out->add_flag("--json", oa->json, "the outcome as one JSON object (the fields of marc scenario's --json rows)");
  opts.add_to(*out);
  out->callback([&opts, oa, &exit_code] { exit_code = cmd_outcome(opts, *oa); });
}

}  // namespace marc::cli
