// marc_fault_sweep: which faults need a new controller (issue 19 item 1), in-process
// (marc/train/fault_sweep.hpp). Parses, runs, and catches exceptions once.
#include <cstdio>
#include <exception>

#include <CLI/CLI.hpp>

#include "marc/base/cli.hpp"
#include "marc/train/delay_sweep_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{
      "faults that need a new controller, in-process: the default learned controller and Fbl on case 1's goal "
      "under each candidate actuator fault, and the controller test on the faulted rover (docs/agents.md)"};
  marc::show_defaults(app);
  marc::train::configure_fault_sweep(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return marc::exit_of(app, e);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "marc_fault_sweep: %s\n", e.what());
    return 2;
  }
  return 0;
}
