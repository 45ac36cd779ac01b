// scripts/bench system [STEPS]: the thesis's system with every agent a process (plant,
// estimator, navigator, monitor, planner, 4 control agents), one JSON object per line
// {"suite":"system","metric","value","unit"[,"baseline","ratio"]}:
//   control path (realtime, per vendor): the plant's sensors of step n published -> the 4 wheel
//     commands of step n back at the plant, p50 / p99 / max over STEPS steps (default 10 000),
//     missed 10 ms periods; Cyclone's ddsperf round trip measured in the same run is the
//     baseline (target: p99 <= 3 x ddsperf p99 on Cyclone, 0 missed periods);
//   lockstep throughput with every agent a process, case 1 to its goal (target >= 2000 steps/s);
//   CPU (% of one core) and peak resident memory of every process in the realtime runs;
//   the chain floor (per vendor): the control path's shape with no work in any stage — this
//     process publishes a sample every 10 ms, relay processes (marc_bus_peer relay, answering
//     in their listeners) pass it on as estimator -> navigator -> 4 control agents -> back here,
//     with a passive monitor-like reader and an idle ninth process — p50 / p99 / max and missed
//     periods: what nine processes and four hops cost on this machine before any work is done.
#include <signal.h>
#include <unistd.h>

#include <chrono>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <optional>
#include <regex>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>

#include "bench/common/ddsperf.hpp"
#include "marc/bus/bus.hpp"
#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }

void line(const std::string& metric, double value, const char* unit, double baseline = -1) {
  if (baseline > 0) {
    std::printf(
        "{\"suite\":\"system\",\"metric\":\"%s\",\"value\":%.2f,\"unit\":\"%s\",\"baseline\":%.2f,\"ratio\":%.3f}\n",
        metric.c_str(), value, unit, baseline, value / baseline);
  } else {
    std::printf("{\"suite\":\"system\",\"metric\":\"%s\",\"value\":%.2f,\"unit\":\"%s\"}\n", metric.c_str(), value,
                unit);
  }
  std::fflush(stdout);
}

// rt > 0: the control path (plant, estimator, navigator, control 1-4) under SCHED_FIFO at rt
// (SYSTEM.yaml rt_priority); the monitor and the planner on the normal scheduler.
std::string system_yaml(const std::string& vendor, const std::string& clock, int domain, const fs::path& run,
                        const std::string& controller, std::uint64_t max_steps, bool mission, int rt = 0) {
  const std::string fifo = rt > 0 ? ", rt_priority: " + std::to_string(rt) : "";
  std::ostringstream y;
  y << "version: 1\nname: bench\ndomain: " << domain << "\ndds: " << vendor << "\nclock: " << clock
    << "\nprocesses:\n  - {name: plant, role: plant" << fifo << ", args: [--case, '1', --seed, '1', --latency-json, '"
    << (run / "timing.json").string() << "'" << (max_steps ? ", --max-steps, '" + std::to_string(max_steps) + "'" : "")
    << "]}\n  - {name: estimator, role: estimator" << fifo << "}\n  - {name: navigator, role: navigator" << fifo
    << "}\n  - {name: monitor, role: monitor}\n  - {name: planner, role: planner, args: [--memory, '"
    << (run / "planner.db").string() << "', --controller, '" << controller << "']}\n";
  for (int k = 1; k <= 4; ++k) {
    y << "  - {name: control." << k << ", role: control" << fifo << ", args: [--wheel, '" << k << "']}\n";
  }
  if (mission) y << "mission:\n  goal: [35, 35]\n  timeout: 120s\n";
  return y.str();
}

double json_number(const std::string& text, const std::string& key) {
  std::smatch m;
  if (!std::regex_search(text, m, std::regex("\"" + key + "\":(-?[0-9.eE+]+)"))) return -1;
  return std::stod(m[1].str());
}

struct ProcUsage {
  double cpu_percent = -1;
  double peak_rss_mb = -1;
};

// CPU share since the process started and its peak resident set (VmHWM), from /proc.
ProcUsage usage_of(int pid) {
  ProcUsage u;
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto rp = s.rfind(')');
  if (rp == std::string::npos) return u;
  std::istringstream in(s.substr(rp + 2));
  std::vector<std::string> f;
  for (std::string t; in >> t;) f.push_back(t);
  // After ") ": field 3 (state) is f[0]; utime = field 14 -> f[11], stime f[12], starttime f[19].
  if (f.size() < 20) return u;
  const double hz = static_cast<double>(::sysconf(_SC_CLK_TCK));
  const double cpu = (std::stod(f[11]) + std::stod(f[12])) / hz;
  std::ifstream up("/proc/uptime");
  double uptime = 0;
  up >> uptime;
  const double age = uptime - std::stod(f[19]) / hz;
  if (age > 0) u.cpu_percent = 100.0 * cpu / age;
  std::ifstream status("/proc/" + std::to_string(pid) + "/status");
  for (std::string l; std::getline(status, l);) {
    if (l.rfind("VmHWM:", 0) == 0) u.peak_rss_mb = std::stod(l.substr(6)) / 1024.0;
  }
  return u;
}

// CPU seconds (user + system) the process used so far.
double cpu_seconds(int pid) {
  std::ifstream stat("/proc/" + std::to_string(pid) + "/stat");
  std::string s((std::istreambuf_iterator<char>(stat)), std::istreambuf_iterator<char>());
  const auto rp = s.rfind(')');
  if (rp == std::string::npos) return -1;
  std::istringstream in(s.substr(rp + 2));
  std::vector<std::string> f;
  for (std::string t; in >> t;) f.push_back(t);
  if (f.size() < 13) return -1;
  return (std::stod(f[11]) + std::stod(f[12])) / static_cast<double>(::sysconf(_SC_CLK_TCK));
}

// `marc record` of the whole domain beside a run: started before the system, stopped after it.
// Its exit table (TOPIC TYPE MESSAGES LOST GAPS MISSING) gives what it got and what it lost.
class Recorder {
 public:
  Recorder(const std::string& vendor, int domain, const fs::path& run)
      : out_(run / "record.out"),
        child_({bin("marc"), "record", "--dds", vendor, "--domain", std::to_string(domain), "--out",
                (run / "run.mcap").string()},
               out_.string(), (run / "record.err").string()) {
    std::this_thread::sleep_for(1s);  // its readers are up (and discovered) before the system starts
  }
  void mark() {  // the run proper begins
    cpu0_ = cpu_seconds(child_.pid());
    t0_ = std::chrono::steady_clock::now();
  }
  // Stops it; emits messages/s, lost and CPU share over the run.
  void report(const std::string& prefix) {
    const double cpu = cpu_seconds(child_.pid()) - cpu0_;
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
    child_.signal(SIGINT);
    (void)child_.wait(30s);
    const std::string text = marc::test::slurp(out_.string());
    double messages = 0, lost = 0;
    const std::regex row(R"(
(marc/\S+) +\S+ +(\d+) +(\d+) +(\d+) +(\d+))");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), row); it != std::sregex_iterator(); ++it) {
      messages += std::stod((*it)[2].str());
      lost += std::stod((*it)[3].str());
    }
    line(prefix + "_record_messages", messages, "messages");
    line(prefix + "_record_messages_per_s", wall > 0 ? messages / wall : -1, "msg/s");
    line(prefix + "_record_lost", lost, "samples");
    line(prefix + "_record_cpu", wall > 0 ? 100.0 * cpu / wall : -1, "%");
  }

 private:
  fs::path out_;
  marc::test::Child child_;
  double cpu0_ = 0;
  std::chrono::steady_clock::time_point t0_{};
};

std::map<std::string, int> pids_of(const std::string& launch_out) {
  std::map<std::string, int> p;
  const std::regex rx(R"((\S+) \(\w+, \w+, host \w+\) started, pid (\d+))");
  for (auto it = std::sregex_iterator(launch_out.begin(), launch_out.end(), rx); it != std::sregex_iterator(); ++it) {
    p[(*it)[1].str()] = std::stoi((*it)[2].str());
  }
  return p;
}

bool wait_file(const fs::path& p, std::chrono::seconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (fs::exists(p) && fs::file_size(p) > 0) return true;
    std::this_thread::sleep_for(100ms);
  }
  return false;
}

struct Chain {
  marc::bench::Stats latency{-1, -1, -1};
  std::uint64_t missed = 0, measured = 0;
  double steps_per_s = -1;  // lockstep: back to back
};

// The chain's stages: estimator, navigator, control 1-4 (relays in their listeners), a passive
// reader (the monitor) and an idle ninth process (the planner), all on QoS profile `profile`.
std::vector<std::unique_ptr<marc::test::Child>> chain_stages(const std::string& vendor, int domain,
                                                             const std::string& profile) {
  using marc::test::Child;
  const std::string d = std::to_string(domain);
  auto relay = [&](const std::string& in, const std::string& out, int mark) {
    return std::make_unique<Child>(
        std::vector<std::string>{bin("marc_bus_peer"), "relay", "--dds", vendor, "--domain", d, "--topic", in,
                                 "--echo-topic", out, "--first", std::to_string(mark), "--profile", profile,
                                 "--linger-ms", "600000"},
        "/dev/null", "/dev/null");
  };
  std::vector<std::unique_ptr<Child>> stages;
  stages.push_back(relay("chain/sensors", "chain/estimate", 0));                            // estimator
  stages.push_back(relay("chain/estimate", "chain/reference", 0));                          // navigator
  for (int k = 1; k <= 4; ++k) stages.push_back(relay("chain/reference", "chain/cmd", k));  // control k
  stages.push_back(relay("chain/sensors", "", 0));  // monitor: reads, answers nothing
  stages.push_back(relay("chain/idle", "", 0));     // planner: idle
  return stages;
}

// One chain run: its stage processes and this process's end of the chain (the participant and
// the sensor writer), all on QoS profile `profile`. The stages are stopped when it goes.
struct ChainRig {
  std::vector<std::unique_ptr<marc::test::Child>> stages;
  std::shared_ptr<marc::bus::QosFile> qos;
  std::unique_ptr<marc::bus::Participant> part;
  marc::bus::QosProfile q;
  marc::bus::Writer<marc::sensors::GpsSample> w;
  ChainRig(const std::string& vendor, int domain, const std::string& profile)
      : stages(chain_stages(vendor, domain, profile)),
        qos(std::make_shared<marc::bus::QosFile>(marc::bus::QosFile::load(marc::bus::QosFile::default_path()))),
        part(marc::bus::make_participant({marc::bus::parse_vendor(vendor), domain, "bench-chain"}, qos)),
        q(qos->profile(profile)),
        w(*part, "chain/sensors", q) {}
  ~ChainRig() {
    for (auto& c : stages) c->signal(SIGTERM);
    for (auto& c : stages) (void)c->wait(10s);
  }
  // Until the sensors reach both their readers and the 4 answers come back (at most 30 s).
  void wait_matched(const marc::bus::Reader<marc::sensors::GpsSample>& r) {
    const auto ready_by = std::chrono::steady_clock::now() + 30s;
    while ((w.matched_count() < 2 || r.matched_count() < 4) && std::chrono::steady_clock::now() < ready_by) {
      std::this_thread::sleep_for(50ms);
    }
  }
};

// The lockstep chain floor: the same nine processes and four hops, reliable (as every stream
// is in lockstep), and the next sample published from the listener that took the 4th answer
// of the last one (as the plant steps): steps/s with no work in any stage.
Chain chain_lockstep(const std::string& vendor, int domain, std::uint64_t steps) {
  ChainRig rig(vendor, domain, "stream_reliable");
  std::mutex m;
  std::condition_variable cv;
  const std::uint64_t warmup = 300, last = warmup + steps;
  std::uint64_t current = 0;
  unsigned mask = 0;
  std::chrono::steady_clock::time_point t_warm{}, t_end{};
  auto publish = [&](std::uint64_t n) {
    current = n;
    mask = 0;
    marc::sensors::GpsSample g;
    g.stamp().step(n);
    if (!rig.w.write(g)) throw std::runtime_error("chain: sample refused");
  };
  marc::bus::Reader<marc::sensors::GpsSample> r(*rig.part, "chain/cmd", rig.q, {},
                                                [&](const marc::sensors::GpsSample& s, const marc::bus::SampleInfo&) {
                                                  const int k = static_cast<int>(s.position()[2]);
                                                  std::lock_guard<std::mutex> lk(m);
                                                  if (s.stamp().step() != current || k < 1 || k > 4) return;
                                                  mask |= 1u << (k - 1);
                                                  if (mask != 0xfu) return;
                                                  if (current == warmup) t_warm = std::chrono::steady_clock::now();
                                                  if (current == last) {
                                                    t_end = std::chrono::steady_clock::now();
                                                    cv.notify_all();
                                                    return;
                                                  }
                                                  publish(current + 1);
                                                });
  rig.wait_matched(r);
  std::this_thread::sleep_for(500ms);  // every hop matched both ways
  Chain out;
  {
    std::unique_lock<std::mutex> lk(m);
    publish(1);
    if (cv.wait_for(lk, 120s, [&] { return t_end != std::chrono::steady_clock::time_point{}; })) {
      out.measured = steps;
      out.steps_per_s = static_cast<double>(steps) / std::chrono::duration<double>(t_end - t_warm).count();
    } else {
      std::fprintf(stderr, "bench system: %s lockstep chain stalled at step %llu\n", vendor.c_str(),
                   static_cast<unsigned long long>(current));
    }
  }
  return out;
}

Chain chain_floor(const std::string& vendor, int domain, std::uint64_t steps) {
  ChainRig rig(vendor, domain, "stream");
  std::mutex m;
  std::uint64_t current = 0;
  unsigned mask = 0;
  auto sent = std::chrono::steady_clock::now();
  std::vector<double> lat;
  lat.reserve(steps);
  bool measuring = false;
  marc::bus::Reader<marc::sensors::GpsSample> r(
      *rig.part, "chain/cmd", rig.q, {}, [&](const marc::sensors::GpsSample& s, const marc::bus::SampleInfo&) {
        const auto now = std::chrono::steady_clock::now();
        const int k = static_cast<int>(s.position()[2]);
        std::lock_guard<std::mutex> lk(m);
        if (s.stamp().step() != current || k < 1 || k > 4) return;
        mask |= 1u << (k - 1);
        if (mask == 0xfu && measuring) lat.push_back(std::chrono::duration<double, std::micro>(now - sent).count());
      });
  rig.wait_matched(r);
  Chain out;
  const std::uint64_t warmup = 300;  // 3 s: every hop matched both ways
  auto next = std::chrono::steady_clock::now();
  for (std::uint64_t n = 1; n <= warmup + steps + 1; ++n) {
    std::this_thread::sleep_until(next);
    next += 10ms;
    std::lock_guard<std::mutex> lk(m);
    if (measuring && mask != 0xfu) ++out.missed;  // step n-1's commands were not all back
    if (measuring) ++out.measured;
    measuring = n > warmup && n <= warmup + steps;
    current = n;
    mask = 0;
    marc::sensors::GpsSample g;
    g.stamp().step(n);
    sent = std::chrono::steady_clock::now();
    if (!rig.w.write(g)) throw std::runtime_error("chain: sample refused");
  }
  std::lock_guard<std::mutex> lk(m);
  if (!lat.empty()) out.latency = marc::bench::stats_of(lat);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const std::uint64_t steps = argc > 1 ? std::stoull(argv[1]) : 10000;
  // `scripts/bench system N chain`: only the chain floors; `... N lockstep`: only the lockstep
  // chain floor and the lockstep missions (a quick look at steps/s, no realtime run).
  const std::string mode = argc > 2 ? argv[2] : "";
  if (!mode.empty() && mode != "chain" && mode != "lockstep") {
    std::fprintf(stderr, "bench system: '%s' is not a part; use: marc_bench_system [STEPS] [chain | lockstep]\n",
                 mode.c_str());
    return 2;
  }
  const bool chain_only = mode == "chain", lockstep_only = mode == "lockstep";
  const fs::path dir = fs::temp_directory_path() / ("marc_bench_system_" + std::to_string(::getpid()));
  fs::create_directories(dir);

  marc::bench::DdsperfFloor dp{};
  const bool have_floor = !lockstep_only && marc::bench::ddsperf_floor(175, 5, dp);
  const marc::bench::Stats floor = dp.rtt;
  if (have_floor) {
    line("ddsperf_rtt_p50", floor.p50, "us");
    line("ddsperf_rtt_p99", floor.p99, "us");
    // ddsperf prints half round trips (doubled in ddsperf_floor); its rate is the check.
    line("ddsperf_rtt_from_rate", dp.rate_rtt_us, "us", 2 * dp.printed_mean_us);
  }

  // ddsperf at the system's rate (100 Hz, not back to back): one round trip when the CPUs idle
  // between samples, as they do between the control periods.
  marc::bench::DdsperfFloor dp100{};
  if (!lockstep_only && marc::bench::ddsperf_floor(185, 10, dp100, 100)) {
    line("ddsperf_100hz_rtt_p50", dp100.rtt.p50, "us", have_floor ? floor.p50 : -1);
    line("ddsperf_100hz_rtt_p99", dp100.rtt.p99, "us", have_floor ? floor.p99 : -1);
  }

  // The chain floor per vendor, before the systems (same machine, same minutes).
  std::map<std::string, Chain> chains;
  {
    int chain_domain = 186;
    for (const std::string vendor : {"cyclonedds", "fastdds"}) {
      if (!lockstep_only) {
        const Chain c = chain_floor(vendor, chain_domain, steps);
        chains[vendor] = c;
        line(vendor + "_chain_p50", c.latency.p50, "us", have_floor && vendor == "cyclonedds" ? floor.p50 : -1);
        line(vendor + "_chain_p99", c.latency.p99, "us", have_floor && vendor == "cyclonedds" ? floor.p99 : -1);
        line(vendor + "_chain_max", c.latency.max, "us");
        line(vendor + "_chain_missed_periods", static_cast<double>(c.missed), "periods");
        line(vendor + "_chain_steps", static_cast<double>(c.measured), "steps");
      }
      ++chain_domain;
      const Chain l = chain_lockstep(vendor, chain_domain + 1, steps);  // 188, 189
      chains[vendor].steps_per_s = l.steps_per_s;
      line(vendor + "_chain_lockstep_steps_per_s", l.steps_per_s, "steps/s");
    }
  }

  if (chain_only) return 0;
  const std::string controller = marc::test::train_controller(dir).string();

  // Realtime, per vendor, with both deliveries of the control path (service::Drive): the
  // waker (a listener wakes each service's thread) first, as the baseline measured in the same
  // run, then the listener delivery (the default: each stage runs on its DDS listener thread).
  // Then the listener delivery with the control path under SCHED_FIFO ("fifo": rt_priority 50),
  // against the plain listener run as its baseline.
  int domain = 176;
  const std::vector<std::string> realtime_vendors =
      lockstep_only ? std::vector<std::string>{} : std::vector<std::string>{"cyclonedds", "fastdds"};
  for (const std::string& vendor : realtime_vendors) {
    double waker_p50 = -1, waker_p99 = -1, listener_p50 = -1, listener_p99 = -1, listener_missed = -1;
    for (const std::string variant : {"waker", "listener", "fifo"}) {
      const std::string delivery = variant == "waker" ? "waker" : "listener";
      const fs::path run = dir / ("realtime-" + vendor + "-" + variant);
      fs::create_directories(run);
      const fs::path yaml = run / "system.yaml";
      std::ofstream(yaml) << system_yaml(vendor, "realtime", domain, run, controller, steps + 1, false,
                                         variant == "fifo" ? 50 : 0);
      ::setenv("MARC_DELIVERY", delivery.c_str(), 1);  // every service of this run (inherited)
      Recorder rec(vendor, domain, run);
      rec.mark();
      marc::test::Child sup(
          {bin("marc"), "launch", yaml.string(), "--no-mission", "--log-dir", (run / "logs").string()},
          (run / "launch.out").string(), (run / "launch.err").string());
      ::unsetenv("MARC_DELIVERY");
      // Drive somewhere far (the control path is the same at rest, but a moving rover is the job).
      std::this_thread::sleep_for(2s);
      marc::test::Child goal({bin("marc"), "goal", "150", "150", "--domain", std::to_string(domain)},
                             (run / "goal.out").string(), (run / "goal.err").string());
      (void)goal.wait(20s);
      // Usage shortly before the plant ends (it stops itself after `steps` steps).
      const auto t_sample = std::chrono::steady_clock::now() + std::chrono::milliseconds(steps * 10) - 5s;
      while (std::chrono::steady_clock::now() < t_sample) std::this_thread::sleep_for(200ms);
      const auto pids = pids_of(marc::test::slurp((run / "launch.out").string()));
      std::map<std::string, ProcUsage> usage;
      for (const auto& [name, pid] : pids) usage[name] = usage_of(pid);
      const bool done = wait_file(run / "timing.json", std::chrono::seconds(steps / 100 + 60));
      const std::string tag = variant == "listener" ? vendor : vendor + "_" + variant;
      rec.report(tag + "_realtime");
      sup.signal(SIGTERM);
      (void)sup.wait(30s);
      if (!done) {
        std::fprintf(stderr, "bench system: %s realtime run (%s delivery) did not finish (logs in %s)\n",
                     vendor.c_str(), delivery.c_str(), run.c_str());
        return 1;
      }
      const std::string timing = marc::test::slurp((run / "timing.json").string());
      const double p50 = json_number(timing, "latency_p50_us");
      const double p99 = json_number(timing, "latency_p99_us");
      line(tag + "_control_path_p50", p50, "us");
      line(tag + "_control_path_p99", p99, "us", have_floor && vendor == "cyclonedds" ? floor.p99 : -1);
      line(tag + "_control_path_max", json_number(timing, "latency_max_us"), "us");
      line(tag + "_control_path_steps", json_number(timing, "latency_count"), "steps");
      line(tag + "_missed_periods", json_number(timing, "missed_periods"), "periods");
      if (chains[vendor].latency.p99 > 0) {
        line(tag + "_control_path_p99_vs_chain", p99, "us", chains[vendor].latency.p99);
      }
      if (variant == "waker") {
        waker_p50 = p50, waker_p99 = p99;
      } else if (variant == "listener") {
        line(vendor + "_control_path_p50_vs_waker", p50, "us", waker_p50);
        line(vendor + "_control_path_p99_vs_waker", p99, "us", waker_p99);
        listener_p50 = p50, listener_p99 = p99, listener_missed = json_number(timing, "missed_periods");
      } else {
        line(vendor + "_fifo_control_path_p50_vs_listener", p50, "us", listener_p50);
        line(vendor + "_fifo_control_path_p99_vs_listener", p99, "us", listener_p99);
        line(vendor + "_fifo_missed_periods_vs_listener", json_number(timing, "missed_periods"), "periods",
             listener_missed);
      }
      for (const auto& [name, u] : usage) {
        line(tag + "_cpu_" + name, u.cpu_percent, "%");
        line(tag + "_peak_rss_" + name, u.peak_rss_mb, "MiB");
      }
      ++domain;
    }
  }

  domain = 182;  // after the realtime runs' 176..181
  // Lockstep, per vendor: the case-1 mission alone (the headline, against the lockstep chain
  // floor), then again with `marc record` of the whole domain beside it.
  for (const std::string vendor : {"cyclonedds", "fastdds"}) {
    for (const bool recorded : {false, true}) {
      const fs::path run = dir / ("lockstep-" + vendor + (recorded ? "-recorded" : ""));
      fs::create_directories(run);
      const fs::path yaml = run / "system.yaml";
      std::ofstream(yaml) << system_yaml(vendor, "lockstep", domain, run, controller, 0, true);
      std::optional<Recorder> rec;
      if (recorded) {
        rec.emplace(vendor, domain, run);
        rec->mark();
      }
      marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--log-dir", (run / "logs").string()},
                            (run / "launch.out").string(), (run / "launch.err").string());
      const int rc = sup.wait(180s);
      if (rec) {
        std::this_thread::sleep_for(500ms);  // the last samples reach the recorder
        rec->report(vendor + "_lockstep");
      }
      const std::string timing = marc::test::slurp((run / "timing.json").string());
      if (rc != 0 || timing.empty()) {
        std::fprintf(stderr, "bench system: %s lockstep mission failed (rc %d, logs in %s)\n", vendor.c_str(), rc,
                     run.c_str());
        return 1;
      }
      const double sps = json_number(timing, "steps_per_s");
      if (recorded) {
        line(vendor + "_lockstep_recorded_steps_per_s", sps, "steps/s");
      } else {
        line(vendor + "_lockstep_steps_per_s", sps, "steps/s", chains[vendor].steps_per_s);
      }
      ++domain;
    }
  }
  return 0;
}
