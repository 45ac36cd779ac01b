// Several hosts (issue 6): each host a network namespace (tests/support/netns.sh: veths on a
// bridge in a switch namespace, nothing in the root namespace), one `marc launch --host H` per
// host started inside it, vendors mixed across hosts. A lockstep Fbl mission split over two
// hosts must end exactly as on one host (21.35 s, 0.389 m: docs/services.md), with unicast peers
// and with multicast discovery. Domain ids 160, 161.
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "support/process.hpp"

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
         ", iface: v1}\n  b: {netns: " + h.ns(2) + ", iface: v2}\nprocesses:\n"
         "  - {name: plant, role: plant, host: a, dds: " + vendor_a + "}\n"
         "  - {name: estimator, role: estimator, host: a, dds: " + vendor_b + "}\n"
         "  - {name: navigator, role: navigator, host: b, dds: " + vendor_a + "}\n"
         "  - {name: fbl, role: fbl, host: b, dds: " + vendor_b + "}\n"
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
  const fs::path p = dir / "qos.yaml";
  std::ofstream(p) << text;
  return p;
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
  marc::test::Child b({"/usr/sbin/ip", "netns", "exec", h.ns(2), bin("marc"), "launch", yaml.string(), "--host", "b",
                       "--no-mission", "--log-dir", (dir / "logs-b").string()},
                      (dir / "b.out").string(), (dir / "b.err").string());
  marc::test::Child a({"/usr/sbin/ip", "netns", "exec", h.ns(1), bin("marc"), "launch", yaml.string(), "--host", "a",
                       "--log-dir", (dir / "logs-a").string()},
                      (dir / "a.out").string(), (dir / "a.err").string());
  const int rc = a.wait(120s);
  b.signal(SIGTERM);
  EXPECT_EQ(b.wait(30s), 0) << marc::test::slurp((dir / "b.out").string());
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

}  // namespace
