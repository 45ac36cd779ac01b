// Shared bits of the `marc` sub-commands.
#pragma once

#include <CLI/CLI.hpp>

#include <memory>
#include <optional>
#include <string>

#include "marc/bus/bus.hpp"

namespace marc::cli {

// --dds, --domain, --qos, --iface: every DDS-facing sub-command takes them.
struct BusOptions {
  std::optional<std::string> dds;
  std::optional<int> domain;
  std::string qos_file;
  std::string iface;
  void add_to(CLI::App& app);
  std::unique_ptr<bus::Participant> connect(const std::string& name) const;
};

void add_topic_commands(CLI::App& app, BusOptions& opts);

}  // namespace marc::cli
