// marc bridge (issue 22 §1) against a running system, with the Foxglove WebSocket protocol's
// own client library (@foxglove/ws-protocol, tests/tools/mcap_node/bridge_client.mjs), no
// client of ours: a lockstep case-2 run watched live (estimate and fault vector decoded with
// @foxglove/omgidl-serialization from the advertised schemas) and compared byte for byte with
// the same run's recording, beside a client that subscribes to everything and vanishes; and
// client publishing, refused without --allow-publish, validated with it. Domains: leased.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "marc/record/reader.hpp"
#include "marc/types/types.hpp"
#include "support/domains.hpp"
#include "support/node_tools.hpp"
#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }
std::string slurp(const fs::path& p) { return marc::test::slurp(p.string()); }

std::string to_hex(const std::vector<std::byte>& b) {
  static const char* d = "0123456789abcdef";
  std::string s;
  s.reserve(b.size() * 2);
  for (std::byte x : b) {
    s += d[std::to_integer<int>(x) >> 4];
    s += d[std::to_integer<int>(x) & 15];
  }
  return s;
}

// The bridge started and listening: its port, from its first line.
struct Bridge {
  std::unique_ptr<marc::test::Child> child;
  int port = 0;
};
Bridge start_bridge(const fs::path& dir, const std::string& tag, int domain, std::vector<std::string> extra) {
  std::vector<std::string> argv{
      bin("marc"), "bridge", "--dds",      "cyclonedds", "--domain", std::to_string(domain),
      "--port",    "0",      "--duration", "300",        "--json",   (dir / (tag + ".json")).string()};
  argv.insert(argv.end(), extra.begin(), extra.end());
  Bridge b;
  b.child = std::make_unique<marc::test::Child>(argv, (dir / (tag + ".out")).string(), (dir / (tag + ".err")).string());
  const auto port = marc::test::wait_for_match((dir / (tag + ".err")).string(), R"(on ws://127\.0\.0\.1:(\d+))", 20s);
  EXPECT_FALSE(port.empty()) << slurp(dir / (tag + ".err"));
  b.port = port.empty() ? 0 : std::stoi(port);
  return b;
}

std::unique_ptr<marc::test::Child> node_client(const fs::path& dir, const std::string& tag,
                                               const std::vector<std::string>& args) {
  std::vector<std::string> argv{"/usr/bin/env", "node", std::string(MARC_NODE_WORK) + "/bridge_client.mjs"};
  argv.insert(argv.end(), args.begin(), args.end());
  return std::make_unique<marc::test::Child>(argv, (dir / (tag + ".json")).string(), (dir / (tag + ".err")).string());
}

double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}
double quantile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())))];
}

TEST(Bridge, AFoxgloveClientWatchesACase2RunLiveWithTheRecordedBytesBesideAClientThatVanishes) {
  if (!marc::test::have_node()) GTEST_SKIP() << "node is not installed";
  const std::string ready =
      marc::test::prepare_node_tools(MARC_NODE_SRC, MARC_NODE_WORK, {"bridge_client.mjs", "check_well_known.mjs"});
  ASSERT_TRUE(ready.empty()) << ready;
  const fs::path dir = fs::temp_directory_path() / ("marc_bridge_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  marc::test::set_scenario_env("2", 2, dir, controller);
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const std::string d = std::to_string(domain.id());

  marc::test::Child rec({bin("marc"), "record", "--out", (dir / "run.mcap").string(), "--dds", "cyclonedds", "--domain",
                         d, "--duration", "300", "--foxglove"},
                        (dir / "rec.out").string(), (dir / "rec.err").string());
  ASSERT_FALSE(marc::test::wait_for_match((dir / "rec.err").string(), "marc record: domain", 20s).empty())
      << slurp(dir / "rec.err");
  Bridge br = start_bridge(dir, "bridge", domain.id(), {"--foxglove"});
  ASSERT_GT(br.port, 0);
  const std::string url = "ws://127.0.0.1:" + std::to_string(br.port);
  auto client = node_client(dir, "client",
                            {"watch", url,
                             "marc/estimation/state,marc/monitor/fault_vector,/foxglove/pose,/foxglove/tf,/"
                             "foxglove/path,/foxglove/gps"});
  {
    marc::test::Child sup({bin("marc"), "launch", "agents", "--domain", d, "--log-dir", (dir / "logs").string()},
                          (dir / "launch.out").string());
    ASSERT_EQ(sup.wait(200s), 0) << slurp(dir / "launch.out");
  }
  ASSERT_NE(slurp(dir / "launch.out").find("reached"), std::string::npos) << slurp(dir / "launch.out");
  ASSERT_EQ(client->wait(60s), 0) << slurp(dir / "client.err");
  rec.signal(SIGINT);
  ASSERT_EQ(rec.wait(30s), 0) << slurp(dir / "rec.err");
  br.child->signal(SIGINT);
  ASSERT_EQ(br.child->wait(30s), 0) << slurp(dir / "bridge.err");

  const auto got = nlohmann::json::parse(slurp(dir / "client.json"));
  const auto stats = nlohmann::json::parse(slurp(dir / "bridge.json"));
  EXPECT_EQ(got["serverInfo"]["supportedEncodings"], nlohmann::json::array({"cdr"}));
  EXPECT_EQ(got["serverInfo"]["capabilities"], nlohmann::json::array()) << "no clientPublish without --allow-publish";
  // Each channel's schema is its type's own IDL, not the whole of idl/.
  bool estimate_advertised = false;
  for (const auto& c : got["channels"]) {
    if (c["topic"] == "marc/estimation/state") {
      estimate_advertised = true;
      EXPECT_EQ(c["schemaName"], "marc::estimation::StateEstimate");
      EXPECT_EQ(c["schemaEncoding"], "omgidl");
      EXPECT_LT(c["schemaBytes"].get<int>(), 4096);
    }
  }
  EXPECT_TRUE(estimate_advertised) << got["channels"].dump();

  // The recording of the same run: topic -> step -> bytes (the last sample of a step).
  std::map<std::string, std::map<std::uint64_t, std::string>> recorded;
  std::map<std::string, std::map<std::uint64_t, nlohmann::json>> recorded_json;
  marc::record::McapReader r((dir / "run.mcap").string());
  r.for_each_message([&](const marc::record::MessageView& m) {
    if (!m.channel || !m.schema) return true;
    const std::string& t = m.channel->topic;
    if (t != "marc/estimation/state" && t != "marc/monitor/fault_vector") return true;
    const auto* type = marc::types::find_type(m.schema->name);
    if (!type) return true;
    void* s = type->create();
    if (type->deserialize(reinterpret_cast<const std::uint8_t*>(m.data.data()), m.data.size(), s)) {
      const auto j = type->to_json(s);
      const auto step = j["stamp"]["step"].get<std::uint64_t>();
      recorded[t][step] = to_hex(std::vector<std::byte>(m.data.begin(), m.data.end()));
      recorded_json[t][step] = j;
    }
    type->destroy(s);
    return true;
  });
  ASSERT_GT(recorded["marc/estimation/state"].size(), 1000u);

  // marc record --foxglove: the same derived channels in the file, each message checked by Node
  // against @foxglove/schemas; a pose and a transform per recorded estimate.
  std::size_t estimates_in_file = 0;
  marc::record::McapReader(dir / "run.mcap").for_each_message([&](const marc::record::MessageView& m) {
    estimates_in_file += m.channel && m.channel->topic == "marc/estimation/state";
    return true;
  });
  {
    const std::string cmd = "cd '" + std::string(MARC_NODE_WORK) + "' && node check_well_known.mjs '" +
                            (dir / "run.mcap").string() + "' > '" + (dir / "wk.json").string() + "' 2> '" +
                            (dir / "wk.err").string() + "'";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(dir / "wk.err");
    const auto wk = nlohmann::json::parse(slurp(dir / "wk.json"))["topics"];
    for (const char* t : {"/foxglove/pose", "/foxglove/tf", "/foxglove/path", "/foxglove/gps"}) {
      ASSERT_TRUE(wk.contains(t)) << wk.dump();
      EXPECT_EQ(wk[t]["errors"], nlohmann::json::array()) << t;
    }
    EXPECT_EQ(wk["/foxglove/pose"]["count"].get<std::size_t>(), estimates_in_file);
    EXPECT_EQ(wk["/foxglove/tf"]["count"].get<std::size_t>(), estimates_in_file);
    EXPECT_GT(wk["/foxglove/path"]["lastPoses"].get<int>(), 100);
    EXPECT_GT(wk["/foxglove/gps"]["count"].get<int>(), 0);
  }

  std::map<std::string, std::size_t> live, same;
  std::vector<double> latency_ms;
  std::uint64_t first_ns = 0, last_ns = 0;
  // --foxglove: each message conforms to @foxglove/schemas' definition; the pose is the
  // estimate received at the same time; the path grows; the GPS fix is near the origin (0, 0).
  // The client subscribes to each channel as it is advertised (the derived ones with the first
  // of the estimate and the GPS): from the latest of the three first messages on, every estimate
  // has its pose and its transform, and every pose is its estimate.
  const auto at = [](const nlohmann::json& m) { return std::stoull(m["receive_ns"].get<std::string>()); };
  std::map<std::string, std::uint64_t> first;  // topic -> its first message's receive_ns
  for (const auto& m : got["messages"]) first.try_emplace(m["topic"].get<std::string>(), at(m));
  const std::uint64_t from = std::max({first["marc/estimation/state"], first["/foxglove/pose"], first["/foxglove/tf"]});
  std::map<std::string, double> estimate_x_at;  // receive_ns -> x
  std::size_t estimates = 0, estimates_from = 0, poses_from = 0, tfs_from = 0, poses_matched = 0, longest_path = 0;
  for (const auto& m : got["messages"]) {
    if (m["topic"] != "marc/estimation/state") continue;
    ++estimates;
    estimates_from += at(m) >= from;
    estimate_x_at[m["receive_ns"].get<std::string>()] = m["value"]["x"];
  }
  for (const auto& m : got["messages"]) {
    const std::string t = m["topic"];
    if (t.rfind("/foxglove/", 0) != 0) continue;
    ++live[t];
    EXPECT_EQ(m["schemaErrors"], nlohmann::json::array()) << t;
    if (t == "/foxglove/pose" && at(m) >= from) {
      ++poses_from;
      const auto it = estimate_x_at.find(m["receive_ns"].get<std::string>());
      if (it != estimate_x_at.end()) poses_matched += m["value"]["pose"]["position"]["x"].get<double>() == it->second;
    } else if (t == "/foxglove/tf") {
      tfs_from += at(m) >= from;
    } else if (t == "/foxglove/path") {
      longest_path = std::max(longest_path, m["value"]["poses"].size());
    } else if (t == "/foxglove/gps") {
      EXPECT_LT(std::abs(m["value"]["latitude"].get<double>()), 0.01);
      EXPECT_LT(std::abs(m["value"]["longitude"].get<double>()), 0.01);
    }
  }
  EXPECT_EQ(poses_from, estimates_from);
  EXPECT_EQ(tfs_from, estimates_from);
  EXPECT_EQ(poses_matched, poses_from);
  EXPECT_GT(estimates_from, estimates * 9 / 10) << "of " << estimates << " estimates";
  EXPECT_GT(live["/foxglove/gps"], 0u);
  EXPECT_GT(longest_path, 100u) << "the path of a ~100 m run at a pose per 5 cm";
  for (const auto& m : got["messages"]) {
    const std::string t = m["topic"];
    if (t.rfind("/foxglove/", 0) == 0) continue;
    const auto step = std::stoull(m["step"].get<std::string>());
    ++live[t];
    const auto it = recorded[t].find(step);
    ASSERT_NE(it, recorded[t].end()) << t << " step " << step << " came live but is not in the recording";
    same[t] += it->second == m["hex"].get<std::string>();
    // Decoded by the registry's library as our own decoder reads the recorded bytes.
    const auto& mine = recorded_json[t][step];
    if (t == "marc/estimation/state") {
      EXPECT_EQ(m["value"]["x"].get<double>(), mine["x"].get<double>()) << "step " << step;
      EXPECT_EQ(m["value"]["theta"].get<double>(), mine["theta"].get<double>()) << "step " << step;
    } else {
      EXPECT_EQ(m["value"]["window"].get<std::uint32_t>(), mine["window"].get<std::uint32_t>());
      EXPECT_EQ(m["value"]["status"], mine["status"]) << "step " << step;
    }
    const std::uint64_t recv = std::stoull(m["receive_ns"].get<std::string>());
    const std::uint64_t arrive = std::stoull(m["arrive_ns"].get<std::string>());
    latency_ms.push_back((static_cast<double>(arrive) - static_cast<double>(recv)) / 1e6);
    first_ns = first_ns ? std::min(first_ns, arrive) : arrive;
    last_ns = std::max(last_ns, arrive);
  }
  for (const std::string t : {"marc/estimation/state", "marc/monitor/fault_vector"}) {
    EXPECT_GT(live[t], 0u) << t;
    EXPECT_EQ(same[t], live[t]) << t << ": bytes that differ from the recording's";
    // From the first live step on, the client missed nothing the recorder got.
    std::uint64_t first_live = UINT64_MAX;
    for (const auto& m : got["messages"]) {
      if (m["topic"] == t) first_live = std::min<std::uint64_t>(first_live, std::stoull(m["step"].get<std::string>()));
    }
    std::size_t expected = 0;
    for (const auto& [step, bytes] : recorded[t]) expected += step >= first_live;
    EXPECT_GE(live[t], expected) << t << ": " << live[t] << " live of " << expected << " recorded from step "
                                 << first_live;
  }
  EXPECT_GT(got["greedyMessages"].get<int>(), 0) << "the client that subscribed to everything got nothing";
  EXPECT_GE(stats["connections"].get<int>(), 2);
  EXPECT_EQ(stats["protocol_errors"].get<int>(), 0);
  const double secs = static_cast<double>(last_ns - first_ns) / 1e9;
  std::printf(
      "[bridge] %zu messages to the watching client in %.2f s (%.0f/s), latency reception->client median "
      "%.3f ms, p99 %.3f ms; bridge: %llu frames, %llu bytes, %llu dropped for slow clients\n",
      got["messages"].size(), secs, secs > 0 ? static_cast<double>(got["messages"].size()) / secs : 0.0,
      median(latency_ms), quantile(latency_ms, 0.99), stats["messages_sent"].get<unsigned long long>(),
      stats["bytes_sent"].get<unsigned long long>(), stats["dropped_slow"].get<unsigned long long>());
}

TEST(Bridge, AClientPublishesAGoalOnlyWithAllowPublishAndWhatDoesNotValidateIsRefused) {
  if (!marc::test::have_node()) GTEST_SKIP() << "node is not installed";
  const std::string ready = marc::test::prepare_node_tools(MARC_NODE_SRC, MARC_NODE_WORK, {"bridge_client.mjs"});
  ASSERT_TRUE(ready.empty()) << ready;
  const fs::path dir = fs::temp_directory_path() / ("marc_bridge_pub_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path schema = dir / "goal.idl";
  std::ofstream(schema) << marc::types::find_type("marc::mission::Goal")->schema_idl;
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const std::string d = std::to_string(domain.id());
  const auto statuses = [](const nlohmann::json& out) {
    std::string all;
    for (const auto& s : out["statuses"]) all += s["message"].get<std::string>() + "\n";
    return all;
  };

  {  // without --allow-publish: no clientPublish, the advertise refused
    Bridge br = start_bridge(dir, "closed", domain.id(), {});
    ASSERT_GT(br.port, 0);
    auto c =
        node_client(dir, "closed_client", {"publish", "ws://127.0.0.1:" + std::to_string(br.port), schema.string()});
    ASSERT_EQ(c->wait(60s), 0) << slurp(dir / "closed_client.err");
    br.child->signal(SIGINT);
    ASSERT_EQ(br.child->wait(30s), 0) << slurp(dir / "closed.err");
    const auto out = nlohmann::json::parse(slurp(dir / "closed_client.json"));
    EXPECT_EQ(out["serverInfo"]["capabilities"], nlohmann::json::array());
    EXPECT_NE(statuses(out).find("publishing is off (start marc bridge with --allow-publish)"), std::string::npos)
        << statuses(out);
    const auto st = nlohmann::json::parse(slurp(dir / "closed.json"));
    EXPECT_EQ(st["published"].get<int>(), 0);
  }

  // With it: the goal reaches a reader on the domain; NaN, an unadvertised channel and a topic
  // that is not an operator topic are refused, each with its reason.
  marc::test::Child echo({bin("marc"), "topic", "echo", "marc/mission/goal", "--json", "--count", "1", "--timeout",
                          "60", "--dds", "cyclonedds", "--domain", d},
                         (dir / "echo.out").string(), (dir / "echo.err").string());
  Bridge br = start_bridge(dir, "open", domain.id(), {"--allow-publish"});
  ASSERT_GT(br.port, 0);
  auto c = node_client(dir, "open_client", {"publish", "ws://127.0.0.1:" + std::to_string(br.port), schema.string()});
  ASSERT_EQ(c->wait(60s), 0) << slurp(dir / "open_client.err");
  EXPECT_EQ(echo.wait(30s), 0) << slurp(dir / "echo.err");
  br.child->signal(SIGINT);
  ASSERT_EQ(br.child->wait(30s), 0) << slurp(dir / "open.err");
  const auto out = nlohmann::json::parse(slurp(dir / "open_client.json"));
  EXPECT_EQ(out["serverInfo"]["capabilities"], nlohmann::json::array({"clientPublish"}));
  const auto echoed = nlohmann::json::parse(slurp(dir / "echo.out"));
  EXPECT_EQ(echoed["x"].get<double>(), 12.5) << echoed.dump();
  EXPECT_EQ(echoed["y"].get<double>(), -3.25);
  EXPECT_EQ(echoed["id"].get<int>(), 7);
  const std::string all = statuses(out);
  EXPECT_NE(all.find("marc/mission/goal: refused:"), std::string::npos) << all;
  EXPECT_NE(all.find("not advertised"), std::string::npos) << all;
  EXPECT_NE(all.find("advertise marc/control/wheel_command: not a topic a client may publish on"), std::string::npos)
      << all;
  const auto st = nlohmann::json::parse(slurp(dir / "open.json"));
  EXPECT_EQ(st["published"].get<int>(), 10);
  EXPECT_EQ(st["publish_invalid"].get<int>(), 1);
  EXPECT_EQ(st["publish_refused"].get<int>(), 3);  // the wheel command's advertise, NaN, the unadvertised channel
}

// Clients that misbehave while a realtime mission streams: malformed messages are answered and
// counted, the connection kept; a client that never answers pings is dropped at the pong
// timeout (6 s after a ping, pings every 2 s); one that stops reading is dropped by the same
// timeout (a blocked client answers no ping), frames beyond its buffer dropped meanwhile (here
// 0.01 MB with a 16 KiB socket send buffer and --foxglove for more bytes). The mission is not
// disturbed.
TEST(Bridge, MalformedSilentAndStalledClientsAreCountedAndDroppedAndDoNotDisturbTheMission) {
  if (!marc::test::have_node()) GTEST_SKIP() << "node is not installed";
  const std::string ready = marc::test::prepare_node_tools(MARC_NODE_SRC, MARC_NODE_WORK, {"bridge_client.mjs"});
  ASSERT_TRUE(ready.empty()) << ready;
  const fs::path dir = fs::temp_directory_path() / ("marc_bridge_abuse_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const std::string d = std::to_string(domain.id());
  Bridge br = start_bridge(dir, "abused", domain.id(),
                           {"--max-client-buffer", "0.01", "--client-socket-buffer", "16", "--foxglove"});
  ASSERT_GT(br.port, 0);
  // A realtime mission (100 Hz, ~22 s): the clients connect once it streams, so that the
  // stalled one has every channel in its first advertise and reads nothing after it.
  marc::test::Child sup({bin("marc"), "launch", "fbl-realtime", "--domain", d, "--log-dir", (dir / "logs").string()},
                        (dir / "launch.out").string());
  ASSERT_FALSE(
      marc::test::wait_for_match((dir / "abused.err").string(), "first message of marc/estimation/state", 30s).empty())
      << slurp(dir / "abused.err");
  const std::string url = "ws://127.0.0.1:" + std::to_string(br.port);
  auto stalled = node_client(dir, "stalled_client", {"stall", url, "10"});
  auto c = node_client(dir, "abuse_client", {"abuse", url, "14"});
  ASSERT_EQ(stalled->wait(60s), 0) << slurp(dir / "stalled_client.err");
  ASSERT_EQ(c->wait(60s), 0) << slurp(dir / "abuse_client.err");
  EXPECT_EQ(sup.wait(150s), 0) << slurp(dir / "launch.out");
  br.child->signal(SIGINT);
  ASSERT_EQ(br.child->wait(30s), 0) << slurp(dir / "abused.err");
  EXPECT_NE(slurp(dir / "launch.out").find("reached"), std::string::npos) << slurp(dir / "launch.out");
  const auto out = nlohmann::json::parse(slurp(dir / "abuse_client.json"));
  const auto st = nlohmann::json::parse(slurp(dir / "abused.json"));
  ASSERT_EQ(out["malformed"].size(), 4u) << out.dump();
  EXPECT_NE(out["malformed"][0].get<std::string>().find("not JSON"), std::string::npos) << out.dump();
  EXPECT_NE(out["malformed"][1].get<std::string>().find("op 'nope' is not supported"), std::string::npos);
  EXPECT_NE(out["malformed"][2].get<std::string>().find("no channel 99999"), std::string::npos);
  EXPECT_NE(out["malformed"][3].get<std::string>().find("binary opcode 5"), std::string::npos);
  EXPECT_TRUE(out["badStillOpen"].get<bool>());
  EXPECT_EQ(st["protocol_errors"].get<int>(), 4);
  // Dropped between 6 s (the pong timeout) and 6 + 2 s (a ping period) + slack.
  EXPECT_GE(out["silentClosedAfterMs"].get<int>(), 5500) << out.dump();
  EXPECT_LE(out["silentClosedAfterMs"].get<int>(), 11000) << out.dump();
  EXPECT_GE(st["timed_out"].get<int>(), 2);  // the silent client and the stalled one
  EXPECT_GT(nlohmann::json::parse(slurp(dir / "stalled_client.json"))["subscribed"].get<int>(), 5);
  // Not asserted: frames dropped for it. On loopback the kernel takes 1-2 MB into the stalled
  // client's receive buffer before websocketpp's queue grows, and the pong timeout drops the
  // client soon after: 0-18 frames dropped in 9 runs (docs/live-view.md). Its bytes are bounded
  // either way: it is gone within 11 s.
  std::printf(
      "[bridge] a stalled client: %lld frames dropped, %lld sent in all; the silent client dropped after "
      "%d ms\n",
      st["dropped_slow"].get<long long>(), st["messages_sent"].get<long long>(), out["silentClosedAfterMs"].get<int>());
}

}  // namespace
