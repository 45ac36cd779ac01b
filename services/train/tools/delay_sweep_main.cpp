// marc_delay_sweep: the in-process delay sweep (marc/train/delay_sweep_cli.hpp). Parses, runs,
// and catches exceptions once.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "marc/base/cli.hpp"
#include "marc/train/delay_sweep_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "delay sweeps to failure over seeds (thesis §6.4.3, case 4), in-process: the tracking and "
      "goal tasks with Fbl-KP, Fbl-simple and Rl-default (docs/thesis-results.md)"};
  marc::show_defaults(app);
  marc::train::configure_delay_sweep(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return marc::exit_of(app, e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "marc_delay_sweep: %s\n", e.what());
    return 2;
  }
  return 0;
}
