#include "marc/service/runtime.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <mutex>
#include <set>
#include <thread>
#include <utility>
#include <vector>

#include "marc/base/cli.hpp"
#include "marc/bus/roles.hpp"
#include "marc/service/convert.hpp"
#include "marc/service/step_guard.hpp"

#include <spdlog/sinks/stdout_color_sinks.h>

#include "marc/plant/params.hpp"

extern char** environ;

namespace marc::service {

// ---- bus options -----------------------------------------------------------------------------
void BusOptions::add_to(CLI::App& app) {
  app.add_option("--dds", dds, "DDS vendor: fastdds | cyclonedds (default: $MARC_DDS_VENDOR, else cyclonedds)");
  app.add_option("--domain", domain, "DDS domain id 0..232 (default: $MARC_DOMAIN, else 0)");
  app.add_option("--qos", qos_file, "QoS profile file (default: $MARC_QOS_FILE, else qos/marc.qos.yaml)");
  app.add_option("--iface", iface, "network interface to pin (default: the QoS file's, lo)");
}

std::shared_ptr<const bus::QosFile> BusOptions::load_qos() const {
  return std::make_shared<bus::QosFile>(bus::QosFile::load(qos_file.empty() ? bus::QosFile::default_path() : qos_file));
}

std::unique_ptr<bus::Participant> BusOptions::connect(const std::string& name, const std::string& role) const {
  auto qos = load_qos();
  bus::ParticipantConfig cfg{bus::resolve_vendor(dds), bus::resolve_domain(domain), name};
  cfg.role = role;
  if (cfg.vendor == bus::Vendor::kMemory) {
    throw bus::ConfigError(std::string(dds ? "--dds" : "MARC_DDS_VENDOR") +
                           ": memory connects the participants of one process only, and " + name +
                           " talks to other processes; use fastdds or cyclonedds");
  }
  if (!iface.empty()) {
    auto s = qos->participant();
    s.interface = iface;
    cfg.settings = s;
  }
  return bus::make_participant(cfg, qos);
}

std::string bus_role_of(common::Role r) {
  std::string n = short_name(r);  // ROLE_PLANT -> plant; recorder, cli, supervisor, test are no bus role
  return bus::is_role(n) ? n : std::string();
}

bus::ReaderHooks command_hooks(Context& ctx) { return command_hooks(ctx, bus::ReaderHooks{&ctx.waker, {}}); }

bus::ReaderHooks command_hooks(Context& ctx, bus::ReaderHooks base) {
  bus::ReaderHooks h = std::move(base);
  h.writers_by_role = true;
  spdlog::logger* log = &ctx.log;
  // The first refusal of every writer (up to 64 of them), then the 2nd, 4th, 8th... of all.
  auto named = std::make_shared<std::pair<std::mutex, std::set<bus::Guid>>>();
  h.on_event = [log, named, chained = std::move(h.on_event)](const bus::Event& e) {
    if (chained) chained(e);
    if (e.kind == bus::EventKind::kRefusedWriter) {
      bool first = false;
      {
        std::lock_guard<std::mutex> lk(named->first);
        first = named->second.size() < 64 && named->second.insert(e.remote).second;
      }
      if (first || worth_logging(static_cast<std::uint64_t>(e.total))) {
        log->warn("refused ({}x on {}): {}", e.total, e.topic, e.detail);
      }
    } else if (e.kind == bus::EventKind::kSecondWriter) {
      log->warn("{}", e.detail);
    }
  };
  return h;
}

// ---- clock -------------------------------------------------------------------------------
std::string_view to_string(ClockMode c) { return c == ClockMode::kLockstep ? "lockstep" : "realtime"; }

std::string_view to_string(Delivery d) { return d == Delivery::kListener ? "listener" : "waker"; }

Delivery parse_delivery(std::string_view s, std::string_view origin) {
  if (s == "listener") return Delivery::kListener;
  if (s == "waker") return Delivery::kWaker;
  throw bus::ConfigError(std::string(origin) + ": '" + std::string(s) +
                         "' is not a delivery; use listener (a pass runs on the DDS listener thread) | "
                         "waker (the service's thread is woken)");
}

namespace {
thread_local bool t_in_pass = false;  // this thread runs a pass (no nesting: see Drive)
}

bus::ReaderHooks Drive::hooks() {
  if (delivery_ == Delivery::kWaker) return bus::ReaderHooks{&waker_, {}, {}};
  // No waker: the hook wakes the service's thread itself, only when it does not run the pass.
  return bus::ReaderHooks{nullptr, [this](const bus::Event&) { waker_.notify(); }, [this] { on_data(); }};
}

void Drive::start(std::function<bool()> pass) {
  std::lock_guard<std::mutex> lk(m_);
  if (delivery_ == Delivery::kListener) pass_ = std::move(pass);
}

void Drive::stop() {
  std::lock_guard<std::mutex> lk(m_);  // waits for a pass running on a listener thread
  pass_ = nullptr;
}

void Drive::on_data() {
  if (t_in_pass || !m_.try_lock()) {
    waker_.notify();
    return;
  }
  std::unique_lock<std::mutex> lk(m_, std::adopt_lock);
  if (!pass_ || failed_) {
    lk.unlock();
    waker_.notify();
    return;
  }
  t_in_pass = true;
  bool wake = false;
  try {
    wake = pass_();
  } catch (...) {
    failed_ = std::current_exception();  // the service's thread rethrows it (Pass)
    wake = true;
  }
  t_in_pass = false;
  listener_passes_.fetch_add(1, std::memory_order_relaxed);
  lk.unlock();
  if (wake) waker_.notify();
}

Drive::Pass::Pass(Drive& d) : lk_(d.m_) {
  if (d.failed_) std::rethrow_exception(std::exchange(d.failed_, nullptr));
  t_in_pass = true;
}

Drive::Pass::~Pass() { t_in_pass = false; }

int serve(Context& ctx, const std::function<void()>& pass, std::chrono::milliseconds idle) {
  ctx.drive.start([&pass] {
    pass();
    return false;
  });
  while (!ctx.stopping()) {
    {
      Drive::Pass p(ctx.drive);
      pass();
    }
    ctx.waker.wait_for(idle);
  }
  StopSignal::phase("closing the service's readers and writers");
  ctx.drive.stop();
  return 0;
}

ClockMode parse_clock(std::string_view s, std::string_view origin) {
  if (s == "realtime") return ClockMode::kRealtime;
  if (s == "lockstep") return ClockMode::kLockstep;
  throw bus::ConfigError(std::string(origin) + ": '" + std::string(s) + "' is not a clock; use realtime | lockstep");
}

namespace {
// A stream is a topic whose plain readers take it best effort in real time (its writers may
// keep a reliable history besides: stream_kept); in lockstep all its endpoints become reliable
// and deep.
bool is_stream(const bus::QosFile& qos, std::string_view topic) {
  return qos.reader_profile_for_topic(std::string(topic)).reliability == bus::Reliability::kBestEffort;
}
bus::QosProfile for_clock(bus::QosProfile p, bool stream, ClockMode clock) {
  if (clock == ClockMode::kLockstep && stream) {
    p.name += "+lockstep";
    p.reliability = bus::Reliability::kReliable;
    p.max_blocking_time = std::chrono::milliseconds(50);
    // A deep history: a passive reader (monitor, recorder) may lag far behind a run at 2000+
    // steps/s and still gets every step, up to 1024 steps (0.5 s) behind. (KEEP_ALL did the same
    // on one vendor; between a Fast DDS writer and a Cyclone reader one run delivered nothing to
    // the monitor, so the bounded form both vendors treat alike is used.)
    p.history = bus::HistoryKind::kKeepLast;
    p.depth = std::max(p.depth, 1024);
    p.deadline = bus::kInfinite;
  }
  return p;
}
}  // namespace

bus::QosProfile topic_qos(const bus::QosFile& qos, std::string_view topic, ClockMode clock) {
  return for_clock(qos.profile_for_topic(std::string(topic)), is_stream(qos, topic), clock);
}

bus::QosProfile reader_qos(const bus::QosFile& qos, std::string_view topic, ClockMode clock) {
  return for_clock(qos.reader_profile_for_topic(std::string(topic)), is_stream(qos, topic), clock);
}

// ---- stop signal -----------------------------------------------------------------------------
namespace {
std::atomic<int> g_signal{0};
std::atomic<bool> g_stop{false};
std::mutex g_waker_mutex;
std::vector<bus::Waker*>& wakers() {
  static std::vector<bus::Waker*> w;
  return w;
}
void wake_all() {
  std::lock_guard<std::mutex> lk(g_waker_mutex);
  for (auto* w : wakers()) w->notify();
}

// The stop's deadline (StopSignal::arm_deadline).
std::atomic<long long> g_deadline_ms{0};
std::atomic<long long> g_extra_ms{0};  // extend_deadline()
std::atomic<const char*> g_phase{"starting"};
std::atomic<int> g_body_rc{-1};
std::once_flag g_watchdog_once;

// The stack of every thread of this process by gdb, into stderr, if gdb is there; bounded.
void dump_stacks() {
  const char* gdb = "/usr/bin/gdb";
  if (::access(gdb, X_OK) != 0) {
    std::fprintf(stderr, "marc: no thread stacks (gdb is not installed)\n");
    return;
  }
  const std::string pid = std::to_string(::getpid());
  std::vector<std::string> args{gdb, "-p", pid, "-batch", "-nx", "-q", "-ex", "thread apply all bt 30"};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_adddup2(&fa, STDERR_FILENO, STDOUT_FILENO);
  pid_t child = -1;
  const int e = ::posix_spawn(&child, gdb, &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (e != 0) {
    std::fprintf(stderr, "marc: gdb did not start (%s)\n", std::strerror(e));
    return;
  }
  for (int i = 0; i < 100; ++i) {  // 5 s at most
    int st = 0;
    if (::waitpid(child, &st, WNOHANG) == child) return;
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  std::fprintf(stderr, "marc: gdb took over 5 s: stopped\n");
  ::kill(child, SIGKILL);
  ::waitpid(child, nullptr, 0);
}

void start_watchdog() {
  if (g_deadline_ms.load() <= 0) return;
  std::call_once(g_watchdog_once, [] {
    std::thread([] {
      const auto from = std::chrono::steady_clock::now();
      auto due = [&] { return from + std::chrono::milliseconds(g_deadline_ms.load() + g_extra_ms.load()); };
      for (auto now = from; now < due(); now = std::chrono::steady_clock::now()) {
        std::this_thread::sleep_for(
            std::min<std::chrono::steady_clock::duration>(due() - now, std::chrono::milliseconds(50)));
      }
      const long long waited = g_deadline_ms.load() + g_extra_ms.load();
      const int rc = g_body_rc.load();
      std::fprintf(stderr,
                   "marc: pid %d still running %lld ms after its stop request, in phase '%s' (%s); "
                   "the stacks of its threads follow, then it exits with code %d\n",
                   static_cast<int>(::getpid()), waited, g_phase.load(),
                   rc >= 0 ? "its work was done: the teardown hangs" : "its loop did not end", rc >= 0 ? rc : 1);
      std::fflush(stderr);
      dump_stacks();
      std::fflush(stderr);
      ::_exit(rc >= 0 ? rc : 1);
    }).detach();
  });
}
}  // namespace

void StopSignal::arm_deadline(std::chrono::milliseconds after) {
  g_deadline_ms = after.count();
  if (g_stop.load()) start_watchdog();
}
void StopSignal::extend_deadline(std::chrono::milliseconds by) { g_extra_ms += by.count(); }
void StopSignal::phase(const char* what) { g_phase = what; }
void StopSignal::body_returned(int rc) { g_body_rc = rc; }

void StopSignal::install() {
  static std::once_flag once;
  std::call_once(once, [] {
    sigset_t set;
    sigemptyset(&set);
    sigaddset(&set, SIGINT);
    sigaddset(&set, SIGTERM);
    sigaddset(&set, SIGCHLD);  // a child ended: wake the loop (the supervisor reaps), no stop
    pthread_sigmask(SIG_BLOCK, &set, nullptr);
    std::thread([set] {
      int sig = 0;
      while (sigwait(&set, &sig) == 0) {
        if (sig != SIGCHLD) {
          g_signal = sig;
          g_stop = true;
          start_watchdog();
        }
        wake_all();
      }
    }).detach();
  });
}

void StopSignal::attach(bus::Waker* w) {
  std::lock_guard<std::mutex> lk(g_waker_mutex);
  wakers().push_back(w);
}
void StopSignal::detach(bus::Waker* w) {
  std::lock_guard<std::mutex> lk(g_waker_mutex);
  auto& v = wakers();
  v.erase(std::remove(v.begin(), v.end(), w), v.end());
}
bool StopSignal::requested() { return g_stop.load(); }
int StopSignal::signal_number() { return g_signal.load(); }
void StopSignal::request() {
  g_stop = true;
  start_watchdog();
  wake_all();
}

// ---- status ------------------------------------------------------------------------------
namespace {
std::string host_name() {
  char buf[256] = {0};
  if (::gethostname(buf, sizeof buf - 1) != 0) return "unknown";
  return buf;
}
}  // namespace

StatusReporter::StatusReporter(bus::Participant& p, const Options& o, std::chrono::milliseconds period)
    : w_(p, std::string(topics::kAgentStatus.name)), period_(period) {
  s_.agent_id(o.agent_id);
  s_.role(o.role);
  s_.mode(agents::AgentMode::MODE_STARTING);
  s_.learning(agents::LearningStatus::LEARN_NOT_LEARNING);
  s_.pid(static_cast<std::uint32_t>(::getpid()));
  s_.host(host_name().substr(0, 64));
  s_.vendor(std::string(bus::to_string(p.vendor())));
}

void StatusReporter::set_mode(agents::AgentMode m, std::string_view detail) {
  const std::string d(detail.substr(0, 128));
  if (s_.mode() != m || std::string(s_.detail()) != d) dirty_ = true;
  s_.mode(m);
  s_.detail(d);
}
void StatusReporter::set_step(std::uint64_t step) { s_.stamp(stamp_of(step)); }
void StatusReporter::set_rejected(std::uint64_t n) {
  const auto v = static_cast<std::uint32_t>(std::min<std::uint64_t>(n, UINT32_MAX));
  if (v != s_.rejected_samples()) dirty_ = true;
  s_.rejected_samples(v);
}
void StatusReporter::set_ack(std::uint64_t seq) {
  if (seq != s_.last_command_seq()) dirty_ = true;
  s_.last_command_seq(seq);
}
void StatusReporter::set_acks(const std::vector<std::pair<std::string, std::uint64_t>>& acks) {
  std::vector<agents::CommandAck> v;
  for (const auto& [issuer, seq] : acks) {
    if (v.size() == 4) break;
    agents::CommandAck a;
    a.issuer(issuer.substr(0, 32));
    a.seq(seq);
    v.push_back(a);
  }
  if (v != s_.acks()) dirty_ = true;
  s_.acks(std::move(v));
}
std::uint64_t acked_seq(const agents::AgentStatus& s, std::string_view issuer) {
  for (const auto& a : s.acks()) {
    if (issuer == a.issuer().c_str()) return a.seq();
  }
  return 0;
}

void StatusReporter::set_config_version(std::uint32_t v) {
  if (v != s_.config_version()) dirty_ = true;
  s_.config_version(v);
}
void StatusReporter::set_active_controller(std::uint32_t id) {
  if (id != s_.active_controller_id()) dirty_ = true;
  s_.active_controller_id(id);
}
void StatusReporter::set_strength(std::uint32_t v) {
  if (v != s_.ownership_strength()) dirty_ = true;
  s_.ownership_strength(v);
}
void StatusReporter::set_learning(agents::LearningStatus l) {
  if (l != s_.learning()) dirty_ = true;
  s_.learning(l);
}

void StatusReporter::tick(std::chrono::steady_clock::time_point now) {
  if (dirty_ || now - last_ >= period_) {
    last_ = now;
    publish_now();
  }
}

void StatusReporter::publish_now() {
  s_.heartbeat(s_.heartbeat() + 1);
  if (!w_.write(s_))
    spdlog::error("{}: status refused (a field out of range), not published", s_.agent_id().to_string());
  dirty_ = false;
}

// ---- run ---------------------------------------------------------------------------------
common::Stamp stamp_of(std::uint64_t step) {
  common::Stamp s;
  s.step(step);
  s.sim_time(static_cast<double>(step) * plant::kTs);
  return s;
}

// MARC_STOP_DEADLINE_MS (default 4000; 0: none): within the supervisor's default grace of 10 s,
// with room for gdb's stacks.
namespace {
std::chrono::milliseconds stop_deadline() {
  const char* v = std::getenv("MARC_STOP_DEADLINE_MS");
  if (v == nullptr || *v == '\0') return std::chrono::milliseconds(4000);
  char* end = nullptr;
  const long long ms = std::strtoll(v, &end, 10);
  if (end == v || *end != '\0' || ms < 0 || ms > 3600000) {
    throw bus::ConfigError(std::string("MARC_STOP_DEADLINE_MS: '") + v +
                           "' is not a number of milliseconds 0..3600000 (0: no deadline)");
  }
  return std::chrono::milliseconds(ms);
}
}  // namespace

int run(int argc, char** argv, std::string_view description, Options& opt,
        const std::function<void(CLI::App&)>& add_options, const std::function<int(Context&)>& body) {
  StopSignal::install();  // before any DDS thread: they inherit the blocked mask
  CLI::App app{std::string(description)};
  show_defaults(app);
  opt.bus.add_to(app);
  app.add_option("--clock", opt.clock_name, "realtime | lockstep (every process of a system the same)")
      ->capture_default_str();
  app.add_option("--delivery", opt.delivery_name,
                 "listener | waker: who runs a step of the control path (listener: the DDS listener "
                 "thread, no hand-off; default: $MARC_DELIVERY, else listener)");
  app.add_option("--name", opt.agent_id, "agent id in marc/agents/status")->capture_default_str();
  app.add_option("--seed", opt.seed, "scenario seed")->capture_default_str();
  app.add_option("--log-level", opt.log_level, "trace | debug | info | warn | error")->capture_default_str();
  if (add_options) add_options(app);
  const std::string program =
      argc > 0 ? std::string(argv[0]).substr(std::string(argv[0]).find_last_of('/') + 1) : "marc";
  app.set_version_flag("--version", program + " " + MARC_VERSION + " (" + bus::vendor_versions() + ")");
  app.footer(kExitTable);
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    return exit_of(app, e);
  }
  auto log = spdlog::stderr_color_mt(opt.agent_id);
  log->set_pattern("%H:%M:%S.%e %n %^%l%$ %v");
  try {
    opt.clock = parse_clock(opt.clock_name);
    if (opt.delivery_name.empty()) {
      if (const char* d = std::getenv("MARC_DELIVERY"); d && *d) {
        opt.delivery = parse_delivery(d, "MARC_DELIVERY");
      } else {
        opt.delivery = Delivery::kListener;
      }
    } else {
      opt.delivery = parse_delivery(opt.delivery_name);
    }
    const auto level = spdlog::level::from_str(opt.log_level);
    if (level == spdlog::level::off && opt.log_level != "off") {
      throw bus::ConfigError("--log-level: '" + opt.log_level +
                             "' is not a level; use trace | debug | info | warn | error | off");
    }
    log->set_level(level);
    StopSignal::arm_deadline(stop_deadline());
    StopSignal::phase("joining the domain");
    auto part = opt.bus.connect(opt.agent_id, opt.bus_role.empty() ? bus_role_of(opt.role) : opt.bus_role);
    StatusReporter status(*part, opt);
    bus::Waker waker;
    StopSignal::Scoped attached(&waker);
    Drive drive(waker, opt.delivery);
    Context ctx{opt, *part, *log, status, waker, drive};
    log->info("{} on {} domain {}, clock {}, delivery {}, pid {}", opt.agent_id, bus::to_string(part->vendor()),
              part->domain(), to_string(opt.clock), to_string(opt.delivery), ::getpid());
    StopSignal::phase("running");
    const int rc = body(ctx);
    StopSignal::body_returned(rc);
    StopSignal::phase("publishing its stopped status");
    status.set_mode(agents::AgentMode::MODE_STOPPED, rc == 0 ? "exited" : "failed");
    status.publish_now();
    log->info("stopped ({})", rc == 0 ? "ok" : "error " + std::to_string(rc));
    StopSignal::phase("deleting its DDS participant and exiting");
    return rc;
  } catch (const bus::ConfigError& e) {
    log->error("{}", e.what());
    return 2;
  } catch (const std::exception& e) {
    log->error("{}", e.what());
    return 1;
  }
}

}  // namespace marc::service
