// scripts/bench bus: round trip through marc::bus (this process pings, marc_bus_peer pongs) for
// the four vendor pairings, and Cyclone's own ddsperf ping-pong measured in the same run as the
// floor. One JSON object per line: {"suite","metric","value","unit"[,"baseline","ratio"]}.
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bench/common/ddsperf.hpp"
#include "marc/bus/bus.hpp"
#include "support/process.hpp"

using namespace marc;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

namespace {

using bench::ddsperf_floor;
using bench::Stats;
using bench::stats_of;

void line(const std::string& metric, double value, const char* unit, double baseline = -1) {
  if (baseline > 0) {
    std::printf(
        "{\"suite\":\"bus\",\"metric\":\"%s\",\"value\":%.2f,\"unit\":\"%s\",\"baseline\":%.2f,\"ratio\":%.3f}\n",
        metric.c_str(), value, unit, baseline, value / baseline);
  } else {
    std::printf("{\"suite\":\"bus\",\"metric\":\"%s\",\"value\":%.2f,\"unit\":\"%s\"}\n", metric.c_str(), value, unit);
  }
  std::fflush(stdout);
}

// One ping outstanding at a time.
// Waker path: both sides take on an application thread that the listener wakes.
// Listener path: like ddsperf, both sides answer inside their listener — the pong echoes, the
// ping records the round trip and sends the next ping — and the application thread only starts
// the chain and restarts it if a ping is lost (1 s without progress).
Stats ping_pong(bus::Vendor pinger, bus::Vendor ponger, int domain, int count, bool listener) {
  test::Child peer({test::bin_dir() + "/marc_bus_peer", listener ? "pong-listener" : "pong", "--dds",
                    std::string(bus::to_string(ponger)), "--domain", std::to_string(domain), "--linger-ms", "120000"});
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  auto part = bus::make_participant({pinger, domain, "bench-ping"}, qos);
  const auto q = qos->profile("stream_reliable");
  bus::Waker waker;
  bus::Writer<sensors::GpsSample> w(*part, "test/ping", q);

  std::mutex m;  // the chain's state; the listener and the application thread both send
  std::vector<double> rtt;
  rtt.reserve(static_cast<std::size_t>(count));
  std::uint64_t expected = 0;  // step of the ping in flight
  std::uint64_t answered = 0;  // last step whose pong came back
  Clock::time_point sent{};
  sensors::GpsSample ping;
  auto send_locked = [&](std::uint64_t step) {
    expected = step;
    ping.stamp().step(step);
    sent = Clock::now();
    if (!w.write(ping)) std::fprintf(stderr, "bench: ping %llu refused\n", static_cast<unsigned long long>(step));
  };
  bus::SampleHandler<sensors::GpsSample> on_pong;
  if (listener) {
    on_pong = [&](const sensors::GpsSample& s, const bus::SampleInfo&) {
      const auto now = Clock::now();
      std::lock_guard<std::mutex> lk(m);
      if (s.stamp().step() != expected || expected == 0) return;
      answered = expected;
      if (expected <= static_cast<std::uint64_t>(count)) {
        rtt.push_back(std::chrono::duration<double, std::micro>(now - sent).count());
      }
      if (expected < static_cast<std::uint64_t>(count)) {
        send_locked(expected + 1);
      } else {
        waker.notify();  // the only wake-up of the application thread: done (or probe answered)
      }
    };
  }
  // Listener path: the waker is not a reader hook (no wake-up per sample).
  bus::Reader<sensors::GpsSample> r(*part, "test/pong", q, listener ? bus::ReaderHooks{} : bus::ReaderHooks{&waker, {}},
                                    on_pong);
  sensors::GpsSample back;
  auto take_step = [&](std::uint64_t step) {
    bool got = false;
    while (r.take(back)) got = got || back.stamp().step() == step;
    return got;
  };
  auto progress = [&] {
    std::lock_guard<std::mutex> lk(m);
    return rtt.size();
  };
  // Wait until the round trip works (discovery on both topics), bounded.
  const auto ready_by = Clock::now() + 20s;
  const std::uint64_t probe = 1ull << 40;
  bool ready = false;
  for (std::uint64_t k = probe; !ready && Clock::now() < ready_by; ++k) {
    {
      std::lock_guard<std::mutex> lk(m);
      send_locked(k);
    }
    waker.wait_for(50ms);
    if (listener) {
      std::lock_guard<std::mutex> lk(m);
      ready = answered == k;
    } else {
      ready = take_step(k);
    }
  }
  {
    std::lock_guard<std::mutex> lk(m);
    rtt.clear();
  }
  if (ready && listener) {
    const auto give_up = Clock::now() + 120s;
    {
      std::lock_guard<std::mutex> lk(m);
      send_locked(1);
    }
    std::size_t last = 0;
    while (Clock::now() < give_up) {
      waker.wait_for(1s);
      const std::size_t n = progress();
      if (n >= static_cast<std::size_t>(count)) break;
      if (n == last) {  // lost: restart the chain with the next step
        std::lock_guard<std::mutex> lk(m);
        if (expected < static_cast<std::uint64_t>(count)) send_locked(expected + 1);
      }
      last = n;
    }
  }
  for (int i = 1; i <= count && ready && !listener; ++i) {
    const auto step = static_cast<std::uint64_t>(i);
    const auto t0 = Clock::now();
    {
      std::lock_guard<std::mutex> lk(m);
      send_locked(step);
    }
    bool got = false;
    while (!got && Clock::now() - t0 < 1s) {
      got = take_step(step);
      if (!got) waker.wait_for(100ms);
    }
    if (got) rtt.push_back(std::chrono::duration<double, std::micro>(Clock::now() - t0).count());
  }
  peer.signal(SIGTERM);
  peer.wait(5s);
  std::lock_guard<std::mutex> lk(m);
  if (rtt.empty()) return {-1, -1, -1};
  return stats_of(rtt);
}

// The writer check's cost per sample (ReaderHooks::writers_by_role, docs/bus.md "Who may
// write"): a write + take of a wheel command from control.1 on the memory bus (no network, so
// the check is not hidden in transport noise), a checking reader against a plain one, in turns;
// the median of `rounds` rounds of `n` samples each, ns per sample.
std::pair<double, double> writer_check_cost(int n, int rounds) {
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  const std::string topic = "marc/control/wheel_command";
  // One domain per reader kind: each write reaches one reader only.
  struct Side {
    std::unique_ptr<bus::Participant> plant, agent;
    std::unique_ptr<bus::Writer<control::WheelCommand>> w;
    std::unique_ptr<bus::Reader<control::WheelCommand>> r;
    std::vector<double> ns;
  };
  auto side = [&](int domain, bool check) {
    Side sd;
    sd.plant = bus::make_participant({bus::Vendor::kMemory, domain, "plant"}, qos);
    sd.agent = bus::make_participant({bus::Vendor::kMemory, domain, "control.1"}, qos);
    sd.w = std::make_unique<bus::Writer<control::WheelCommand>>(*sd.agent, topic);
    bus::ReaderHooks h;
    h.writers_by_role = check;
    sd.r = std::make_unique<bus::Reader<control::WheelCommand>>(*sd.plant, topic, h);
    return sd;
  };
  Side plain = side(7, false), checked = side(8, true);
  control::WheelCommand c;
  c.wheel(1);
  c.torque(0.5);
  c.agent_id("control.1");
  for (int r = 0; r < rounds; ++r) {
    for (Side* sd : {&plain, &checked}) {
      control::WheelCommand got;
      const auto t0 = Clock::now();
      for (int i = 0; i < n; ++i) {
        c.stamp().step(static_cast<std::uint64_t>(r * n + i));
        if (!sd->w->write(c)) std::fprintf(stderr, "bench: write refused\n");
        if (!sd->r->take(got)) std::fprintf(stderr, "bench: nothing to take\n");
      }
      sd->ns.push_back(std::chrono::duration<double, std::nano>(Clock::now() - t0).count() / n);
    }
  }
  if (checked.r->stats().refused_writers != 0) std::fprintf(stderr, "bench: the check refused control.1\n");
  const auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  return {median(checked.ns), median(plain.ns)};
}

}  // namespace

int main(int argc, char** argv) {
  const int count = argc > 1 ? std::atoi(argv[1]) : 5000;
  const std::string only = argc > 2 ? argv[2] : "";  // run only pairings whose name contains it
  if (std::string("writer_check").find(only) != std::string::npos || only.empty()) {
    const auto [checked, plain] = writer_check_cost(20000, 9);
    line("write_take_ns_writer_check_memory", checked, "ns", plain);
  }
  if (only == "writer_check") return 0;
  bench::DdsperfFloor dp{};
  const bool have_floor = ddsperf_floor(170, 5, dp);
  const Stats floor = dp.rtt;
  if (have_floor) {
    line("ddsperf_rtt_p50", floor.p50, "us");
    line("ddsperf_rtt_p99", floor.p99, "us");
    // The check that ddsperf's printed figures are half a round trip: its rate gives the round trip.
    line("ddsperf_rtt_from_rate", dp.rate_rtt_us, "us", 2 * dp.printed_mean_us);
  }
  struct P {
    bus::Vendor a, b;
    const char* name;
  };
  const P pairs[] = {{bus::Vendor::kCycloneDds, bus::Vendor::kCycloneDds, "cyclone_cyclone"},
                     {bus::Vendor::kFastDds, bus::Vendor::kFastDds, "fast_fast"},
                     {bus::Vendor::kFastDds, bus::Vendor::kCycloneDds, "fast_cyclone"},
                     {bus::Vendor::kCycloneDds, bus::Vendor::kFastDds, "cyclone_fast"}};
  int domain = 171;
  for (const bool listener : {false, true}) {
    for (const auto& p : pairs) {
      const std::string name = std::string(p.name) + (listener ? "_listener" : "_waker");
      const int d = domain++;
      if (name.find(only) == std::string::npos) continue;
      const Stats st = ping_pong(p.a, p.b, d, count, listener);
      const bool cy = p.a == bus::Vendor::kCycloneDds && p.b == bus::Vendor::kCycloneDds;
      line("rtt_p50_" + name, st.p50, "us", cy && have_floor ? floor.p50 : -1);
      line("rtt_p99_" + name, st.p99, "us", cy && have_floor ? floor.p99 : -1);
      line("rtt_max_" + name, st.max, "us");
    }
  }
  return 0;
}
