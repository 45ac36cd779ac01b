// Compiled as C++17: websocketpp 0.8.2 (Debian 12) names its constructors with template ids,
// which C++20 refuses (services/bridge/CMakeLists.txt). Nothing of websocketpp leaves this file.
#include "marc/bridge/foxglove_server.hpp"

#define ASIO_STANDALONE 1
#include <websocketpp/config/asio_no_tls.hpp>
#include <websocketpp/server.hpp>

#include <unistd.h>
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <map>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

namespace marc::bridge {

namespace {

using WsServer = websocketpp::server<websocketpp::config::asio>;
using Hdl = websocketpp::connection_hdl;
using nlohmann::json;

constexpr const char* kSubprotocol = "foxglove.websocket.v1";
constexpr std::uint8_t kMessageData = 0x01;        // server -> client
constexpr std::uint8_t kClientMessageData = 0x01;  // client -> server

void put_u32(std::uint8_t* p, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
void put_u64(std::uint8_t* p, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}
std::uint32_t get_u32(const std::uint8_t* p) {
  std::uint32_t v = 0;
  for (int i = 0; i < 4; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}

json channel_json(const Channel& c) {
  return json{{"id", c.id},
              {"topic", c.topic},
              {"encoding", c.encoding},
              {"schemaName", c.schema_name},
              {"schema", c.schema},
              {"schemaEncoding", c.schema_encoding}};
}

struct ClientChannel {
  std::string topic, encoding, schema_name;
};

struct Client {
  std::map<std::uint32_t, std::uint32_t> subs;       // subscription id -> channel id
  std::map<std::uint32_t, ClientChannel> published;  // the client's channels
  bool pong_pending = false;
};

}  // namespace

struct FoxgloveServer::Impl {
  ServerOptions opt;
  OnPublish on_publish;
  WsServer ws;
  std::thread thread;
  std::uint16_t port = 0;
  mutable std::mutex m;  // clients, channels, stats
  std::map<Hdl, Client, std::owner_less<Hdl>> clients;
  std::map<std::uint32_t, Channel> channels;
  ServerStats st;
  std::vector<std::uint8_t> frame;  // send(): one Message Data frame, reused
  bool stopped = false;
  std::string session =
      std::to_string(::getpid()) + "-" + std::to_string(std::chrono::system_clock::now().time_since_epoch().count());

  void text(const Hdl& h, const json& j) {
    websocketpp::lib::error_code ec;
    ws.send(h, j.dump(), websocketpp::frame::opcode::text, ec);  // a failed send: the close handler follows
  }
  // level: 0 info, 1 warning, 2 error (the protocol's Status message)
  void status(const Hdl& h, int level, const std::string& message) {
    text(h, json{{"op", "status"}, {"level", level}, {"message", message}});
  }

  void on_open(const Hdl& h) {
    json chans = json::array();
    {
      std::lock_guard<std::mutex> lk(m);
      clients.try_emplace(h);
      ++st.connections;
      for (const auto& [id, c] : channels) chans.push_back(channel_json(c));
    }
    json caps = json::array();
    if (opt.allow_publish) caps.push_back("clientPublish");
    text(h, json{{"op", "serverInfo"},
                 {"name", opt.name},
                 {"capabilities", caps},
                 {"supportedEncodings", json::array({"cdr"})},
                 {"metadata", json::object()},
                 {"sessionId", session}});
    if (!chans.empty()) text(h, json{{"op", "advertise"}, {"channels", chans}});
  }

  void on_close(const Hdl& h) {
    std::lock_guard<std::mutex> lk(m);
    const auto it = clients.find(h);
    if (it == clients.end()) return;
    st.subscriptions -= it->second.subs.size();
    clients.erase(it);
  }

  // A protocol error: counted, told to the client, the connection kept.
  void refuse(const Hdl& h, const std::string& why) {
    {
      std::lock_guard<std::mutex> lk(m);
      ++st.protocol_errors;
    }
    status(h, 2, why);
  }

  void on_text(const Hdl& h, const std::string& payload) {
    json j;
    try {
      j = json::parse(payload);
    } catch (const json::exception& e) {
      refuse(h, std::string("not JSON: ") + e.what());
      return;
    }
    if (!j.is_object() || !j.contains("op") || !j["op"].is_string()) {
      refuse(h, "a text message must be a JSON object with a string \"op\"");
      return;
    }
    const std::string op = j["op"].get<std::string>();
    try {
      if (op == "subscribe") {
        subscribe(h, j.at("subscriptions"));
      } else if (op == "unsubscribe") {
        unsubscribe(h, j.at("subscriptionIds"));
      } else if (op == "advertise") {
        client_advertise(h, j.at("channels"));
      } else if (op == "unadvertise") {
        client_unadvertise(h, j.at("channelIds"));
      } else {
        refuse(h, "op '" + op + "' is not supported by marc bridge (subscribe, unsubscribe, advertise, unadvertise)");
      }
    } catch (const json::exception& e) {
      refuse(h, "op '" + op + "': " + e.what());
    }
  }

  void subscribe(const Hdl& h, const json& subs) {
    std::vector<std::string> errors;
    {
      std::lock_guard<std::mutex> lk(m);
      auto it = clients.find(h);
      if (it == clients.end()) return;
      for (const auto& s : subs) {
        const auto id = s.at("id").get<std::uint32_t>();
        const auto ch = s.at("channelId").get<std::uint32_t>();
        if (!channels.count(ch)) {
          errors.push_back("subscribe: no channel " + std::to_string(ch));
        } else if (it->second.subs.count(id)) {
          errors.push_back("subscribe: subscription id " + std::to_string(id) + " is in use");
        } else {
          it->second.subs[id] = ch;
          ++st.subscriptions;
        }
      }
      st.protocol_errors += errors.size();
    }
    for (const auto& e : errors) status(h, 2, e);
  }

  void unsubscribe(const Hdl& h, const json& ids) {
    std::lock_guard<std::mutex> lk(m);
    auto it = clients.find(h);
    if (it == clients.end()) return;
    for (const auto& i : ids) st.subscriptions -= it->second.subs.erase(i.get<std::uint32_t>());
  }

  void client_advertise(const Hdl& h, const json& chans) {
    std::vector<std::string> errors;
    {
      std::lock_guard<std::mutex> lk(m);
      auto it = clients.find(h);
      if (it == clients.end()) return;
      for (const auto& c : chans) {
        const auto id = c.at("id").get<std::uint32_t>();
        ClientChannel cc{c.at("topic").get<std::string>(), c.at("encoding").get<std::string>(),
                         c.value("schemaName", std::string())};
        if (!opt.allow_publish) {
          errors.push_back("advertise " + cc.topic + ": publishing is off (start marc bridge with --allow-publish)");
        } else if (std::find(opt.publishable.begin(), opt.publishable.end(), cc.topic) == opt.publishable.end()) {
          std::string list;
          for (const auto& t : opt.publishable) list += (list.empty() ? "" : ", ") + t;
          errors.push_back("advertise " + cc.topic + ": not a topic a client may publish on (" + list + ")");
        } else {
          it->second.published[id] = std::move(cc);
        }
      }
      st.publish_refused += errors.size();
    }
    for (const auto& e : errors) status(h, 2, e);
  }

  void client_unadvertise(const Hdl& h, const json& ids) {
    std::lock_guard<std::mutex> lk(m);
    auto it = clients.find(h);
    if (it == clients.end()) return;
    for (const auto& i : ids) it->second.published.erase(i.get<std::uint32_t>());
  }

  void on_binary(const Hdl& h, const std::string& payload) {
    const auto* p = reinterpret_cast<const std::uint8_t*>(payload.data());
    if (payload.size() < 5 || p[0] != kClientMessageData) {
      refuse(h, payload.empty() ? "an empty binary message"
                                : "binary opcode " + std::to_string(p[0]) + " with " + std::to_string(payload.size()) +
                                      " bytes: only Client Message Data (opcode 1, channel id, payload) is taken");
      return;
    }
    const std::uint32_t ch = get_u32(p + 1);
    ClientChannel cc;
    {
      std::lock_guard<std::mutex> lk(m);
      auto it = clients.find(h);
      if (it == clients.end()) return;
      const auto c = it->second.published.find(ch);
      if (c == it->second.published.end()) {
        ++st.publish_refused;
      } else {
        cc = c->second;
      }
    }
    if (cc.topic.empty()) {
      status(h, 2, "message on client channel " + std::to_string(ch) + ": not advertised (or refused when it was)");
      return;
    }
    std::string why = on_publish
                          ? on_publish(ClientMessage{cc.topic, cc.schema_name, cc.encoding, p + 5, payload.size() - 5})
                          : std::string("this server takes no client messages");
    {
      std::lock_guard<std::mutex> lk(m);
      ++(why.empty() ? st.published : st.publish_refused);
    }
    if (!why.empty()) status(h, 2, cc.topic + ": " + why);
  }

  void on_message(const Hdl& h, const WsServer::message_ptr& msg) {
    if (msg->get_opcode() == websocketpp::frame::opcode::text) {
      on_text(h, msg->get_payload());
    } else {
      on_binary(h, msg->get_payload());
    }
  }

  // Every ping_period: a ping to each client that answered its last one. websocketpp's ping()
  // cancels the pong timer of the ping before it, so a client is not pinged again while a ping
  // is unanswered: its timer runs out and the pong timeout handler below drops it.
  void ping_all() {
    std::vector<Hdl> hs;
    {
      std::lock_guard<std::mutex> lk(m);
      if (stopped) return;
      for (auto& [h, c] : clients) {
        if (c.pong_pending) continue;
        c.pong_pending = true;
        hs.push_back(h);
      }
    }
    for (const auto& h : hs) {
      websocketpp::lib::error_code ec;
      ws.ping(h, "marc", ec);
    }
    ws.set_timer(opt.ping_period_ms, [this](const websocketpp::lib::error_code& ec) {
      if (!ec) ping_all();
    });
  }
};

FoxgloveServer::FoxgloveServer(ServerOptions options, OnPublish on_publish) : impl_(std::make_unique<Impl>()) {
  Impl& s = *impl_;
  s.opt = std::move(options);
  s.on_publish = std::move(on_publish);
  s.ws.clear_access_channels(websocketpp::log::alevel::all);
  s.ws.clear_error_channels(websocketpp::log::elevel::all);
  s.ws.init_asio();
  s.ws.set_reuse_addr(true);
  s.ws.set_pong_timeout(static_cast<long>(s.opt.pong_timeout_ms));
  // A client's messages are JSON orders and small samples: 1 MiB is far above any of them and
  // bounds what one client can make the server buffer (websocketpp's default is 32 MiB).
  s.ws.set_max_message_size(1u << 20);
  s.ws.set_validate_handler([&s](const Hdl& h) {
    auto con = s.ws.get_con_from_hdl(h);
    const auto& protos = con->get_requested_subprotocols();
    if (std::find(protos.begin(), protos.end(), kSubprotocol) == protos.end()) {
      con->set_status(websocketpp::http::status_code::bad_request);
      con->set_body(std::string("marc bridge speaks the subprotocol ") + kSubprotocol + " only\n");
      return false;
    }
    con->select_subprotocol(kSubprotocol);
    return true;
  });
  // Each frame goes out at once (no Nagle: a 100 Hz stream of small frames waited for the
  // peer's delayed ACK otherwise), and the kernel's share of a slow client's backlog is bounded.
  s.ws.set_socket_init_handler([&s](const Hdl&, asio::ip::tcp::socket& sock) {
    asio::error_code ec;
    sock.set_option(asio::ip::tcp::no_delay(true), ec);
    if (s.opt.socket_send_buffer > 0)
      sock.set_option(asio::socket_base::send_buffer_size(s.opt.socket_send_buffer), ec);
  });
  s.ws.set_open_handler([&s](const Hdl& h) { s.on_open(h); });
  s.ws.set_close_handler([&s](const Hdl& h) { s.on_close(h); });
  s.ws.set_fail_handler([&s](const Hdl& h) { s.on_close(h); });
  s.ws.set_message_handler([&s](const Hdl& h, const WsServer::message_ptr& msg) { s.on_message(h, msg); });
  s.ws.set_pong_handler([&s](const Hdl& h, const std::string&) {
    std::lock_guard<std::mutex> lk(s.m);
    if (const auto it = s.clients.find(h); it != s.clients.end()) it->second.pong_pending = false;
  });
  s.ws.set_pong_timeout_handler([&s](const Hdl& h, const std::string&) {
    {
      std::lock_guard<std::mutex> lk(s.m);
      ++s.st.timed_out;
    }
    websocketpp::lib::error_code ec;
    const auto con = s.ws.get_con_from_hdl(h, ec);
    if (!ec && con) con->terminate(ec);
  });
  try {
    s.ws.listen(asio::ip::tcp::endpoint(asio::ip::make_address(s.opt.address), s.opt.port));
    s.ws.start_accept();
  } catch (const std::exception& e) {
    throw std::runtime_error("cannot listen on " + s.opt.address + ":" + std::to_string(s.opt.port) + " (" + e.what() +
                             "): choose another --port or --address");
  }
  websocketpp::lib::error_code ec;
  s.port = s.ws.get_local_endpoint(ec).port();
  s.ws.set_timer(s.opt.ping_period_ms, [&s](const websocketpp::lib::error_code& e) {
    if (!e) s.ping_all();
  });
  s.thread = std::thread([&s] {
    try {
      s.ws.run();
    } catch (const std::exception&) {
      // run() ends with the io context; a handler's exception ends the server (stop() joins)
    }
  });
}

FoxgloveServer::~FoxgloveServer() { stop(); }

void FoxgloveServer::stop() {
  Impl& s = *impl_;
  std::vector<Hdl> hs;
  {
    std::lock_guard<std::mutex> lk(s.m);
    if (s.stopped) return;
    s.stopped = true;
    for (const auto& [h, c] : s.clients) hs.push_back(h);
  }
  websocketpp::lib::error_code ec;
  s.ws.stop_listening(ec);
  for (const auto& h : hs) s.ws.close(h, websocketpp::close::status::going_away, "marc bridge stops", ec);
  // The closes are sent by the server's thread: give them up to a second, then end it.
  for (int i = 0; i < 100; ++i) {
    {
      std::lock_guard<std::mutex> lk(s.m);
      if (s.clients.empty()) break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  s.ws.stop();
  if (s.thread.joinable()) s.thread.join();
}

std::uint16_t FoxgloveServer::port() const { return impl_->port; }

void FoxgloveServer::advertise(const Channel& c) {
  Impl& s = *impl_;
  std::vector<Hdl> hs;
  {
    std::lock_guard<std::mutex> lk(s.m);
    s.channels[c.id] = c;
    for (const auto& [h, cl] : s.clients) hs.push_back(h);
  }
  const json j{{"op", "advertise"}, {"channels", json::array({channel_json(c)})}};
  for (const auto& h : hs) s.text(h, j);
}

void FoxgloveServer::send(std::uint32_t channel, std::uint64_t receive_ns, const std::uint8_t* data, std::size_t size) {
  Impl& s = *impl_;
  std::lock_guard<std::mutex> lk(s.m);
  if (s.stopped) return;
  s.frame.resize(13 + size);
  s.frame[0] = kMessageData;
  put_u64(s.frame.data() + 5, receive_ns);
  if (size) std::memcpy(s.frame.data() + 13, data, size);
  for (auto& [h, c] : s.clients) {
    for (const auto& [sub, ch] : c.subs) {
      if (ch != channel) continue;
      websocketpp::lib::error_code ec;
      auto con = s.ws.get_con_from_hdl(h, ec);
      if (ec || !con) continue;
      if (con->get_buffered_amount() > s.opt.max_buffered) {
        ++s.st.dropped_slow;
        continue;
      }
      put_u32(s.frame.data() + 1, sub);
      con->send(s.frame.data(), s.frame.size(), websocketpp::frame::opcode::binary);
      ++s.st.messages_sent;
      s.st.bytes_sent += s.frame.size();
    }
  }
}

ServerStats FoxgloveServer::stats() const {
  std::lock_guard<std::mutex> lk(impl_->m);
  ServerStats s = impl_->st;
  s.clients = impl_->clients.size();
  return s;
}

}  // namespace marc::bridge
