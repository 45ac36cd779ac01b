// marc_fbl: the model-based baseline controller (feedback linearization + the action filter,
// docs/plant.md) as one DDS participant writing all four wheel commands: the stand-in for the
// four control agents, and the "Fbl" of the thesis's comparison (§6.4.3).
// The logic: marc::apps::Fbl (services/apps/fbl/include/marc/apps/fbl.hpp).
#include "marc/apps/fbl.hpp"
#include "marc/apps/navigator.hpp"  // apps::track_option

using namespace marc;

int main(int argc, char** argv) {
  service::Options opt{"fbl", common::Role::ROLE_CONTROL};
  opt.bus_role = "fbl";  // it drives every wheel (bus::may_command_wheel)
  std::string kp;
  return service::run(
      argc, argv, "marc_fbl: baseline feedback-linearization controller on DDS", opt,
      [&](CLI::App& app) {
        app.add_option(
            "--kp", kp,
            "Kozlowski & Pazderski's tracking cascade on this trajectory (Fbl-KP) instead of feedback "
            "linearisation of the navigator's references: figure-eight|circle[,size=M][,period=S][,duration=S]");
      },
      [&](service::Context& ctx) {
        apps::Fbl f(ctx, apps::track_option(kp));
        return f.run();
      });
}
