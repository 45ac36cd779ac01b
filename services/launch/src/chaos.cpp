#include "marc/launch/chaos.hpp"

#include <signal.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <memory>
#include <mutex>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "marc/brains/memory_store.hpp"
#include "marc/brains/monitor.hpp"
#include "marc/bus/roles.hpp"
#include "marc/bus/security.hpp"
#include "marc/bus/topics.hpp"

#include <yaml-cpp/yaml.h>
#include <nlohmann/json.hpp>

namespace marc::launch {
namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// Which output shows that a process of this role works (the key its samples are filed under).
std::string output_key(const std::string& name, const std::string& role) {
  if (role == "control" || role == "fbl") return "wheel:" + name;
  if (role == "estimator") return "estimate";
  if (role == "navigator") return "reference";
  if (role == "monitor") return "fault_vector";
  return "status:" + name;
}
std::string output_key(const ProcessSpec& p) { return output_key(p.name, p.role); }

// A participant of its own on the system's domain: every writer of each output, with the time
// its first sample arrived, and the latest status of every agent.
class Observer {
 public:
  struct Status {
    Clock::time_point at{};
    agents::AgentMode mode = agents::AgentMode::MODE_STARTING;
    std::uint32_t active = 0;
  };

  // Secure (spec.keystore): with the supervisor's identity, "launch". Cyclone DDS 0.10 applies the
  // access control of a domain's first secure participant in a process to the later ones (a
  // second identity's mission participant was refused the goal writer its own grants allow), so
  // the supervisor's process has one identity for its participants.
  static std::unique_ptr<bus::Participant> make_observer(const SystemSpec& spec, const std::string& vendor, int domain,
                                                         std::shared_ptr<const bus::QosFile> qos) {
    bus::ParticipantConfig pc{bus::parse_vendor(vendor), domain, "chaos"};
    pc.role = std::string(bus::kLaunchRole);
    if (!spec.keystore.empty()) pc.security = bus::security_files(spec.keystore, "launch", pc.vendor);
    return bus::make_participant(pc, std::move(qos));
  }

  Observer(const SystemSpec& spec, int domain, const std::string& vendor)
      : qos_(std::make_shared<bus::QosFile>(
            bus::QosFile::load(spec.qos.empty() ? bus::QosFile::default_path() : spec.qos))),
        clock_(service::parse_clock(spec.clock)),
        part_(make_observer(spec, vendor, domain, qos_)),
        status_r_(*part_, std::string(topics::kAgentStatus.name), {&waker_, {}}),
        wheel_r_(*part_, std::string(topics::kWheelCommand.name),
                 service::reader_qos(*qos_, topics::kWheelCommand.name, clock_), {&waker_, {}}),
        est_r_(*part_, std::string(topics::kEstimate.name), service::reader_qos(*qos_, topics::kEstimate.name, clock_),
               {&waker_, {}}),
        ref_r_(*part_, std::string(topics::kReference.name),
               service::reader_qos(*qos_, topics::kReference.name, clock_), {&waker_, {}}),
        fv_r_(*part_, std::string(topics::kFaultVector.name), {&waker_, {}}),
        memory_r_(*part_, std::string(topics::kControllerMemory.name), {&waker_, {}}),
        truth_r_(*part_, std::string(topics::kGroundTruth.name),
                 service::reader_qos(*qos_, topics::kGroundTruth.name, clock_), {&waker_, {}}),
        inject_r_(*part_, std::string(topics::kFaultInjection.name), {&waker_, {}}),
        thread_([this] { loop(); }) {}

  ~Observer() {
    stop_ = true;
    waker_.notify();
    thread_.join();
  }

  std::optional<bus::Guid> latest_writer(const std::string& key) {
    std::lock_guard<std::mutex> lk(mu_);
    const auto it = latest_.find(key);
    if (it == latest_.end()) return std::nullopt;
    return it->second;
  }

  // First sample under `key` from a writer other than `old`, at or after `after`.
  std::optional<Clock::time_point> first_new(const std::string& key, const std::optional<bus::Guid>& old,
                                             Clock::time_point after) {
    std::lock_guard<std::mutex> lk(mu_);
    std::optional<Clock::time_point> best;
    for (const auto& [g, t] : first_[key]) {
      if (old && g == *old) continue;
      if (t < after) continue;
      if (!best || t < *best) best = t;
    }
    return best;
  }

  // The first sample under `key` (any writer) at or after `after`.
  std::optional<Clock::time_point> first_after(const std::string& key, Clock::time_point after) {
    std::lock_guard<std::mutex> lk(mu_);
    const auto it = arrivals_.find(key);
    if (it == arrivals_.end()) return std::nullopt;
    const auto t = std::lower_bound(it->second.begin(), it->second.end(), after);
    if (t == it->second.end()) return std::nullopt;
    return *t;
  }

  // The first window published after `after`: its lateness behind the estimate of its last
  // step, and how many windows between the last one published before `after` and it never came.
  struct NewWindow {
    double late_ms = -1;
    int lost = -1;
  };
  NewWindow window_after(Clock::time_point after) {
    std::lock_guard<std::mutex> lk(mu_);
    NewWindow out;
    std::optional<std::uint32_t> before;
    for (const auto& [w, t] : window_at_) {
      if (t < after) {
        before = w;
        continue;
      }
      if (const auto e = window_end_.find(w); e != window_end_.end()) {
        out.late_ms = std::max(0.0, std::chrono::duration<double, std::milli>(t - e->second).count());
      }
      if (before) out.lost = static_cast<int>(w - *before - 1);
      break;
    }
    return out;
  }

  std::map<std::string, Status> statuses() {
    std::lock_guard<std::mutex> lk(mu_);
    return status_;
  }
  // Fault kinds injected so far, bit (1 << kind) as GroundTruth.active_faults and the
  // mission::FaultKind of an injection: the plant's presets and `marc inject`.
  std::uint32_t injected_kinds() {
    std::lock_guard<std::mutex> lk(mu_);
    return injected_;
  }
  std::set<std::uint32_t> published_controllers() {
    std::lock_guard<std::mutex> lk(mu_);
    return controllers_;
  }

 private:
  void seen(const std::string& key, const bus::Guid& g) {
    const auto now = Clock::now();
    std::lock_guard<std::mutex> lk(mu_);
    auto& firsts = first_[key];
    if (firsts.find(g) == firsts.end()) firsts[g] = now;
    latest_[key] = g;
    if (arrivals_total_ < kMaxArrivals) {
      arrivals_[key].push_back(now);
      ++arrivals_total_;
    }
  }

  void loop() {
    while (!stop_) {
      bus::SampleInfo si;
      agents::AgentStatus s;
      while (status_r_.take(s, &si)) {
        if (!si.valid_data) continue;
        const std::string id(s.agent_id());
        seen("status:" + id, si.writer);
        std::lock_guard<std::mutex> lk(mu_);
        status_[id] = Status{Clock::now(), s.mode(), s.active_controller_id()};
      }
      control::WheelCommand w;
      while (wheel_r_.take(w, &si)) {
        if (si.valid_data) seen("wheel:" + std::string(w.agent_id()), si.writer);
      }
      estimation::StateEstimate e;
      while (est_r_.take(e, &si)) {
        if (!si.valid_data) continue;
        seen("estimate", si.writer);
        // The windows whose last step this estimate reaches (the observer reads best effort: a
        // window's last step lost on the way is dated by the next estimate that came).
        const auto ended =
            static_cast<std::uint32_t>(std::min<std::uint64_t>(e.stamp().step() / brains::kMonitorWindow, UINT32_MAX));
        std::lock_guard<std::mutex> lk(mu_);
        if (ended > windows_ended_ + 1000)
          windows_ended_ = ended - 1;  // a jump (a late start, a forged step): not filled
        while (windows_ended_ < ended) window_end_.emplace(++windows_ended_, Clock::now());
      }
      estimation::Reference r;
      while (ref_r_.take(r, &si)) {
        if (si.valid_data) seen("reference", si.writer);
      }
      monitor::FaultVector f;
      while (fv_r_.take(f, &si)) {
        if (!si.valid_data) continue;
        seen("fault_vector", si.writer);
        if (!max_window_ || f.window() > *max_window_) {  // not a re-published one
          max_window_ = f.window();
          seen("fault_window", si.writer);
          std::lock_guard<std::mutex> lk(mu_);
          window_at_.emplace(f.window(), Clock::now());
        }
      }
      control::Controller c;
      while (memory_r_.take(c, &si)) {
        if (!si.valid_data) continue;
        std::lock_guard<std::mutex> lk(mu_);
        controllers_.insert(c.id());
      }
      sensors::GroundTruth t;
      while (truth_r_.take(t, &si)) {
        if (!si.valid_data) continue;
        std::lock_guard<std::mutex> lk(mu_);
        injected_ |= t.active_faults();
      }
      mission::FaultInjection fi;
      while (inject_r_.take(fi, &si)) {
        if (!si.valid_data || static_cast<unsigned>(fi.kind()) >= 32) continue;
        std::lock_guard<std::mutex> lk(mu_);
        injected_ |= 1u << static_cast<unsigned>(fi.kind());
      }
      waker_.wait_for(std::chrono::milliseconds(100));
    }
  }

  std::shared_ptr<bus::QosFile> qos_;
  service::ClockMode clock_;
  bus::Waker waker_;
  std::unique_ptr<bus::Participant> part_;
  bus::Reader<agents::AgentStatus> status_r_;
  bus::Reader<control::WheelCommand> wheel_r_;
  bus::Reader<estimation::StateEstimate> est_r_;
  bus::Reader<estimation::Reference> ref_r_;
  bus::Reader<monitor::FaultVector> fv_r_;
  bus::Reader<control::Controller> memory_r_;
  bus::Reader<sensors::GroundTruth> truth_r_;
  bus::Reader<mission::FaultInjection> inject_r_;
  std::mutex mu_;
  std::uint32_t injected_ = 0;
  std::optional<std::uint32_t> max_window_;                // of the fault vectors (only the loop thread)
  std::map<std::uint32_t, Clock::time_point> window_end_;  // window -> its last step's estimate seen
  std::uint32_t windows_ended_ = 0;                        // the newest window in window_end_
  std::map<std::uint32_t, Clock::time_point> window_at_;   // window -> its fault vector seen
  std::map<std::string, std::map<bus::Guid, Clock::time_point>> first_;
  std::map<std::string, bus::Guid> latest_;
  static constexpr std::size_t kMaxArrivals = 2000000;  // ~16 MB: an hour of every output at 100 Hz
  std::map<std::string, std::vector<Clock::time_point>> arrivals_;
  std::size_t arrivals_total_ = 0;
  std::map<std::string, Status> status_;
  std::set<std::uint32_t> controllers_;
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts when everything else is there
};

std::set<std::string> shm_files() {
  std::set<std::string> out;
  std::error_code ec;
  for (const auto& e : std::filesystem::directory_iterator("/dev/shm", ec)) {
    const std::string n = e.path().filename().string();
    if (n.find("fastrtps") != std::string::npos || n.find("fast_datasharing") != std::string::npos ||
        n.find("cyclone") != std::string::npos || n.find("iox") != std::string::npos) {
      out.insert(n);
    }
  }
  return out;
}

double percentile(std::vector<double> v, double p) {
  if (v.empty()) return -1;
  std::sort(v.begin(), v.end());
  const auto i = static_cast<std::size_t>(std::ceil(p * static_cast<double>(v.size())) - 1);
  return v[std::min(i, v.size() - 1)];
}

struct PendingKill {
  KillRecord rec;
  std::string key;
  std::optional<bus::Guid> old_writer;
  std::optional<bus::Guid> old_window_writer;  // the monitor: of "fault_window"
  Clock::time_point at{};
};

std::string join_sep(const std::string& acc, const std::string& sep) { return acc.empty() ? "" : sep; }

std::string seconds(double s) {
  char b[32];
  std::snprintf(b, sizeof b, "%.2f s", s);
  return b;
}

// The hosts of a system under --net: its hosts, or one per process when it has one host.
std::vector<std::string> lab_hosts(const SystemSpec& spec, bool* per_process) {
  std::set<std::string> used;
  for (const auto& p : spec.processes) used.insert(p.host);
  *per_process = used.size() == 1;
  std::vector<std::string> hosts;
  for (const auto& p : spec.processes) {
    const std::string& h = *per_process ? p.name : p.host;
    if (std::find(hosts.begin(), hosts.end(), h) == hosts.end()) hosts.push_back(h);
  }
  return hosts;
}

// Escaped whatever the bytes (a name or an error message that is not UTF-8 is replaced, not thrown).
std::string dump(const nlohmann::ordered_json& j) {
  return j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
}

nlohmann::ordered_json plan_json(const ChaosPlan& p) {
  nlohmann::ordered_json kills = nlohmann::ordered_json::array();
  for (const auto& k : p.kills) kills.push_back({{"at_s", k.at_s()}, {"process", k.process}, {"role", k.role}});
  nlohmann::ordered_json faults = nlohmann::ordered_json::array();
  for (const auto& f : p.faults) faults.push_back(f.text);
  nlohmann::ordered_json net = nlohmann::ordered_json::array();
  for (const auto& e : p.net) {
    net.push_back(
        {{"at_s", e.at_s()}, {"fault", e.fault < p.faults.size() ? p.faults[e.fault].text : ""}, {"on", e.on}});
  }
  return {{"seed", p.seed},
          {"system", p.system},
          {"warmup_s", std::chrono::duration<double>(p.warmup).count()},
          {"duration_s", std::chrono::duration<double>(p.duration).count()},
          {"allow_shutdown", p.allow_shutdown},
          {"eligible", p.eligible},
          {"kills", kills},
          {"faults", faults},
          {"net", net}};
}

}  // namespace

// ---- plan ----------------------------------------------------------------------------------

ChaosPlan make_plan(const SystemSpec& spec, const ChaosOptions& opt) {
  if (opt.kills < 0) throw bus::ConfigError("chaos: --kills must be >= 0");
  if (opt.duration <= opt.warmup)
    throw bus::ConfigError("chaos: --duration must be longer than the warm-up (" + std::to_string(opt.warmup.count()) +
                           " ms)");
  if (!opt.net.empty()) {
    bool per_process = false;
    const auto hosts = lab_hosts(spec, &per_process);
    for (const auto& f : opt.net) {
      if (f.kind == NetFault::Kind::kPartition && std::find(hosts.begin(), hosts.end(), f.host) == hosts.end()) {
        std::string valid;
        for (const auto& h : hosts) valid += join_sep(valid, ", ") + h;
        throw bus::ConfigError("chaos: --net '" + f.text + "': no host '" + f.host + "' in " + spec.origin + " (" +
                               (per_process ? "one host: each process is one; " : "") + "valid: " + valid + ")");
      }
      if (f.kind == NetFault::Kind::kPartition && f.duration >= opt.duration - opt.warmup) {
        throw bus::ConfigError("chaos: --net '" + f.text +
                               "': the partition must be shorter than --duration minus --warmup");
      }
    }
  }
  // With --net every host's processes run here (the hosts are namespaces of this machine).
  const bool all_hosts = opt.supervisor.all_hosts || !opt.net.empty();
  std::vector<const ProcessSpec*> eligible;
  for (const auto& p : spec.processes) {
    const bool here = all_hosts || p.host == opt.supervisor.host;
    const bool chosen = opt.only.empty() || std::find(opt.only.begin(), opt.only.end(), p.name) != opt.only.end();
    if (here && chosen && p.role != "plant" && p.respawn == Respawn::kOnFailure) eligible.push_back(&p);
  }
  for (const auto& n : opt.only) {
    if (std::none_of(eligible.begin(), eligible.end(), [&](const ProcessSpec* p) { return p->name == n; })) {
      throw bus::ConfigError("chaos: --only " + n + ": no such process with respawn: on-failure on host " +
                             opt.supervisor.host + " in " + spec.origin);
    }
  }
  if (eligible.empty() && opt.kills > 0) {
    throw bus::ConfigError("chaos: " + spec.origin +
                           " has no process with respawn: on-failure to kill (the plant is never killed)");
  }

  ChaosPlan plan;
  plan.seed = opt.seed;
  plan.system = spec.origin;
  plan.warmup = opt.warmup;
  plan.duration = opt.duration;
  plan.allow_shutdown = opt.allow_shutdown;
  plan.faults = opt.net;
  for (const ProcessSpec* p : eligible) plan.eligible.push_back(p->name);

  // Kill i at warmup + (duration - warmup) * (i + u) / kills, u in [0.25, 0.75]; the targets
  // cycle through seeded shuffles of the eligible processes. (The draws, their order and the
  // rounding are those of marc chaos before the plan was its own step: a seed's schedule is the
  // same.)
  std::mt19937_64 rng(opt.seed);
  std::uniform_real_distribution<double> u(0.25, 0.75);
  std::vector<const ProcessSpec*> order;
  for (int i = 0; i < opt.kills; ++i) {
    if (order.empty()) {
      order = eligible;
      std::shuffle(order.begin(), order.end(), rng);
    }
    const double span = std::chrono::duration<double>(opt.duration - opt.warmup).count();
    const double at = std::chrono::duration<double>(opt.warmup).count() + span * (i + u(rng)) / opt.kills;
    plan.kills.push_back({std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(at)),
                          order.back()->name, order.back()->role});
    order.pop_back();
  }
  // Network events (drawn after the kills: a seed's kills are the same with or without --net).
  for (std::size_t i = 0; i < opt.net.size(); ++i) {
    const auto& f = opt.net[i];
    auto from = std::chrono::duration_cast<std::chrono::nanoseconds>(opt.warmup);
    auto to = std::chrono::duration_cast<std::chrono::nanoseconds>(opt.duration);
    if (f.kind == NetFault::Kind::kPartition) {
      const double span = std::chrono::duration<double>(opt.duration - opt.warmup - f.duration).count();
      from += std::chrono::duration_cast<std::chrono::nanoseconds>(std::chrono::duration<double>(span * u(rng)));
      to = from + f.duration;
    }
    plan.net.push_back({from, i, true});
    plan.net.push_back({to, i, false});
  }
  std::stable_sort(plan.net.begin(), plan.net.end(),
                   [](const PlannedNetEvent& a, const PlannedNetEvent& b) { return a.at < b.at; });
  return plan;
}

std::string ChaosPlan::text() const {
  std::ostringstream o;
  char line[256];
  o << "chaos plan: seed " << seed << ", " << kills.size() << " kill(s) in [" << seconds(warmup.count() / 1000.0)
    << ", " << seconds(duration.count() / 1000.0) << "] of " << system << "\n";
  std::string names;
  for (const auto& n : eligible) names += join_sep(names, ", ") + n;
  o << "eligible: " << (names.empty() ? "(none)" : names) << "\n";
  if (allow_shutdown) o << "a safe shutdown is a correct end (--allow-shutdown)\n";
  if (!kills.empty()) {
    std::snprintf(line, sizeof line, "%-4s %-9s %-12s %s\n", "#", "at", "process", "role");
    o << line;
  }
  for (std::size_t i = 0; i < kills.size(); ++i) {
    std::snprintf(line, sizeof line, "%-4zu %7.2f s %-12s %s\n", i + 1, kills[i].at_s(), kills[i].process.c_str(),
                  kills[i].role.c_str());
    o << line;
  }
  for (const auto& e : net) {
    const std::string f = e.fault < faults.size() ? faults[e.fault].text : "?";
    std::snprintf(line, sizeof line, "net  %-28s %-3s at %7.2f s\n", f.c_str(), e.on ? "on" : "off", e.at_s());
    o << line;
  }
  return o.str();
}

std::string ChaosPlan::to_json() const { return dump(plan_json(*this)); }

// ---- run ---------------------------------------------------------------------------------------

ChaosRun run_plan(SystemSpec spec, const ChaosOptions& opt, const ChaosPlan& plan) {
  for (const auto& k : plan.kills) {
    if (std::none_of(spec.processes.begin(), spec.processes.end(),
                     [&](const ProcessSpec& p) { return p.name == k.process; })) {
      throw bus::ConfigError("chaos: the plan kills " + k.process + ", which is no process of " + spec.origin);
    }
  }
  // Network faults: every host a namespace of its own (a one-host system: every process).
  std::unique_ptr<NetLab> lab;
  SupervisorOptions so = opt.supervisor;
  if (!plan.faults.empty()) {
    bool per_process = false;
    const auto hosts = lab_hosts(spec, &per_process);
    if (per_process) {
      for (auto& p : spec.processes) {
        p.host = p.name;
        spec.hosts[p.name] = HostSpec{p.name, "", ""};
      }
    }
    if (so.log_dir.empty()) {
      so.log_dir = (std::filesystem::temp_directory_path() / ("marc-chaos-" + std::to_string(::getpid()))).string();
    }
    // The processes discover each other by multicast through the hub, on its port m0 (the
    // shipped QoS file pins lo and unicast peers on 127.0.0.1, which reach nobody here).
    const auto lab_qos = [&](const std::string& q) {
      const std::string src = q.empty() ? bus::QosFile::default_path() : q;
      YAML::Node root = YAML::LoadFile(src);
      root["participant"]["interface"] = NetLab::kIface;
      root["participant"]["multicast"] = true;
      root["participant"]["peers"] = YAML::Node(YAML::NodeType::Sequence);
      std::filesystem::create_directories(so.log_dir);
      const auto out =
          std::filesystem::path(so.log_dir) / ("chaos-net." + std::filesystem::path(src).filename().string());
      std::ofstream f(out);
      f << "# " << src << " for marc chaos --net: multicast discovery on the hub's port " << NetLab::kIface << "\n"
        << YAML::Dump(root) << "\n";
      if (!f) throw std::runtime_error("chaos: cannot write " + out.string());
      return out.string();
    };
    spec.qos = lab_qos(spec.qos);
    for (auto& p : spec.processes) {
      if (!p.qos.empty()) p.qos = lab_qos(p.qos);
    }
    (void)bus::QosFile::load(spec.qos);  // what it wrote loads (else a clear error now, not in every process)
    lab = std::make_unique<NetLab>(hosts, plan.seed);
    for (const auto& h : hosts) spec.hosts[h] = HostSpec{h, lab->netns(h), NetLab::kIface};
    spec.hosts["local"].iface = NetLab::kIface;  // the supervisor's mission participant, beside the observer
    so.all_hosts = true;
    lab->enter();  // before any participant or thread of ours exists: they all live beside the hub's observer port
  }
  const bool all_hosts = so.all_hosts;

  // When each kill is due (later while its target is in backoff).
  std::vector<Clock::duration> kill_at;
  for (const auto& k : plan.kills) kill_at.push_back(std::chrono::duration_cast<Clock::duration>(k.at));
  std::size_t next_net = 0;
  std::map<std::size_t, Clock::time_point> healed;  // partition -> when it ended

  // Before the observer's DDS threads exist: they inherit the blocked mask, so SIGCHLD reaches
  // the supervisor's signal thread (a DDS thread would swallow it: restarts only at the next
  // wake-up, seen as 2-5 s "recoveries").
  service::StopSignal::install();
  ChaosRun run;
  run.shm_before = shm_files();
  for (const auto& f : plan.faults) run.net.push_back({f.text, -1, -1, {}});
  const std::string vendor = opt.supervisor.dds ? *opt.supervisor.dds : spec.dds;
  const int domain = opt.supervisor.domain ? *opt.supervisor.domain : spec.domain;
  Observer obs(spec, domain, vendor);

  std::vector<PendingKill> done;
  std::size_t next = 0;
  const auto t0 = Clock::now();
  std::map<std::string, Observer::Status> at_end;
  so.on_tick = [&](Supervisor& sup) {
    const auto now = Clock::now();
    while (next_net < plan.net.size() && now >= t0 + plan.net[next_net].at) {
      const auto& e = plan.net[next_net++];
      const auto& f = plan.faults[e.fault];
      if (f.kind == NetFault::Kind::kLoss) lab->set_loss(e.on ? f.loss : 0.0);
      if (f.kind == NetFault::Kind::kDelay) lab->set_delay(e.on ? f.delay : std::chrono::milliseconds(0));
      if (f.kind == NetFault::Kind::kPartition) lab->set_cut(f.host, e.on);
      const double at = std::chrono::duration<double>(now - t0).count();
      (e.on ? run.net[e.fault].from_s : run.net[e.fault].to_s) = at;
      if (!e.on && f.kind == NetFault::Kind::kPartition) healed[e.fault] = now;
      std::printf("chaos: net %s %s at %.2f s\n", f.text.c_str(), e.on ? "on" : "off", at);
      std::fflush(stdout);
    }
    while (next < plan.kills.size() && now >= t0 + kill_at[next]) {
      const PlannedKill& target = plan.kills[next];
      const auto it = std::find_if(sup.children().begin(), sup.children().end(),
                                   [&](const Child& c) { return c.spec.name == target.process; });
      if (it == sup.children().end() || it->state != ChildState::kRunning || it->pid <= 0) {
        kill_at[next] += std::chrono::milliseconds(200);  // in backoff: a little later
        break;
      }
      PendingKill k;
      k.rec.process = target.process;
      k.rec.role = target.role;
      k.rec.pid = it->pid;
      k.rec.at_s = std::chrono::duration<double>(now - t0).count();
      k.key = output_key(target.process, target.role);
      k.old_writer = obs.latest_writer(k.key);
      if (target.role == "monitor") k.old_window_writer = obs.latest_writer("fault_window");
      k.at = now;
      if (::kill(it->pid, SIGKILL) == 0) {
        std::printf("chaos: kill -9 %s (pid %d) at %.2f s\n", target.process.c_str(), it->pid, k.rec.at_s);
        std::fflush(stdout);
        done.push_back(k);
      }
      ++next;
    }
    auto wake = next < plan.kills.size() ? t0 + kill_at[next] : now + std::chrono::seconds(5);
    if (next_net < plan.net.size()) wake = std::min(wake, t0 + plan.net[next_net].at);
    return wake;
  };
  std::string memory_path;
  so.on_mission_end = [&](Supervisor& sup) {
    at_end = obs.statuses();
    for (const auto& c : sup.children()) {
      run.restarts[c.spec.name] = c.restarts;
      if (c.spec.role != "planner") continue;
      const auto argv = sup.command_of(c);
      for (std::size_t i = 0; i + 1 < argv.size(); ++i) {
        if (argv[i] == "--memory") memory_path = argv[i + 1];
      }
    }
  };
  Supervisor sup(spec, so);
  (void)sup.run();
  run.outcome = sup.outcome();
  const auto end_time = Clock::now();
  for (const auto& [i, at] : healed) {
    for (const auto& p : spec.processes) {
      if (p.host != plan.faults[i].host) continue;
      const auto t = obs.first_after(output_key(p), at);
      run.net[i].back.push_back({p.name, t ? ms_between(at, *t) : -1.0});
    }
  }
  if (lab) {
    lab->set_loss(0.0);
    lab->set_delay(std::chrono::milliseconds(0));
    run.hub = lab->counters();
  }

  // Recovery: the first output of a new writer after each kill.
  for (auto& k : done) {
    const auto t = obs.first_new(k.key, k.old_writer, k.at);
    if (k.rec.role == "monitor") {
      if (const auto w = obs.first_new("fault_window", k.old_window_writer, k.at)) {
        k.rec.new_window_ms = ms_between(k.at, *w);
      }
      const auto nw = obs.window_after(k.at);
      k.rec.new_window_late_ms = nw.late_ms;
      k.rec.windows_lost = nw.lost;
    }
    if (t) k.rec.recovery_ms = ms_between(k.at, *t);
    run.kills.push_back(k.rec);
  }
  run.side_down = side_without_torque(run.kills, spec);

  for (const auto& p : spec.processes) {
    if ((!all_hosts && p.host != opt.supervisor.host) || p.role == "plant") continue;
    AgentAtEnd a;
    a.process = p.name;
    a.role = p.role;
    if (const auto it = at_end.find(p.name); it != at_end.end()) {
      a.seen = true;
      a.status_age_s = std::chrono::duration<double>(end_time - it->second.at).count();
      a.mode = it->second.mode;
      a.active_controller = it->second.active;
    }
    run.agents.push_back(a);
  }
  run.published_controllers = obs.published_controllers();
  run.injected_kinds = obs.injected_kinds();
  if (!memory_path.empty()) {
    MemoryAtEnd m;
    m.path = memory_path;
    try {
      brains::MemoryStore store(memory_path);
      m.integrity_ok = store.integrity_ok();
      for (const auto& c : store.list_controllers()) m.stored.push_back(c.id);
      const auto r = store.load_resources();
      m.excluded.assign(r.excluded.begin(), r.excluded.end());
    } catch (const std::exception& e) {
      m.error = e.what();
    }
    run.memory = std::move(m);
  }
  run.shm_after = shm_files();  // the observer (and the hub) still here, as when shm_before was taken
  return run;
}

// ---- check -------------------------------------------------------------------------------------

Verdict check_mission(const ChaosPlan& plan, const ChaosRun& run) {
  const auto& out = run.outcome;
  // The planner's case-3c rule acting on a side the nemesis really left without torque.
  const bool side_rule =
      out.shutdown && run.side_down && out.shutdown_reason.find("one side lost") != std::string::npos;
  const bool ok = out.reached || (plan.allow_shutdown && out.shutdown) || side_rule;
  std::string d = out.reached    ? "goal reached"
                  : out.shutdown ? "safe shutdown ordered by the planner"
                                 : "neither the goal nor a shutdown";
  if (!out.reached && side_rule) {
    d += ", correct: the kills left the " + run.side_down->side + " side without torque at " +
         seconds(run.side_down->at_s) + " (" + run.side_down->who + ")";
  }
  if (!ok && out.shutdown) d += " (not a correct end here: pass --allow-shutdown for a case that must shut down)";
  if (!out.actions.empty()) d += "; planner: " + out.actions;
  return {"mission", ok, d};
}

Verdict check_recovered(const ChaosRun& run) {
  std::string not_back;
  for (const auto& k : run.kills) {
    if (k.recovery_ms < 0) not_back += join_sep(not_back, ", ") + k.process + " killed at " + seconds(k.at_s);
  }
  const bool ok = not_back.empty();
  return {"recovered", ok,
          ok ? std::to_string(run.kills.size()) + " kill(s), every process back" : "no new output from " + not_back};
}

Verdict check_agents(const ChaosRun& run) {
  std::string missing, disagree;
  std::optional<std::pair<agents::AgentMode, std::uint32_t>> ctl;
  for (const auto& a : run.agents) {
    if (!a.seen || a.status_age_s > 3.0) {
      missing += join_sep(missing, ", ") + a.process;
      continue;
    }
    if (a.role == "control") {
      const auto v = std::make_pair(a.mode, a.active_controller);
      if (!ctl) {
        ctl = v;
      } else if (*ctl != v) {
        disagree += join_sep(disagree, ", ") + a.process;
      }
    }
  }
  const bool ok = missing.empty() && (disagree.empty() || run.outcome.shutdown);
  return {"agents", ok,
          ok ? "every agent alive at the end, the control agents agree on mode and controller"
             : (missing.empty() ? "" : "no live status from " + missing + "; ") +
                   (disagree.empty() ? "" : "disagree on mode/controller: " + disagree)};
}

std::optional<Verdict> check_memory(const ChaosRun& run) {
  if (!run.memory) return std::nullopt;
  const auto& m = *run.memory;
  if (!m.error.empty()) return Verdict{"memory", false, m.path + ": " + m.error};
  std::string problem;
  if (!m.integrity_ok) problem = "integrity check failed";
  std::set<std::string> ids;
  for (const auto& id : m.stored) {
    if (!ids.insert(id).second) problem += join_sep(problem, "; ") + "controller " + id + " twice";
  }
  for (const auto id : run.published_controllers) {
    if (!ids.count(std::to_string(id))) {
      problem += join_sep(problem, "; ") + "controller " + std::to_string(id) + " published but not stored";
    }
  }
  return Verdict{"memory", problem.empty(),
                 problem.empty() ? std::to_string(ids.size()) + " controller(s) in " + m.path : problem};
}

std::optional<Verdict> check_exclusions(const ChaosRun& run) {
  if (!run.memory || !run.memory->error.empty()) return std::nullopt;
  // A sensor excluded in a mission where no sensor fault was injected is a false exclusion (a
  // kill or a network fault taken for a sensor fault). Which sensor a fault hit is not on the
  // wire, so with a sensor fault injected any exclusion passes.
  static const char* kNames[] = {"enc1", "enc2", "enc3", "enc4", "gps", "ins"};
  std::string excluded;
  const auto& ex = run.memory->excluded;
  for (std::size_t k = 0; k < ex.size() && k < 6; ++k) {
    if (ex[k]) excluded += join_sep(excluded, ", ") + kNames[k];
  }
  constexpr std::uint32_t kSensorKinds = 0x3e;  // sensor off, stuck, bias, noise, dropout
  const bool sensor_fault = (run.injected_kinds & kSensorKinds) != 0;
  const bool ok = excluded.empty() || sensor_fault;
  return Verdict{"exclusions", ok,
                 excluded.empty() ? std::string("no sensor excluded")
                 : ok             ? "excluded " + excluded + " (a sensor fault was injected)"
                                  : "excluded " + excluded + " but no sensor fault was injected: a false exclusion"};
}

Verdict check_shm(const ChaosRun& run) {
  std::string leaked;
  for (const auto& f : run.shm_after) {
    if (!run.shm_before.count(f)) leaked += join_sep(leaked, " ") + f;
  }
  return {"shm", leaked.empty(), leaked.empty() ? "nothing left in /dev/shm" : "left: " + leaked};
}

std::optional<Verdict> check_network(const ChaosPlan& plan, const ChaosRun& run) {
  if (plan.faults.empty()) return std::nullopt;
  if (!run.hub) return Verdict{"network", false, "no counters from the hub: the network faults did not run"};
  // Each fault was on and off, and the hub saw it act: not a run that only looked faulty.
  std::string problem;
  for (std::size_t i = 0; i < plan.faults.size(); ++i) {
    const auto& f = plan.faults[i];
    const NetRecord none{f.text, -1, -1, {}};
    const auto& r = i < run.net.size() ? run.net[i] : none;
    if (r.from_s < 0 || r.to_s < 0) {
      problem += join_sep(problem, "; ") + f.text + " was not applied (the mission ended first)";
      continue;
    }
    const std::uint64_t acted = f.kind == NetFault::Kind::kLoss    ? run.hub->lost
                                : f.kind == NetFault::Kind::kDelay ? run.hub->delayed
                                                                   : run.hub->cut;
    if (acted == 0) problem += join_sep(problem, "; ") + f.text + ": no frame affected";
    for (const auto& [name, ms] : r.back) {
      if (ms < 0) problem += join_sep(problem, "; ") + name + " not heard again after " + f.text;
    }
  }
  const auto& h = *run.hub;
  char d[200];
  std::snprintf(d, sizeof d, "hub: %llu frames, %llu delivered, %llu lost, %llu delayed, %llu cut off, %llu overflow",
                static_cast<unsigned long long>(h.frames), static_cast<unsigned long long>(h.delivered),
                static_cast<unsigned long long>(h.lost), static_cast<unsigned long long>(h.delayed),
                static_cast<unsigned long long>(h.cut), static_cast<unsigned long long>(h.overflow));
  return Verdict{"network", problem.empty(), problem.empty() ? std::string(d) : problem + " (" + d + ")"};
}

std::vector<Verdict> check(const ChaosPlan& plan, const ChaosRun& run) {
  std::vector<Verdict> v{check_mission(plan, run), check_recovered(run), check_agents(run)};
  if (auto m = check_memory(run)) v.push_back(std::move(*m));
  if (auto e = check_exclusions(run)) v.push_back(std::move(*e));
  v.push_back(check_shm(run));
  if (auto n = check_network(plan, run)) v.push_back(std::move(*n));
  return v;
}

// ---- report ------------------------------------------------------------------------------------

bool ChaosReport::ok() const {
  return std::all_of(verdicts.begin(), verdicts.end(), [](const Verdict& v) { return v.ok; });
}

std::string ChaosReport::text() const {
  const auto& kills = run.kills;
  std::ostringstream o;
  char line[256];
  o << "chaos: seed " << plan.seed << ", " << kills.size() << " of " << plan.kills.size() << " planned kill(s)\n";
  std::snprintf(line, sizeof line, "%-4s %-9s %-12s %-10s %-8s %s\n", "#", "at", "process", "role", "pid", "recovery");
  o << line;
  for (std::size_t i = 0; i < kills.size(); ++i) {
    const auto& k = kills[i];
    char recovery[32] = "never";
    if (k.recovery_ms >= 0) std::snprintf(recovery, sizeof recovery, "%.0f ms", k.recovery_ms);
    char fresh[112] = "";
    if (k.role == "monitor") {
      if (k.new_window_ms >= 0) {
        std::snprintf(fresh, sizeof fresh,
                      " (first new window %.0f ms, %.0f ms after its last step; %d window(s) lost)", k.new_window_ms,
                      k.new_window_late_ms, k.windows_lost);
      } else {
        std::snprintf(fresh, sizeof fresh, " (no new window)");
      }
    }
    std::snprintf(line, sizeof line, "%-4zu %7.2f s %-12s %-10s %-8d %s%s\n", i + 1, k.at_s, k.process.c_str(),
                  k.role.c_str(), k.pid, recovery, fresh);
    o << line;
  }
  std::map<std::string, std::vector<double>> per_role;
  for (const auto& k : kills) {
    if (k.recovery_ms >= 0) per_role[k.role].push_back(k.recovery_ms);
    if (k.new_window_ms >= 0) per_role["(new window) " + k.role].push_back(k.new_window_ms);
    if (k.new_window_late_ms >= 0) per_role["(window late) " + k.role].push_back(k.new_window_late_ms);
  }
  for (const auto& [role, v] : per_role) {
    std::snprintf(line, sizeof line, "recovery %-10s n %-3zu p50 %6.0f ms  p99 %6.0f ms  max %6.0f ms\n", role.c_str(),
                  v.size(), percentile(v, 0.5), percentile(v, 0.99), percentile(v, 1.0));
    o << line;
  }
  for (const auto& n : run.net) {
    if (n.from_s < 0) {
      std::snprintf(line, sizeof line, "net  %-28s never applied", n.fault.c_str());
    } else {
      std::snprintf(line, sizeof line, "net  %-28s %7.2f s .. %7.2f s", n.fault.c_str(), n.from_s, n.to_s);
    }
    o << line;
    for (const auto& [name, ms] : n.back) {
      if (ms < 0) {
        o << "  " << name << " never heard again";
      } else {
        std::snprintf(line, sizeof line, "  %s back after %.0f ms", name.c_str(), ms);
        o << line;
      }
    }
    o << "\n";
  }
  o << service::outcome_header(run.outcome.tracking) << "\n" << service::outcome_row(run.outcome) << "\n";
  for (const auto& v : verdicts) {
    o << (v.ok ? "PASS " : "FAIL ") << v.name << (v.detail.empty() ? "" : ": " + v.detail) << "\n";
  }
  o << (ok() ? "chaos: every invariant holds\n" : "chaos: an invariant failed\n");
  return o.str();
}

std::string ChaosReport::to_json() const {
  using J = nlohmann::ordered_json;
  J kills = J::array();
  for (const auto& k : run.kills) {
    J e = {{"process", k.process}, {"role", k.role}, {"pid", k.pid}, {"at_s", k.at_s}, {"recovery_ms", k.recovery_ms}};
    if (k.role == "monitor") {
      e["new_window_ms"] = k.new_window_ms;
      e["new_window_late_ms"] = k.new_window_late_ms;
      e["windows_lost"] = k.windows_lost;
    }
    kills.push_back(std::move(e));
  }
  J net = J::array();
  for (const auto& n : run.net) {
    J back = J::object();
    for (const auto& [name, ms] : n.back) back[name] = ms;
    net.push_back({{"fault", n.fault}, {"from_s", n.from_s}, {"to_s", n.to_s}, {"back_ms", back}});
  }
  J invariants = J::array();
  for (const auto& v : verdicts) invariants.push_back({{"name", v.name}, {"ok", v.ok}, {"detail", v.detail}});
  const auto& out = run.outcome;
  J j = {{"seed", plan.seed},
         {"ok", ok()},
         {"reached", out.reached},
         {"shutdown", out.shutdown},
         {"planned_kills", plan.kills.size()},
         {"kills", kills},
         {"net", net}};
  if (run.hub) {
    const auto& h = *run.hub;
    j["hub"] = {{"frames", h.frames}, {"delivered", h.delivered}, {"lost", h.lost}, {"delayed", h.delayed},
                {"cut", h.cut},       {"overflow", h.overflow}};
  }
  j["invariants"] = invariants;
  j["outcome"] = {{"reached", out.reached},
                  {"refused_reached_claims", out.refused_claims},
                  {"given_up", out.given_up},
                  {"time_to_goal_s", out.time_to_goal},
                  {"final_error_m", out.final_error},
                  {"shutdown", out.shutdown},
                  {"shutdown_reason", out.shutdown_reason},
                  {"actions", out.actions}};
  j["restarts"] = run.restarts;
  std::vector<std::string> left;
  for (const auto& f : run.shm_after) {
    if (!run.shm_before.count(f)) left.push_back(f);
  }
  j["shm_left"] = left;
  j["plan"] = plan_json(plan);
  return dump(j);
}

ChaosReport run_chaos(SystemSpec spec, const ChaosOptions& opt) {
  ChaosReport rep;
  rep.plan = make_plan(spec, opt);
  rep.run = run_plan(std::move(spec), opt, rep.plan);
  rep.verdicts = check(rep.plan, rep.run);
  return rep;
}

std::optional<SideDown> side_without_torque(const std::vector<KillRecord>& kills, const SystemSpec& spec) {
  // Every instance of each wheel's control agent: the process with `--wheel k` in its args.
  std::array<std::vector<std::string>, 4> instances;
  for (const auto& p : spec.processes) {
    if (p.role != "control") continue;
    for (std::size_t i = 0; i + 1 < p.args.size(); ++i) {
      if (p.args[i] != "--wheel") continue;
      const std::string& w = p.args[i + 1];
      if (w.size() == 1 && w[0] >= '1' && w[0] <= '4')
        instances[static_cast<std::size_t>(w[0] - '1')].push_back(p.name);
    }
  }
  // Down at t: killed at or before t and not back by t.
  const auto down = [&](const std::string& name, double t) {
    return std::any_of(kills.begin(), kills.end(), [&](const KillRecord& k) {
      return k.process == name && k.at_s <= t && (k.recovery_ms < 0 || t < k.at_s + k.recovery_ms / 1000.0);
    });
  };
  const auto wheel_down = [&](std::size_t w, double t) {
    return !instances[w].empty() &&
           std::all_of(instances[w].begin(), instances[w].end(), [&](const std::string& n) { return down(n, t); });
  };
  // A side goes down at a kill: look at each kill's moment, in order.
  std::vector<const KillRecord*> order;
  for (const auto& k : kills) order.push_back(&k);
  std::sort(order.begin(), order.end(), [](const KillRecord* a, const KillRecord* b) { return a->at_s < b->at_s; });
  for (const KillRecord* k : order) {
    for (std::size_t side = 0; side < 2; ++side) {
      if (!wheel_down(2 * side, k->at_s) || !wheel_down(2 * side + 1, k->at_s)) continue;
      SideDown s;
      s.at_s = k->at_s;
      s.side = side == 0 ? "left" : "right";
      for (const KillRecord* e : order) {
        const auto& l = instances[2 * side];
        const auto& r = instances[2 * side + 1];
        const bool on_side = std::find(l.begin(), l.end(), e->process) != l.end() ||
                             std::find(r.begin(), r.end(), e->process) != r.end();
        if (!on_side || !down(e->process, k->at_s)) continue;
        char at[32];
        std::snprintf(at, sizeof at, "%.2f s", e->at_s);
        s.who += (s.who.empty() ? "" : ", ") + e->process + " killed at " + at;
      }
      return s;
    }
  }
  return std::nullopt;
}

}  // namespace marc::launch
