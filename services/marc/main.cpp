// marc — front door of the multi-agent reconfigurable control system.
#include <cstdio>

#include "cli.hpp"

namespace marc::cli {

void BusOptions::add_to(CLI::App& app) {
  app.add_option("--dds", dds, "DDS vendor: fastdds | cyclonedds (default: $MARC_DDS_VENDOR, else cyclonedds)");
  app.add_option("--domain", domain, "DDS domain id 0..232 (default: $MARC_DOMAIN, else 0)");
  app.add_option("--qos", qos_file, "QoS profile file (default: $MARC_QOS_FILE, else qos/marc.qos.yaml)");
  app.add_option("--iface", iface, "network interface to pin (default: the QoS file's, lo)");
}

std::unique_ptr<bus::Participant> BusOptions::connect(const std::string& name) const {
  auto qos = std::make_shared<bus::QosFile>(
      bus::QosFile::load(qos_file.empty() ? bus::QosFile::default_path() : qos_file));
  bus::ParticipantConfig cfg{bus::resolve_vendor(dds), bus::resolve_domain(domain), name};
  if (!iface.empty()) {
    auto s = qos->participant();
    s.interface = iface;
    cfg.settings = s;
  }
  return bus::make_participant(cfg, qos);
}

}  // namespace marc::cli

int main(int argc, char** argv) {
  CLI::App app{"marc: distributed multi-agent reconfigurable control (thesis of Abu Bakar, 2013) on DDS"};
  app.require_subcommand(1);
  marc::cli::BusOptions opts;
  marc::cli::add_topic_commands(app, opts);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return app.exit(e);
  } catch (const marc::bus::ConfigError& e) {
    std::fprintf(stderr, "marc: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "marc: %s\n", e.what());
    return 1;
  }
  return 0;
}
