// Shared by the JSON-lines benchmark drivers: percentile stats and Cyclone's own ddsperf
// ping-pong on loopback (the floor every DDS figure is compared with, measured in the same run).
#pragma once

#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "support/process.hpp"

namespace marc::bench {

struct Stats {
  double p50, p99, max;
};

inline Stats stats_of(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto at = [&](double q) { return v[std::min(v.size() - 1, static_cast<std::size_t>(q * v.size()))]; };
  return {at(0.50), at(0.99), v.back()};
}

// ddsperf ping-pong on loopback, same interface pinning as ours: median of its per-second
// p50 and p99 lines, as round trips.
//
// ddsperf's "ping" lines are NOT round trips: it records (t_pong_received - t_ping_sent) / 2
// per sample, a one-way estimate. Its rate shows it: one ping in flight, "cnt 25541" round trips
// in a second with "mean 19.4us" is 39.2 us a round trip = 2 x the printed mean. So every printed
// percentile is doubled here, and `rate_rtt_us` (1 s / cnt, the mean round trip implied by the
// rate) is kept as a check that the doubling is right on the ddsperf in use.
struct DdsperfFloor {
  Stats rtt;               // round trip: 2 x ddsperf's printed percentiles
  double rate_rtt_us;      // median over seconds of 1e6 / cnt
  double printed_mean_us;  // median over seconds of ddsperf's own "mean"
};

// rate_hz > 0: pings at that rate instead of back to back ("ping 100Hz"): the round trip at the
// system's own rate, where the CPUs go idle between samples and each one pays the wake-up
// (rate_rtt_us is then meaningless: cnt is the rate).
inline bool ddsperf_floor(int domain, double seconds, DdsperfFloor& out, int rate_hz = 0) {
  const std::string uri =
      "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  marc::test::Child pong({"/usr/bin/ddsperf", "-i", std::to_string(domain), "pong"}, "/dev/null",
                         "/dev/null");  // stdout: JSON lines only
  const std::string cmd = "/usr/bin/ddsperf -i " + std::to_string(domain) + " -D " +
                          std::to_string(static_cast<int>(seconds)) + " ping" +
                          (rate_hz > 0 ? " " + std::to_string(rate_hz) + "Hz" : std::string()) + " 2>&1";
  FILE* f = ::popen(cmd.c_str(), "r");
  ::unsetenv("CYCLONEDDS_URI");
  if (!f) return false;
  std::vector<double> p50s, p99s, maxs, rate_rtts, means;
  char buf[512];
  while (std::fgets(buf, sizeof buf, f)) {
    double mean, mn, p50, p90, p99, mx, cnt;
    const char* s = std::strstr(buf, "mean ");
    if (s &&
        std::sscanf(s, "mean %lfus min %lfus 50%% %lfus 90%% %lfus 99%% %lfus max %lfus cnt %lf", &mean, &mn, &p50,
                    &p90, &p99, &mx, &cnt) == 7 &&
        cnt > 0) {
      p50s.push_back(2 * p50), p99s.push_back(2 * p99), maxs.push_back(2 * mx);
      rate_rtts.push_back(1e6 / cnt);
      means.push_back(mean);
    }
  }
  ::pclose(f);
  pong.signal(SIGTERM);
  pong.wait(std::chrono::seconds(5));
  if (p50s.empty()) return false;
  out.rtt = {stats_of(p50s).p50, stats_of(p99s).p50, *std::max_element(maxs.begin(), maxs.end())};
  out.rate_rtt_us = stats_of(rate_rtts).p50;
  out.printed_mean_us = stats_of(means).p50;
  return true;
}

}  // namespace marc::bench
