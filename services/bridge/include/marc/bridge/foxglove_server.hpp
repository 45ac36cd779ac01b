// marc::bridge::FoxgloveServer — a server of the Foxglove WebSocket protocol (subprotocol
// foxglove.websocket.v1, github.com/foxglove/ws-protocol docs/spec.md) on websocketpp (Debian's
// libwebsocketpp-dev) with standalone asio: what Foxglove and Lichtblick connect to live. No DDS
// here (marc::bridge::Bridge feeds it); docs/live-view.md.
//
//   - on connect: serverInfo (capabilities: clientPublish when publishing is allowed) and an
//     advertise of every channel so far; later channels are advertised to every client;
//   - subscribe / unsubscribe by the client; send() puts a Message Data frame (opcode 1,
//     subscription id, receive time in ns, payload) to every subscriber of a channel;
//   - a client that cannot keep up (more than ServerOptions::max_buffered bytes queued) loses
//     messages, counted, instead of growing the queue; a client that vanishes without a close
//     (no pong to the pings) is dropped after ServerOptions::pong_timeout;
//   - client advertise / Client Message Data / unadvertise reach `on_publish` only when
//     publishing is allowed, and only for topics it lists; what it refuses goes back to the client
//     as a status message with the reason. A malformed message from a client (not JSON, an
//     unknown op, a frame cut short, an unknown channel or subscription id) gets a status error
//     and is counted; the connection stays.
// Thread-safe: advertise(), send() and stats() from any thread; the protocol runs on the
// server's own thread, which also calls `on_publish`.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

namespace marc::bridge {

struct ServerOptions {
  std::string address = "127.0.0.1";     ///< where to listen (0.0.0.0: every interface)
  std::uint16_t port = 8765;             ///< 0: a free port (port() tells which)
  std::string name = "marc";             ///< serverInfo's name
  bool allow_publish = false;            ///< clientPublish: clients may advertise and send
  std::vector<std::string> publishable;  ///< the topics a client may publish on (when allowed)
  std::size_t max_buffered = 8u << 20;   ///< bytes queued for one client before its messages are dropped
  /// SO_SNDBUF of each client's socket (0: the kernel's autotuning, up to net.ipv4.tcp_wmem's
  /// 4 MiB here). Bounded, a client that cannot keep up fills it and the queue above soon, so
  /// it loses frames instead of getting them seconds late.
  int socket_send_buffer = 256 * 1024;
  int ping_period_ms = 2000;   ///< a ping to every client this often
  int pong_timeout_ms = 6000;  ///< no pong in this long: the client is dropped
};

struct Channel {
  std::uint32_t id = 0;
  std::string topic, encoding = "cdr", schema_name, schema, schema_encoding = "omgidl";
};

/// What a client published: its channel's topic, schema name and encoding, and the payload.
struct ClientMessage {
  std::string topic, schema_name, encoding;
  const std::uint8_t* data = nullptr;
  std::size_t size = 0;
};

struct ServerStats {
  std::uint64_t connections = 0;    ///< accepted so far
  std::uint64_t clients = 0;        ///< connected now
  std::uint64_t subscriptions = 0;  ///< now, over all clients
  std::uint64_t messages_sent = 0;  ///< Message Data frames queued to clients
  std::uint64_t bytes_sent = 0;
  std::uint64_t dropped_slow = 0;     ///< frames not queued: the client had max_buffered bytes waiting
  std::uint64_t protocol_errors = 0;  ///< malformed or unknown client messages
  std::uint64_t published = 0;        ///< client messages on_publish took
  std::uint64_t publish_refused = 0;  ///< client messages refused (not allowed, not publishable, on_publish's no)
  std::uint64_t timed_out = 0;        ///< clients dropped for not answering pings
};

class FoxgloveServer {
 public:
  /// `on_publish` returns "" when it took the message, else why not (sent back as a status).
  using OnPublish = std::function<std::string(const ClientMessage&)>;
  /// Listens at once (throws std::runtime_error naming the address and port when it cannot).
  explicit FoxgloveServer(ServerOptions options, OnPublish on_publish = {});
  ~FoxgloveServer();
  FoxgloveServer(const FoxgloveServer&) = delete;
  FoxgloveServer& operator=(const FoxgloveServer&) = delete;

  std::uint16_t port() const;
  /// A new channel (its id unique), advertised to every client now and to each later one.
  void advertise(const Channel& c);
  /// To every client subscribed to `channel`; the payload is copied.
  void send(std::uint32_t channel, std::uint64_t receive_ns, const std::uint8_t* data, std::size_t size);
  ServerStats stats() const;
  /// Closes every connection (going away) and stops; also done by the destructor.
  void stop();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::bridge
