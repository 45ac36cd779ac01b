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
      [&](CLI::App& app) { apps::add_planner_options(app, a); },
      [&](service::Context& ctx) {
        apps::Planner p(ctx, a);
        return p.run();
      });
}
