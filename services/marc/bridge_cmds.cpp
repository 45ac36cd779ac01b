// marc bridge: the domain live over the Foxglove WebSocket protocol (docs/live-view.md). The
// options are parsed and the counts printed here; the work is marc::bridge::Bridge.
#include <chrono>
#include <cstdio>
#include <regex>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "marc/base/text_file.hpp"
#include "marc/bridge/bridge.hpp"
#include "marc/bus/roles.hpp"

namespace marc::cli {

namespace {

using Clock = std::chrono::steady_clock;

struct BridgeArgs {
  std::string address = "127.0.0.1";
  int port = 8765;
  bool allow_publish = false, foxglove = false;
  std::vector<double> origin;
  std::string topics, exclude, json;
  double duration_s = 0, stats_every_s = 0, max_client_buffer_mb = 8;
  int client_socket_buffer_kb = 256;
};

void print_stats(const char* what, const bridge::ServerStats& s, std::uint64_t messages) {
  std::fprintf(stderr,
               "marc bridge: %s: %llu messages from the domain; %llu clients now (%llu in all), %llu subscriptions; "
               "%llu frames sent (%llu bytes), %llu dropped for slow clients, %llu clients timed out; %llu protocol "
               "errors; %llu client messages published, %llu refused\n",
               what, static_cast<unsigned long long>(messages), static_cast<unsigned long long>(s.clients),
               static_cast<unsigned long long>(s.connections), static_cast<unsigned long long>(s.subscriptions),
               static_cast<unsigned long long>(s.messages_sent), static_cast<unsigned long long>(s.bytes_sent),
               static_cast<unsigned long long>(s.dropped_slow), static_cast<unsigned long long>(s.timed_out),
               static_cast<unsigned long long>(s.protocol_errors), static_cast<unsigned long long>(s.published),
               static_cast<unsigned long long>(s.publish_refused));
}

int cmd_bridge(BusOptions& o, const BridgeArgs& a) {
  bridge::BridgeOptions bo;
  bo.include = topic_regex(a.topics, "--topics");
  bo.exclude = topic_regex(a.exclude, "--exclude");
  bo.server.address = a.address;
  bo.server.port = static_cast<std::uint16_t>(a.port);
  bo.server.allow_publish = a.allow_publish;
  bo.server.max_buffered = static_cast<std::size_t>(a.max_client_buffer_mb * 1024.0 * 1024.0);
  bo.server.socket_send_buffer = a.client_socket_buffer_kb * 1024;
  bo.server.name = "marc bridge";
  bo.foxglove = a.foxglove;
  std::tie(bo.origin_lat, bo.origin_lon) = parse_origin(a.origin);
  bo.say = [](const std::string& line) { std::fprintf(stderr, "marc bridge: %s\n", line.c_str()); };

  service::StopSignal::install();  // before the participant: DDS threads inherit the mask
  // Publishing writes the operator topics: the operator role (with security, its permissions).
  auto part = o.connect("marc-bridge", std::string(a.allow_publish ? bus::kOperatorRole : bus::kObserverRole));
  bus::Waker waker;
  service::StopSignal::Scoped stop_wakes(&waker);
  bridge::Bridge b(*part, std::move(bo), &waker);
  std::fprintf(stderr, "marc bridge: domain %d (%s) on ws://%s:%u (foxglove.websocket.v1)%s\n", part->domain(),
               std::string(bus::to_string(part->vendor())).c_str(), a.address.c_str(), static_cast<unsigned>(b.port()),
               a.allow_publish ? "; clients may publish on marc/mission/goal and marc/agents/command" : "");
  const auto start = Clock::now();
  const auto end = a.duration_s > 0 ? start + std::chrono::milliseconds(static_cast<long>(a.duration_s * 1000))
                                    : Clock::time_point::max();
  const auto every = std::chrono::milliseconds(static_cast<long>(a.stats_every_s * 1000));
  auto next_stats = a.stats_every_s > 0 ? start + every : Clock::time_point::max();
  std::uint64_t polls = 0;
  while (!service::StopSignal::requested() && Clock::now() < end) {
    const auto next = b.poll();
    ++polls;
    if (Clock::now() >= next_stats) {
      print_stats("so far", b.stats(), 0);
      next_stats += every;
    }
    waker.wait_until(std::min({end, next, next_stats}));
  }
  const bridge::BridgeSummary s = b.finish();
  print_stats(service::StopSignal::requested() ? "stopped by a signal" : "done", s.server, s.messages);
  write_text(a.json,
             nlohmann::json{{"domain", part->domain()},
                            {"port", b.port()},
                            {"channels", s.channels},
                            {"messages", s.messages},
                            {"derived", s.derived},
                            {"connections", s.server.connections},
                            {"messages_sent", s.server.messages_sent},
                            {"bytes_sent", s.server.bytes_sent},
                            {"dropped_slow", s.server.dropped_slow},
                            {"timed_out", s.server.timed_out},
                            {"protocol_errors", s.server.protocol_errors},
                            {"published", s.server.published},
                            {"publish_refused", s.server.publish_refused},
                            {"publish_undecodable", s.publish_undecodable},
                            {"publish_invalid", s.publish_invalid},
                            {"seconds", std::chrono::duration<double>(Clock::now() - start).count()}}
                 .dump(2),
             "bridge --json");
  return 0;
}

}  // namespace

std::optional<std::regex> topic_regex(const std::string& re, const char* option) {
  if (re.empty()) return std::nullopt;
  try {
    return std::regex(re, std::regex::ECMAScript);
  } catch (const std::regex_error& e) {
    throw bus::ConfigError(std::string(option) + " '" + re + "': not a regular expression: " + e.what());
  }
}

void add_foxglove_options(CLI::App& cmd, const char* verb, bool& foxglove, std::vector<double>& origin) {
  cmd.add_flag("--foxglove", foxglove,
               std::string("also ") + verb +
                   " /foxglove/pose, /foxglove/tf, /foxglove/path and /foxglove/gps in Foxglove's well-known schemas "
                   "(JSON), for its 3D and Map panels (docs/live-view.md)");
  cmd.add_option("--origin", origin, "LAT,LON in degrees of the ENU origin for /foxglove/gps (default 0,0)")
      ->delimiter(',')
      ->expected(2);
}

std::pair<double, double> parse_origin(const std::vector<double>& origin) {
  if (origin.empty()) return {0.0, 0.0};
  if (origin.size() != 2 || !(origin[0] >= -90 && origin[0] <= 90) || !(origin[1] >= -180 && origin[1] <= 180)) {
    throw bus::ConfigError("--origin: give LAT,LON in degrees (-90..90, -180..180), e.g. --origin 53.381,-1.486");
  }
  return {origin[0], origin[1]};
}

void add_bridge_commands(CLI::App& app, BusOptions& opts, int& exit_code) {
  auto ba = std::make_shared<BridgeArgs>();
  auto* br = app.add_subcommand(
      "bridge", "serve the domain's topics live to Foxglove / Lichtblick (Foxglove WebSocket protocol, cdr + omgidl)");
  br->add_option("--address", ba->address, "listen on this address (0.0.0.0: every interface)")->capture_default_str();
  br->add_option("--port", ba->port, "TCP port (0: a free one, printed)")
      ->check(CLI::Range(0, 65535))
      ->capture_default_str();
  br->add_flag("--allow-publish", ba->allow_publish,
               "let clients publish on marc/mission/goal and marc/agents/command (decoded and validated; the "
               "operator role)");
  add_foxglove_options(*br, "serve", ba->foxglove, ba->origin);
  br->add_option("--max-client-buffer", ba->max_client_buffer_mb,
                 "MB of frames queued for one client before its messages are dropped (a client that cannot keep up)")
      ->check(CLI::Range(0.01, 1024.0))
      ->capture_default_str();
  br->add_option("--client-socket-buffer", ba->client_socket_buffer_kb,
                 "KiB of each client socket's send buffer (SO_SNDBUF; 0: the kernel's autotuning)")
      ->check(CLI::Range(0, 65536))
      ->capture_default_str();
  br->add_option("--topics", ba->topics, "serve only topics matching this regex (searched)");
  br->add_option("--exclude", ba->exclude, "do not serve topics matching this regex");
  br->add_option("--duration", ba->duration_s, "stop after S seconds (0: on SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  br->add_option("--stats-every", ba->stats_every_s, "print the counts every S seconds (0: at the end only)")
      ->check(CLI::NonNegativeNumber);
  br->add_option("--json", ba->json, "also write the final counts to FILE");
  opts.add_to(*br);
  br->callback([&opts, &exit_code, ba] { exit_code = cmd_bridge(opts, *ba); });
}

}  // namespace marc::cli
