// Several hosts (issue 6): each host a network namespace (tests/support/netns.sh: veths on a
// bridge in a switch namespace, nothing in the root namespace), one `marc launch --host H` per
// host started inside it, vendors mixed across hosts. A lockstep Fbl mission split over two
// hosts must end exactly as on one host (21.35 s, 0.389 m: docs/services.md), with unicast peers
// and with multicast discovery. Domain ids 160, 161; the planner standby across hosts 162.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <regex>
#include <string>
#include <utility>
#include <vector>

#include "marc/brains/memory_store.hpp"
#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }

// The namespaces of one test; removed however the test ends.
class Hosts {
 public:
  Hosts(std::string prefix, int net) : prefix_(std::move(prefix)), net_(net) {
    down();
    ok_ = run("up") == 0;
  }
  ~Hosts() { down(); }
  bool ok() const { return ok_; }
  std::string ns(int k) const { return prefix_ + "-h" + std::to_string(k); }
  std::string addr(int k) const { return "10." + std::to_string(net_) + ".0." + std::to_string(k); }

 private:
  int run(const std::string& what) const {
    const std::string cmd = std::string(MARC_NETNS_SH) + " " + what + " " + prefix_ + " 2 " + std::to_string(net_);
    return std::system(cmd.c_str());
  }
  void down() const { (void)run("down"); }
  std::string prefix_;
  int net_;
  bool ok_ = false;
};

std::string two_host_system(const Hosts& h, int domain, const fs::path& qos, const std::string& vendor_a,
                            const std::string& vendor_b) {
  return "version: 1\nname: two-hosts\ndomain: " + std::to_string(domain) +
         "\ndds: cyclonedds\nclock: lockstep\nqos: " + qos.string() + "\nhosts:\n  a: {netns: " + h.ns(1) +
         ", iface: v1}\n  b: {netns: " + h.ns(2) +
         ", iface: v2}\nprocesses:\n"
         "  - {name: plant, role: plant, host: a, dds: " +
         vendor_a +
         "}\n"
         "  - {name: estimator, role: estimator, host: a, dds: " +
         vendor_b +
         "}\n"
         "  - {name: navigator, role: navigator, host: b, dds: " +
         vendor_a +
         "}\n"
         "  - {name: fbl, role: fbl, host: b, dds: " +
         vendor_b +
         "}\n"
         "mission:\n  goal: [35, 35]\n  host: a\n  timeout: 90s\n";
}

// QoS file of the repository with the participant section for these hosts.
fs::path qos_for(const fs::path& dir, const Hosts& h, bool multicast) {
  std::ifstream in(MARC_QOS_FILE);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  text = std::regex_replace(text, std::regex(R"(\n  multicast: false[^\n]*)"),
                            std::string("\n  multicast: ") + (multicast ? "true" : "false"));
  text = std::regex_replace(text, std::regex(R"(\n  peers: \[[^\]]*\])"),
                            "\n  peers: [" + h.addr(1) + ", " + h.addr(2) + "]");
  fs::path p = dir / "qos.yaml";
  std::ofstream(p) << text;
  return p;
}

// `marc launch` of `yaml` in both namespaces: host b's share first (no mission), then host a's,
// which runs the mission. Output and logs in `dir` (b.out, a.out, logs-b/, logs-a/).
std::pair<std::unique_ptr<marc::test::Child>, std::unique_ptr<marc::test::Child>> launch_both(const Hosts& h,
                                                                                              const fs::path& yaml,
                                                                                              const fs::path& dir) {
  auto on = [&](int k, const std::string& host, bool mission) {
    std::vector<std::string> argv{"/usr/sbin/ip", "netns",       "exec",   h.ns(k), bin("marc"),
                                  "launch",       yaml.string(), "--host", host};
    if (!mission) argv.push_back("--no-mission");
    argv.insert(argv.end(), {"--log-dir", (dir / ("logs-" + host)).string()});
    return std::make_unique<marc::test::Child>(argv, (dir / (host + ".out")).string(),
                                               (dir / (host + ".err")).string());
  };
  auto b = on(2, "b", false);
  return {std::move(b), on(1, "a", true)};
}

void run_split_mission(const std::string& tag, int net, int domain, bool multicast, const std::string& va,
                       const std::string& vb) {
  if (::geteuid() != 0) GTEST_FAIL() << "network namespaces need root (CI runs as root)";
  const fs::path dir = fs::temp_directory_path() / ("marc_multihost_" + tag + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  Hosts h("m" + std::to_string(::getpid() % 100000) + tag.substr(0, 1), net);
  ASSERT_TRUE(h.ok()) << "tests/support/netns.sh up failed (iproute2, root?)";
  const fs::path yaml = dir / "sys.yaml";
  std::ofstream(yaml) << two_host_system(h, domain, qos_for(dir, h, multicast), va, vb);
  const auto [b, a] = launch_both(h, yaml, dir);
  const int rc = a->wait(120s);
  b->signal(SIGTERM);
  EXPECT_EQ(b->wait(30s), 0) << marc::test::slurp((dir / "b.out").string());
  const std::string out = marc::test::slurp((dir / "a.out").string());
  EXPECT_EQ(rc, 0) << out << marc::test::slurp((dir / "a.err").string());
  // Lockstep: the same run as on one host, bit for bit (same seed, same steps): reached at the
  // same step; the outcome's error is taken from the truth sample the mission reader has when
  // it decides (the reached step or one after it), so it is bounded rather than exact.
  EXPECT_NE(out.find("reached      21.35 s"), std::string::npos) << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(reached +21\.35 s +([0-9.]+) m)"))) << out;
  EXPECT_LT(std::stod(m[1].str()), 0.5) << out;
  const std::string nav = marc::test::slurp((dir / "logs-b" / "navigator.log").string());
  EXPECT_NE(nav.find("reached at t = 21.35 s"), std::string::npos) << nav;
}

TEST(MultiHost, TwoHostsUnicastPeersVendorsMixedEndAsOnOneHost) {
  run_split_mission("unicast", 81, 160, false, "cyclonedds", "fastdds");
}

TEST(MultiHost, TwoHostsMulticastDiscoveryEndAsOnOneHost) {
  run_split_mission("multicast", 82, 161, true, "fastdds", "cyclonedds");
}

// The planner's hot standby on another host (issue 6): host a runs the plant, the estimator, the
// navigator, the monitor, the four control agents and the primary planner (Cyclone); host b only
// the standby planner (`standby_host: b`, Fast DDS: vendors mixed across the bridge). Thesis case
// 2 in real time: once the primary has excluded enc1 and the standby has mirrored that over the
// bridge, the primary is killed; the standby on b takes the role with enc1 still excluded, the
// restarted primary takes it back, the mission reaches its goal and enc1 is never let back in.
TEST(MultiHost, APlannerStandbyOnAnotherHostTakesOverWithTheLatchedExclusionAndHandsBack) {
  if (::geteuid() != 0) GTEST_FAIL() << "network namespaces need root (CI runs as root)";
  const fs::path dir = fs::temp_directory_path() / ("marc_multihost_standby_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  marc::test::set_scenario_env("2", 2, dir, controller);
  Hosts h("m" + std::to_string(::getpid() % 100000) + "s", 83);
  ASSERT_TRUE(h.ok()) << "tests/support/netns.sh up failed (iproute2, root?)";
  std::string sys = marc::test::slurp(MARC_SYSTEMS_DIR "/agents-realtime.yaml");
  const auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = sys.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    sys.replace(at, from.size(), to);
  };
  replace("domain: 42\n", "domain: 162\nqos: " + qos_for(dir, h, false).string() + "\nhosts:\n  a: {netns: " + h.ns(1) +
                              ", iface: v1}\n  b: {netns: " + h.ns(2) + ", iface: v2}\n");
  replace("  - {name: planner, role: planner, respawn: on-failure,",
          "  - {name: planner, role: planner, respawn: on-failure, backoff: 2s, dds: fastdds, standby: true, "
          "standby_host: b,");
  sys = std::regex_replace(sys, std::regex(R"(\n  - \{name: ([a-z.0-9]+), role:)"), "\n  - {host: a, name: $1, role:");
  replace("mission:\n", "mission:\n  host: a\n");
  const fs::path yaml = dir / "sys.yaml";
  std::ofstream(yaml) << sys;

  const auto [b, a] = launch_both(h, yaml, dir);
  const fs::path primary = dir / "logs-a" / "planner.log", standby = dir / "logs-b" / "planner.standby.log";
  const auto tail = [](const fs::path& f) { return marc::test::slurp(f.string()); };
  ASSERT_FALSE(marc::test::wait_for_match(primary.string(), "action set_sensor_r: mode 3", 60s).empty())
      << tail(primary) << tail(dir / "a.out");
  // A CI run's standby logged its start and nothing after it (not even "hot standby pair"):
  // stuck in its constructor. If it happens again, its stop deadline puts every thread's stack
  // into its log before the log is printed here.
  const auto standby_evidence = [&] {
    const auto spid = marc::test::wait_for_match(
        (dir / "b.out").string(), R"(planner\.standby \(planner, fastdds, host b\) started, pid (\d+))", 1s);
    return marc::test::stacks_of(spid.empty() ? 0 : std::stoi(spid), standby.string()) + tail(dir / "b.out");
  };
  ASSERT_FALSE(
      marc::test::wait_for_match(standby.string(), R"(mirrored system config \d+ \(excluded mask 0x1\))", 10s).empty())
      << standby_evidence();
  EXPECT_EQ(tail(standby).find("active:"), std::string::npos) << "the standby acted while the primary lived";
  const auto pid = marc::test::wait_for_match((dir / "a.out").string(),
                                              R"(planner \(planner, fastdds, host a\) started, pid (\d+))", 5s);
  ASSERT_FALSE(pid.empty()) << tail(dir / "a.out");
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  EXPECT_FALSE(marc::test::wait_for_match(standby.string(), R"(active: planner lost)", 10s).empty()) << tail(standby);
  EXPECT_FALSE(
      marc::test::wait_for_match(standby.string(), R"(controller\(s\), excluded sensors mask 0x1)", 5s).empty())
      << tail(standby);
  EXPECT_FALSE(
      marc::test::wait_for_match(primary.string(), R"(active: taking the role back from planner\.standby)", 30s)
          .empty())
      << tail(primary);
  EXPECT_FALSE(
      marc::test::wait_for_match(standby.string(), R"(standing by: planner is active with strength 100)", 10s).empty())
      << tail(standby);
  const int rc = a->wait(150s);
  b->signal(SIGTERM);
  EXPECT_EQ(b->wait(30s), 0) << tail(dir / "b.out");
  const std::string out = tail(dir / "a.out");
  EXPECT_EQ(rc, 0) << out << tail(dir / "a.err");
  EXPECT_NE(out.find("reached"), std::string::npos) << out;
  EXPECT_EQ(tail(dir / "logs-a" / "estimator.log").find("R of enc1 = 2"), std::string::npos);
  marc::brains::MemoryStore st(dir / "planner.db.standby");
  EXPECT_TRUE(st.integrity_ok());
  EXPECT_TRUE(st.load_resources().excluded[0]);
  EXPECT_EQ(st.list_controllers().size(), 1u);
}

}  // namespace
