// scripts/capture (docs/recording.md §10): a Fast DDS and a Cyclone DDS marc_bus_peer exchange
// samples on domain 143 while the script captures the domain's RTPS ports on lo; Wireshark's
// RTPS dissector must see DATA of user writers from both vendors (01.0f eProsima, 01.10
// Eclipse). Needs tshark and root (capturing on lo). Domain ids 143..144 (this file only).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "support/process.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string tmp(const std::string& n) {
  return (std::filesystem::temp_directory_path() / ("marc_capture_test_" + std::to_string(::getpid()) + "_" + n))
      .string();
}

// packets, DATA submessages, packets with DATA of user writers: the summary's row of a vendor.
struct Row {
  long packets = -1, data = -1, user_data = -1;
};
Row row(const std::string& summary, const std::string& vendor_id) {
  std::smatch m;
  Row r;
  if (std::regex_search(summary, m, std::regex("  " + vendor_id + R"( [A-Za-z ]+? +(\d+) +(\d+) +(\d+))"))) {
    r = {std::stol(m[1].str()), std::stol(m[2].str()), std::stol(m[3].str())};
  }
  return r;
}

TEST(Capture, SeesDataOfBothVendorsOnTheWire) {
  if (std::system("command -v tshark >/dev/null 2>&1") != 0) GTEST_SKIP() << "tshark is not installed (scripts/setup)";
  if (::geteuid() != 0) GTEST_SKIP() << "capturing on lo needs root";
  const std::string out = tmp("x.pcapng");
  marc::test::Child cap({"/bin/bash", MARC_CAPTURE_SCRIPT, "--domain", "143", "--duration", "8", "--out", out},
                        tmp("cap.out"), tmp("cap.err"));
  // tshark says so once it listens (its stderr goes to OUT.log until it ends).
  ASSERT_FALSE(marc::test::wait_for_match(out + ".log", "Capturing on", 20s).empty())
      << marc::test::slurp(tmp("cap.err")) << marc::test::slurp(out + ".log");
  // A peer on the next domain: its traffic is outside the capture filter.
  marc::test::Child other({marc::test::bin_dir() + "/marc_bus_peer", "pong", "--dds", "cyclonedds", "--domain", "144",
                           "--linger-ms", "5000"});
  marc::test::Child pong({marc::test::bin_dir() + "/marc_bus_peer", "pong", "--dds", "cyclonedds", "--domain", "143",
                          "--linger-ms", "6000"},
                         tmp("pong.out"), tmp("pong.err"));
  marc::test::Child ping(
      {marc::test::bin_dir() + "/marc_bus_peer", "stream", "--dds", "fastdds", "--domain", "143", "--topic",
       "test/ping", "--echo-topic", "test/pong", "--count", "40", "--period-ms", "20", "--linger-ms", "5000"},
      tmp("ping.out"), tmp("ping.err"));
  EXPECT_EQ(ping.wait(20s), 0) << marc::test::slurp(tmp("ping.err"));
  const std::string p = marc::test::slurp(tmp("ping.out"));
  EXPECT_NE(p.find("published 40"), std::string::npos) << p;
  std::smatch m;
  // How many answers reached the Fast DDS reader is not asserted: in a clean-clone run the
  // Cyclone pong answered (471 DATA packets of its user writer on the wire, resent) and the
  // Fast DDS reader, matched, took none: the early-Fast-DDS-reader/Cyclone-writer problem of
  // docs/recording.md. What this test checks is the wire: both vendors' user DATA below.
  ASSERT_TRUE(std::regex_search(p, m, std::regex(R"(echoed (\d+))"))) << p;
  ASSERT_EQ(cap.wait(30s), 0) << marc::test::slurp(tmp("cap.err"));
  pong.wait(10s);
  other.wait(10s);

  const std::string s = marc::test::slurp(tmp("cap.out"));
  ASSERT_TRUE(fs::exists(out));
  EXPECT_GT(fs::file_size(out), 1000u);
  ASSERT_TRUE(std::regex_search(s, m, std::regex(R"(RTPS packets: (\d+))"))) << s;
  EXPECT_GT(std::stol(m[1].str()), 40) << s;
  EXPECT_NE(s.find("DATA "), std::string::npos) << s;
  EXPECT_NE(s.find("HEARTBEAT"), std::string::npos) << s;  // reliable writers
  EXPECT_NE(s.find("ACKNACK"), std::string::npos) << s;
  const Row fast = row(s, "01.0f"), cyc = row(s, "01.10");
  // Both vendors' user writers sent DATA: the pings (Fast DDS) and the pongs (Cyclone).
  EXPECT_GT(fast.user_data, 0) << s;
  EXPECT_GT(cyc.user_data, 0) << s;
  EXPECT_GE(fast.data, fast.user_data) << s;
  EXPECT_GE(cyc.data, cyc.user_data) << s;
  // Only domain 143's ports are in the file (the domain-144 peer is not).
  const std::string ports = tmp("ports.txt");
  const std::string cmd =
      "tshark -r '" + out + "' -T fields -e udp.srcport -e udp.dstport > '" + ports + "' 2>/dev/null";
  ASSERT_EQ(std::system(cmd.c_str()), 0);
  const std::string pl = marc::test::slurp(ports);
  // Every packet has one end in the domain's range (the other may be an ephemeral port).
  long in = 0, outside = 0;
  std::istringstream lines(pl);
  for (std::string line; std::getline(lines, line);) {
    std::smatch pm;
    if (!std::regex_search(line, pm, std::regex(R"((\d+)\s+(\d+))"))) continue;
    const long a = std::stol(pm[1].str()), b = std::stol(pm[2].str());
    auto dom = [](long port) { return port >= 7400 + 250 * 143 && port <= 7400 + 250 * 143 + 249; };
    if (dom(a) || dom(b))
      ++in;
    else
      ++outside;
  }
  EXPECT_GT(in, 40);
  EXPECT_EQ(outside, 0);
  // Plain discovery carries the type names (what Security.ACaptureOfASecureMixedMission… finds none of).
  EXPECT_NE(marc::test::slurp(out).find("marc::sensors::GpsSample"), std::string::npos);
}

}  // namespace
