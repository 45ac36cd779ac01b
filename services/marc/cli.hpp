// Shared bits of the `marc` sub-commands.
#pragma once

#include <CLI/CLI.hpp>
#include <nlohmann/json_fwd.hpp>

#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/service/mission.hpp"
#include "marc/service/runtime.hpp"

namespace marc::launch {
struct SystemSpec;
}

namespace marc::cli {

using service::BusOptions;

using bus::durability_name;
using bus::reliability_name;

// One run's outcome (service::wait_for_goal) as JSON: the --json rows of scenario and outcome.
nlohmann::json outcome_json(const service::Outcome& r);

// topic list | info | echo | hz, types; `exit_code` is set by `topic info` (1: nothing discovered).
void add_topic_commands(CLI::App& app, BusOptions& opts, int& exit_code);
// goal, inject, outcome; `exit_code` is set by commands whose result is an exit status.
void add_mission_commands(CLI::App& app, BusOptions& opts, int& exit_code);
// launch: the supervisor.
void add_launch_commands(CLI::App& app, int& exit_code);
// record, bag info, play: MCAP recordings (docs/recording.md).
void add_record_commands(CLI::App& app, BusOptions& opts, int& exit_code);
// bridge: the domain live over the Foxglove WebSocket protocol (docs/live-view.md).
void add_bridge_commands(CLI::App& app, BusOptions& opts, int& exit_code);
// A --topics / --exclude regular expression (ECMAScript, searched): none when empty; a
// ConfigError naming `option` when it does not compile.
std::optional<std::regex> topic_regex(const std::string& re, const char* option);
// --foxglove and --origin LAT,LON of `bridge` and `record` (`verb`: "serve" | "record").
void add_foxglove_options(CLI::App& cmd, const char* verb, bool& foxglove, std::vector<double>& origin);
// --origin LAT,LON of `bridge --foxglove` and `record --foxglove`: checked, {0, 0} when not given.
std::pair<double, double> parse_origin(const std::vector<double>& origin);
// security init | create | check | grants: the DDS Security keystore (docs/security.md).
void add_security_commands(CLI::App& app, int& exit_code);
// Before a secure system starts: its keystore has every identity its processes (on their vendors,
// or on `dds` when given) and the mission need, valid now. Throws ConfigError listing what is not.
void check_keystore(const launch::SystemSpec& spec, const std::optional<std::string>& dds);
// report: figures and a summary of a recording.
void add_report_commands(CLI::App& app, int& exit_code);

}  // namespace marc::cli
