// marc::apps::Planner — the planner agent (rules, memories, hot standby, command delivery) as a service.
// The process (services/apps/planner/planner_main.cpp) is options -> Planner -> run(); a test runs
// one in-process on any bus (the memory backend too) and calls pass() itself.
#pragma once

#include <memory>
#include <string>

#include "marc/service/runtime.hpp"

namespace marc::apps {

struct PlannerArgs {
  std::string memory = "marc-planner.db";
  std::string controller_file;
  int retry_ms = 300;
  int retries = 20;
  int max_learning_attempts = 1;
  int max_relearns = 2;
  // Limits of a CMD_LEARN (0: the navigator's defaults).
  double learn_budget = 100.0;  // s of sim time (thesis case 4, 10 T_s: shutdown after 100 s)
  int learn_max_episodes = 0;
  double xi_v = 0.0, xi_omega = 0.0;
  // Hot standby (SYSTEM.yaml `standby: true`): the other instance of the role and this one's
  // ownership strength of the state outputs (the primary 100, its standby 50, a primary that
  // does not take the role back 25). Without a peer the planner is active from the start.
  std::string peer;
  int strength = 0;  // 0: the QoS file's (100)
  int grace_ms = 2000;
  // Realtime: an alarm waits this long before the rules see it, so that the liveliness loss of an
  // agent whose death caused it (a killed control agent's motor is zeroed: f_unc) arrives first
  // and explains it; the status lease is 200 ms. Lockstep: 0 (steps do not wait for wall time).
  int alarm_hold_ms = 300;
  // A control agent's loss that would leave its side without torque (safe shutdown) waits this
  // long for the agent to come back first (brains::LossHold: a starved planner loses every lease
  // at once). When the planner knows it ran late, the hold is stretched to the lateness + 500 ms
  // (after a 700 ms SIGSTOP the agents were back 50-424 ms after it ran again: its DDS catching
  // up on the backlog).
  int loss_hold_ms = 250;
  // The stored mode (brains::ModeRecord) at boot: auto resumes it when it was written in this
  // launch (MARC_LAUNCH_ID, which marc launch gives its processes and keeps across restarts: a
  // restart, not a new mission); always / never regardless.
  std::string resume = "auto";
};

// marc-planner's options (its --help), each into its field of `a`, with the ranges they are
// checked against.
void add_planner_options(CLI::App& app, PlannerArgs& a);

class Planner {
 public:
  Planner(service::Context& ctx, const PlannerArgs& a);
  ~Planner();
  Planner(const Planner&) = delete;
  Planner& operator=(const Planner&) = delete;
  // Until ctx.stopping(); the process's exit code.
  int run();
  // One pass: what came on every reader, then what is due. The caller holds a
  // service::Drive::Pass of ctx.drive (run() does).
  void pass();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::apps
