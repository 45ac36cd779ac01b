// marc-planner: the planner agent (thesis §4.2, SPEC §1): the reactive rule table of
// brains::decide over DDS. Fault vectors, agent statuses (g1) and learned controllers in;
// agent commands (sequence-numbered, retried until acknowledged through the agents' status),
// the estimator's system config (R per module: M_r), the active controller and the controller
// memory (M_s, TRANSIENT_LOCAL keyed by id) out. Memories persist in SQLite (WAL): a restarted
// planner comes back with what it had stored.
// The logic: marc::apps::Planner (services/apps/planner/include/marc/apps/planner.hpp).
#include "marc/apps/planner.hpp"

using namespace marc;

int main(int argc, char** argv) {
  service::Options opt{"planner", common::Role::ROLE_PLANNER};
  apps::PlannerArgs a;
  return service::run(
      argc, argv, "marc-planner: the planner agent (rules, resource and solution memories) on DDS", opt,
      [&](CLI::App& app) {
        app.add_option("--memory", a.memory, "SQLite file of M_r and M_s (created if missing)")->capture_default_str();
        app.add_option("--controller", a.controller_file, "controller file of `marc train`: stored when M_s is empty");
        app.add_option("--retry-ms", a.retry_ms, "re-send an unacknowledged command after this")
            ->check(CLI::Range(20, 60000))
            ->capture_default_str();
        app.add_option("--retries", a.retries, "then report it")->check(CLI::Range(1, 1000))->capture_default_str();
        app.add_option("--max-learning-attempts", a.max_learning_attempts)
            ->check(CLI::Range(1, 100))
            ->capture_default_str();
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
        app.add_option(
               "--alarm-hold-ms", a.alarm_hold_ms,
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
      },
      [&](service::Context& ctx) {
        apps::Planner p(ctx, a);
        return p.run();
      });
}
