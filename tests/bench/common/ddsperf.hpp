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
// p50 and p99 lines.
inline bool ddsperf_floor(int domain, double seconds, Stats& out) {
  const std::string uri =
      "<CycloneDDS><Domain id=\"any\"><General><Interfaces><NetworkInterface name=\"lo\"/></Interfaces>"
      "<AllowMulticast>false</AllowMulticast></General><Discovery><ParticipantIndex>auto</ParticipantIndex>"
      "<Peers><Peer address=\"127.0.0.1\"/></Peers></Discovery></Domain></CycloneDDS>";
  ::setenv("CYCLONEDDS_URI", uri.c_str(), 1);
  marc::test::Child pong({"/usr/bin/ddsperf", "-i", std::to_string(domain), "pong"}, "/dev/null", "/dev/null");  // stdout: JSON lines only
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
  pong.wait(std::chrono::seconds(5));
  if (p50s.empty()) return false;
  out = {stats_of(p50s).p50, stats_of(p99s).p50, *std::max_element(maxs.begin(), maxs.end())};
  return true;
}


}  // namespace marc::bench
