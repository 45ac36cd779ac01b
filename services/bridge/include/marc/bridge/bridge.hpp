// marc::bridge::Bridge — a domain's topics live to Foxglove WebSocket clients, behind
// `marc bridge` (docs/live-view.md). It reads the domain as `marc record` does (a Recorder
// without a file: one reader per topic, made up front or on discovery with the weakest QoS the
// writers offer) and hands every channel and message to a FoxgloveServer: each topic a channel
// with its type's own IDL as an omgidl schema and `cdr` encoding, each message with its
// reception time. With publishing allowed, a client may publish on the operator topics (the
// goal and the agents' commands): each message is decoded with the topic's IDL type, validated
// and written by a typed writer; what does not decode or validate is refused back to the client.
//
//   marc::bridge::Bridge b(*part, opts, &waker);
//   while (!stop()) waker.wait_until(b.poll());
//   const marc::bridge::BridgeSummary s = b.finish();
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <regex>
#include <string>

#include "marc/bridge/foxglove_server.hpp"
#include "marc/bus/bus.hpp"

namespace marc::bridge {

struct BridgeOptions {
  ServerOptions server;                         ///< publishable is set by the bridge (the operator topics)
  std::optional<std::regex> include;            ///< only topics this matches (searched)
  std::optional<std::regex> exclude;            ///< and not those this matches
  std::function<void(const std::string&)> say;  ///< progress lines (a channel made), no newline
  /// Derived channels in Foxglove's well-known schemas beside the raw topics (WellKnown): the
  /// pose, the transform and the path from the estimate, a LocationFix from the GPS about
  /// origin_lat / origin_lon (degrees).
  bool foxglove = false;
  double origin_lat = 0.0, origin_lon = 0.0;
};

struct BridgeSummary {
  ServerStats server;
  std::uint64_t messages = 0;  ///< taken from the domain
  std::uint64_t derived = 0;   ///< well-known messages made (--foxglove)
  std::size_t channels = 0;
  std::uint64_t publish_undecodable = 0, publish_invalid = 0;  ///< client messages refused, why
};

/// The topics a client may publish on with publishing allowed.
const std::vector<std::string>& publishable_topics();

class Bridge {
 public:
  using Clock = std::chrono::steady_clock;
  /// Listens at once (std::runtime_error when the port is taken). With
  /// options.server.allow_publish the participant needs a role that may write the operator
  /// topics (operator); otherwise any (observer).
  Bridge(bus::Participant& part, BridgeOptions options, bus::Waker* waker);
  ~Bridge();
  Bridge(const Bridge&) = delete;
  Bridge& operator=(const Bridge&) = delete;

  std::uint16_t port() const;
  /// Discovery when due, then every reader's samples to the subscribed clients.
  Clock::time_point poll();
  /// Stops the server (clients get a close) and returns the counts. Once.
  BridgeSummary finish();
  ServerStats stats() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::bridge
