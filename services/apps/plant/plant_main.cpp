// marc_plant: the simulated rover as a DDS participant. Publishes the sensor streams, the
// ground truth and the step tick; applies the wheel commands; takes fault injections and
// answers each one (applied or refused, with the reason) on marc/mission/fault_result.
// The logic: marc::apps::Plant (services/apps/plant/include/marc/apps/plant.hpp).
#include "marc/apps/plant.hpp"
#include "marc/plant/faults.hpp"

using namespace marc;

int main(int argc, char** argv) {
  service::Options opt{"plant", common::Role::ROLE_PLANT};
  apps::PlantArgs a;
  return service::run(
      argc, argv, "marc_plant: the simulated rover (dynamics, motors, sensors, faults) on DDS", opt,
      [&](CLI::App& app) {
        app.add_option("--max-steps", a.max_steps, "stop after this many steps (0: until signalled)");
        app.add_option("--watchdog-ms", a.watchdog_ms, "realtime: a wheel command older than this gets 0")
            ->check(CLI::Range(10, 10000))
            ->capture_default_str();
        app.add_option("--lockstep-timeout-ms", a.lockstep_timeout_ms,
                       "lockstep: step with 0 for missing wheels after this")
            ->check(CLI::Range(10, 600000))
            ->capture_default_str();
        app.add_option("--resend-ms", a.resend_ms, "lockstep: re-send the step's samples this often while waiting")
            ->check(CLI::Range(5, 60000))
            ->capture_default_str();
        app.add_option("--start-timeout-s", a.start_timeout_s, "lockstep: wait this long for the first commands")
            ->check(CLI::Range(0.1, 3600.0))
            ->capture_default_str();
        app.add_option("--case", a.thesis_case,
                       "preset faults of a thesis case: 1 2 3a 3b-flfr 3b-flrr 3c 4, or a named fault "
                       "(left-gain-40, fl-stuck, delay-40, ...: marc_fault_sweep --list)");
        app.add_option("--delay", a.delay_steps, "case 4: actuator delay in control periods")
            ->check(CLI::Range(0, plant::kMaxDelaySteps))
            ->capture_default_str();
        app.add_option("--fault-start", a.fault_start, "actuator cases: first faulty step")
            ->check(CLI::Range(0, 100000000))
            ->capture_default_str();
        app.add_option("--latency-json", a.latency_json,
                       "write the run's timing (steps/s; realtime: control-path latency, missed periods) to this file");
      },
      [&](service::Context& ctx) {
        apps::Plant p(ctx, a);
        return p.run();
      });
}
