// marc — front door of the multi-agent reconfigurable control system.
#include <cstdio>
#include <stdexcept>

#include "cli.hpp"
#include "marc/base/cli.hpp"
#include "marc/bus/bus.hpp"
#include "marc/train/train_cli.hpp"

int main(int argc, char** argv) {
  CLI::App app{"marc: distributed multi-agent reconfigurable control (thesis of Abu Bakar, 2013) on DDS"};
  app.require_subcommand(1);
  marc::show_defaults(app);
  app.set_version_flag("--version", std::string("marc ") + MARC_VERSION + " (" + marc::bus::vendor_versions() + ")");
  app.footer(marc::kExitTable);
  marc::cli::BusOptions opts;
  int exit_code = 0;
  marc::cli::add_topic_commands(app, opts, exit_code);
  marc::cli::add_mission_commands(app, opts, exit_code);
  marc::cli::add_launch_commands(app, exit_code);
  marc::cli::add_record_commands(app, opts, exit_code);
  marc::cli::add_bridge_commands(app, opts, exit_code);
  marc::cli::add_report_commands(app, exit_code);
  marc::cli::add_security_commands(app, exit_code);
  marc::train::add_train_command(app);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return marc::exit_of(app, e);
  } catch (const marc::bus::ConfigError& e) {
    std::fprintf(stderr, "marc: %s\n", e.what());
    return 2;
  } catch (const std::invalid_argument& e) {  // the plain libraries' bad input (no bus there)
    std::fprintf(stderr, "marc: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "marc: %s\n", e.what());
    return 1;
  }
  return exit_code;
}
