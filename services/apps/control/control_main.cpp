// marc-control --wheel k: one control agent (thesis §4.4, SPEC §5): runs its own 5-4-1 policy
// network of the active controller for wheel k, each step: estimate n + reference n -> wheel
// command n (through its channel of the action filter; 0 once the goal is reached). Follows the
// agent commands (g2 task enable, g3 task disable, resume, shutdown, operator reset), acks them
// in its status, and reports its mode and learning status (g1).
// The logic: marc::apps::Control (services/apps/control/include/marc/apps/control.hpp).
#include "marc/apps/control.hpp"

using namespace marc;

int main(int argc, char** argv) {
  service::Options opt{"", common::Role::ROLE_CONTROL};
  int wheel = 0;
  int strength = 0;
  return service::run(
      argc, argv, "marc-control: one control agent (policy network of one wheel motor) on DDS", opt,
      [&](CLI::App& app) {
        app.add_option("--wheel", wheel, "wheel 1 RL, 2 FL, 3 FR, 4 RR")->required()->check(CLI::Range(1, 4));
        app.add_option("--strength", strength,
                       "ownership strength of this agent's wheel commands (default: the QoS file's, 100; a hot "
                       "standby runs with less)")
            ->check(CLI::Range(1, 1000000));
        app.callback([&] {
          if (opt.agent_id.empty()) opt.agent_id = "control." + std::to_string(wheel);
        });
      },
      [&](service::Context& ctx) {
        ctx.status.set_strength(static_cast<std::uint32_t>(
            strength > 0
                ? strength
                : ctx.participant.qos().profile_for_topic(std::string(topics::kWheelCommand.name)).ownership_strength));
        apps::Control s(ctx, wheel, strength);
        return s.run();
      });
}
