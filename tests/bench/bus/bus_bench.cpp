// scripts/bench bus: round trip through marc::bus (this process pings, marc_bus_peer pongs) for
// the four vendor pairings, and Cyclone's own ddsperf ping-pong measured in the same run as the
// floor. One JSON object per line: {"suite","metric","value","unit"[,"baseline","ratio"]}.
#include <algorithm>
#include <cstring>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"
#include "support/process.hpp"

using namespace marc;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

struct Stats {
  double p50, p99, max;
};

Stats stats_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))]; };
  return {at(0.50), at(0.99), v.back()};
}

void line(const std::string& metric, double value, const char* unit, double baseline = -1) {
  if (baseline > 0) {
    std::printf("{\"suite\":\"bus\",\"metric\":\"%s\",\"value\":%.2f,\"unit\":\"%s\",\"baseline\":%.2f,\"ratio\":%.3f}\n",
                metric.c_str(), value, unit, baseline, value / baseline);
  } else {
    std::printf("{\"suite\":\"bus\",\"metric\":\"%s\",\"value\":%.2f,\"unit\":\"%s\"}\n", metric.c_str(), value, unit);
  }
  std::fflush(stdout);
}

// ddsperf ping-pong on loopback, same interface pinning as ours: median of its per-second
// p50 and p99 lines.
bool ddsperf_floor(int domain, double seconds, Stats& out) {
  const std::string uri =
      "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  test::Child pong({"/usr/bin/ddsperf", "-i", std::to_string(domain), "pong"});
  const std::string cmd = "/usr/bin/ddsperf -i " + std::to_string(domain) + " -D " +
                          std::to_string(static_cast<int>(seconds)) + " ping 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  ::unsetenv("CYCLONEDDS_URI");
  if (!f) return false;
  std::vector<double> p50s, p99s, maxs;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f)) {
    double mean, mn, p50, p90, p99, mx;
    const char* s = std::strstr(buf, "mean ");
    if (s && std::sscanf(s, "mean %lfus min %lfus 50%% %lfus 90%% %lfus 99%% %lfus max %lfus", &mean,
                         &mn, &p50, &p90, &p99, &mx) == 6) {
      p50s.push_back(p50), p99s.push_back(p99), maxs.push_back(mx);
    }
  }
  ::pclose(f);
  pong.signal(SIGTERM);
  pong.wait(5s);
  if (p50s.empty()) return false;
  out = {stats_of(p50s).p50, stats_of(p99s).p50, *std::max_element(maxs.begin(), maxs.end())};
  return true;
}

Stats ping_pong(bus::Vendor pinger, bus::Vendor ponger, int domain, int count) {
  test::Child peer({test::bin_dir() + "/marc_bus_peer", "pong", "--dds", std::string(bus::to_string(ponger)),
                    "--domain", std::to_string(domain), "--linger-ms", "120000"});
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  auto part = bus::make_participant({pinger, domain, "bench-ping"}, qos);
  const auto q = qos->profile("stream_reliable");
  bus::Waker waker;
  bus::Writer<sensors::GpsSample> w(*part, "test/ping", q);
  bus::Reader<sensors::GpsSample> r(*part, "test/pong", q, {&waker, {}});
  sensors::GpsSample s, back;
  // Wait until the round trip works (discovery on both topics), bounded.
  const auto ready_by = Clock::now() + 20s;
  bool ready = false;
  while (!ready && Clock::now() < ready_by) {
    s.stamp().step(0);
    w.write(s);
    waker.wait_for(50ms);
    while (r.take(back)) ready = true;
  }
  std::vector<double> rtt;
  rtt.reserve(static_cast<std::size_t>(count));
  for (int i = 1; i <= count && ready; ++i) {
    s.stamp().step(static_cast<std::uint64_t>(i));
    const auto t0 = Clock::now();
    w.write(s);
    bool got = false;
    while (!got && Clock::now() - t0 < 1s) {
      waker.wait_for(100ms);
      while (r.take(back)) got = got || back.stamp().step() == static_cast<std::uint64_t>(i);
    }
    if (got) rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  peer.signal(SIGTERM);
  peer.wait(5s);
  if (rtt.empty()) return {-1, -1, -1};
  return stats_of(rtt);
}

}  // namespace

int main(int argc, char** argv) {
  const int count = argc > 1 ? std::atoi(argv[1]) : 5000;
  Stats floor{};
  const bool have_floor = ddsperf_floor(170, 5, floor);
  if (have_floor) {
    line("ddsperf_rtt_p50", floor.p50, "us");
    line("ddsperf_rtt_p99", floor.p99, "us");
  }
  struct P { bus::Vendor a, b; const char* name; };
  const P pairs[] = {{bus::Vendor::kCycloneDds, bus::Vendor::kCycloneDds, "cyclone_cyclone"},
                     {bus::Vendor::kFastDds, bus::Vendor::kFastDds, "fast_fast"},
                     {bus::Vendor::kFastDds, bus::Vendor::kCycloneDds, "fast_cyclone"},
                     {bus::Vendor::kCycloneDds, bus::Vendor::kFastDds, "cyclone_fast"}};
  int domain = 171;
  for (const auto& p : pairs) {
    const Stats s = ping_pong(p.a, p.b, domain++, count);
    const bool cy = p.a == bus::Vendor::kCycloneDds && p.b == bus::Vendor::kCycloneDds;
    line(std::string("rtt_p50_") + p.name, s.p50, "us", cy && have_floor ? floor.p50 : -1);
    line(std::string("rtt_p99_") + p.name, s.p99, "us", cy && have_floor ? floor.p99 : -1);
    line(std::string("rtt_max_") + p.name, s.max, "us");
  }
  return 0;
}
