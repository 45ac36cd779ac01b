// marc::service — what every DDS process of the system shares: bus options, the clock mode,
// stop on SIGINT/SIGTERM without polling, the agent-status publisher (liveliness), logging,
// and one main() wrapper that turns errors into clear messages and exit codes.
//
//   int main(int argc, char** argv) {
//     service::Options opt{"estimator", common::Role::ROLE_ESTIMATOR};
//     return service::run(argc, argv, "marc_estimator: ...", opt,
//                         [&](CLI::App& app) { app.add_option(...); },
//                         [&](service::Context& ctx) { ...; return 0; });
//   }
#pragma once

#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <atomic>
#include <chrono>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/topics.hpp"

namespace marc::service {

// --dds, --domain, --qos, --iface: every DDS-facing process and sub-command takes them.
struct BusOptions {
  std::optional<std::string> dds;
  std::optional<int> domain;
  std::string qos_file;
  std::string iface;
  void add_to(CLI::App& app);
  std::shared_ptr<const bus::QosFile> load_qos() const;
  // `role`: what the participant may write (bus::roles(); empty: the one its name implies).
  std::unique_ptr<bus::Participant> connect(const std::string& name, const std::string& role = {}) const;
};

// realtime: the plant steps every T_s of wall time. lockstep: it steps when the four wheel
// commands of the step arrived (or a timeout passed), as fast as the loop closes.
enum class ClockMode : std::uint8_t { kRealtime = 0, kLockstep = 1 };
std::string_view to_string(ClockMode c);
// Throws bus::ConfigError naming the valid values.
ClockMode parse_clock(std::string_view s, std::string_view origin = "--clock");

// Who runs a service's pass of the control path: see Drive.
enum class Delivery : std::uint8_t { kWaker = 0, kListener = 1 };
std::string_view to_string(Delivery d);
Delivery parse_delivery(std::string_view s, std::string_view origin = "--delivery");

// The QoS of a system topic for a clock mode. In lockstep every stream is made reliable (keep
// last 64, writers block up to 50 ms) and loses its deadline: nothing may be lost, and pacing is
// not real time. Every process of one system must use the same clock (a mismatch shows up as an
// incompatible-QoS event, never as silent loss).
// The profile is what the topic's writers offer; reader_qos is what a plain reader asks
// (the file's `reader:` profile of the topic, e.g. best effort where the writers also keep a
// reliable history for the monitor: docs/qos.md). A reader that wants all the writers keep
// (the monitor's window) asks topic_qos.
bus::QosProfile topic_qos(const bus::QosFile& qos, std::string_view topic, ClockMode clock);
bus::QosProfile reader_qos(const bus::QosFile& qos, std::string_view topic, ClockMode clock);

template <class T>
bus::Writer<T> make_writer(bus::Participant& p, topics::Topic<T> t, ClockMode c, bus::EventHandler h = {}) {
  return bus::Writer<T>(p, std::string(t.name), topic_qos(p.qos(), t.name, c), std::move(h));
}

// SIGINT/SIGTERM: set a flag and notify the waker of the process's loop. install() blocks both
// (and SIGCHLD, which only wakes the loop: the supervisor reaps its children then) in the calling
// thread before any DDS thread exists (they inherit the mask), and starts one thread that waits
// for them. A process started from here must unblock them before exec (launch does).
class StopSignal {
 public:
  static void install();
  static void attach(bus::Waker* w);  // woken on a stop request
  static void detach(bus::Waker* w);  // before the waker goes away
  // attach() for a scope: a waker on the stack must not outlive its registration.
  struct Scoped {
    explicit Scoped(bus::Waker* w) : w_(w) { attach(w); }
    ~Scoped() { detach(w_); }
    Scoped(const Scoped&) = delete;
    Scoped& operator=(const Scoped&) = delete;
    bus::Waker* w_;
  };
  static bool requested();
  static int signal_number();  // which one (0 if none)
  static void request();       // as if a signal arrived (tests, a service ending itself)

  // The stop's deadline (a service process: run() arms it). A process still alive `after` a
  // stop request writes to stderr the phase it is in (`phase()`) and, when gdb is installed,
  // the stack of every thread, then ends with _exit: the code its body returned if the body
  // had returned (its work is done; what hangs is the teardown of DDS entities), else 1. A
  // vendor's teardown that deadlocks (e.g. Fast DDS's timer unregistration, eProsima/Fast-DDS
  // #4026) then leaves a reason in the log instead of the supervisor's SIGKILL. 0 disarms.
  static void arm_deadline(std::chrono::milliseconds after);
  // More time for a stop that does bounded work of its own (the realtime plant brings the
  // rover to rest: up to 5 s), also while the deadline runs.
  static void extend_deadline(std::chrono::milliseconds by);
  static void phase(const char* what);  // a string literal: kept by pointer
  static void body_returned(int rc);
};

// Common settings of a service process, filled from the command line.
struct Options {
  std::string agent_id;  // e.g. "plant", "estimator", "control.1"; --name overrides
  common::Role role = common::Role::ROLE_TEST;
  BusOptions bus;
  ClockMode clock = ClockMode::kRealtime;
  std::string clock_name = "realtime";
  Delivery delivery = Delivery::kListener;  // from --delivery, else $MARC_DELIVERY, else listener
  std::string delivery_name;
  std::string log_level = "info";
  std::uint64_t seed = 1;
  // The participant's role in bus::roles() (who may write what); empty: the one of `role`
  // above (fbl sets "fbl": it drives every wheel).
  std::string bus_role;
};

// bus::roles()'s name of a process role ("" for the ones that are not a process's).
std::string bus_role_of(common::Role r);

// The agent's status (topic marc/agents/status, keyed by agent id, liveliness-carrying): mode,
// acks, counters; published on every change and at least once per `period`.
// The last seq of `issuer` that a status acknowledges (AgentStatus.acks; 0: none).
std::uint64_t acked_seq(const agents::AgentStatus& s, std::string_view issuer);

class StatusReporter {
 public:
  StatusReporter(bus::Participant& p, const Options& o,
                 std::chrono::milliseconds period = std::chrono::milliseconds(1000));
  void set_mode(agents::AgentMode m, std::string_view detail = {});
  void set_step(std::uint64_t step);
  void set_rejected(std::uint64_t n);
  void set_ack(std::uint64_t seq);
  // The last seq applied per issuer (AgentStatus.acks; CommandInbox::acks), at most 4.
  void set_acks(const std::vector<std::pair<std::string, std::uint64_t>>& acks);
  void set_config_version(std::uint32_t v);
  void set_active_controller(std::uint32_t id);
  void set_learning(agents::LearningStatus l);
  void set_strength(std::uint32_t s);
  // Publishes when something changed or the period passed.
  void tick(std::chrono::steady_clock::time_point now = std::chrono::steady_clock::now());
  void publish_now();
  const agents::AgentStatus& current() const { return s_; }

 private:
  bus::Writer<agents::AgentStatus> w_;
  agents::AgentStatus s_;
  bool dirty_ = true;
  std::chrono::milliseconds period_;
  std::chrono::steady_clock::time_point last_{};
};

// Who runs a service's pass (docs/services.md, "Who runs a step"). A pass drains the service's
// readers and acts on what came; it is run under one mutex by whichever thread gets there first:
//   - the service's own thread, after its waker woke it or its timer passed;
//   - with the listener delivery (the default for realtime), the vendor's listener thread of a
//     driving reader (the control path: sensors and tick at the estimator, the estimate at the
//     navigator, estimate and reference at a controller, wheel commands at the plant), at once,
//     with no thread hand-off: two wake-ups fewer per hop (docs/benchmarks.md, bus).
// A listener that finds a pass running (or the pass not started yet, or stopped) only wakes the
// service's thread; every pass drains every reader, so nothing waits for a later sample.
// A sample written inside a pass that a reader of the same process gets at once (local
// delivery on the same thread) also just wakes the service's thread: passes never nest.

class Drive {
 public:
  Drive(bus::Waker& waker, Delivery d) : waker_(waker), delivery_(d) {}
  Drive(const Drive&) = delete;
  Drive& operator=(const Drive&) = delete;

  // Hooks for a driving reader: the listener runs the pass (listener delivery) or wakes the
  // service's thread (waker delivery, and the other readers).
  bus::ReaderHooks hooks();
  // From now on listener threads run `pass`; it returns true when the service's thread must
  // look at its timers again (e.g. a step now waits for a deadline). Call once the service's
  // members exist; stop() before they go (a service's destructor, first thing).
  void start(std::function<bool()> pass);
  void stop();

  // The service's own thread: hold one around its pass (and anything else that touches the
  // service's state). Rethrows what a pass on a listener thread threw.
  class Pass {
   public:
    explicit Pass(Drive& d);
    ~Pass();
    Pass(const Pass&) = delete;
    Pass& operator=(const Pass&) = delete;

   private:
    std::unique_lock<std::mutex> lk_;
  };

  std::uint64_t listener_passes() const { return listener_passes_.load(std::memory_order_relaxed); }

 private:
  void on_data();

  bus::Waker& waker_;
  const Delivery delivery_;
  std::mutex m_;
  std::function<bool()> pass_;  // guarded by m_
  std::exception_ptr failed_;   // guarded by m_: thrown by a pass on a listener thread
  std::atomic<std::uint64_t> listener_passes_{0};
};

// What a service's body gets.
struct Context {
  Options& opt;
  bus::Participant& participant;
  spdlog::logger& log;
  StatusReporter& status;
  bus::Waker& waker;  // attached to StopSignal; pass it to every reader
  Drive& drive;       // who runs a pass: see Drive
  // An App run in-process (tests, several Apps on the memory bus) stops when this is set (and
  // ctx.waker notified); a process also stops on SIGINT/SIGTERM.
  const std::atomic<bool>* stop = nullptr;
  bool stopping() const {
    return StopSignal::requested() || (stop != nullptr && stop->load(std::memory_order_relaxed));
  }
};

// The loop of a service whose work is one pass: from now on `pass` runs on the driving readers'
// listener threads (Drive) and on this thread after every wake-up of ctx.waker or `idle`,
// until ctx.stopping(). The one copy of what the estimator, fbl, navigator and control agents
// ran each in their own main. Returns 0.
int serve(Context& ctx, const std::function<void()>& pass, std::chrono::milliseconds idle);

// Parses options (common ones + `add_options`), installs the stop signal, creates the
// participant and the status reporter, runs `body`. Errors: bad option 2 (CLI11's message),
// configuration 2 (bus::ConfigError: names the thing and the fix), anything else 1.
int run(int argc, char** argv, std::string_view description, Options& opt,
        const std::function<void(CLI::App&)>& add_options, const std::function<int(Context&)>& body);

// Stamp of control step n (sim time = n T_s, plant::kTs).
common::Stamp stamp_of(std::uint64_t step);

// The number of rejected samples over readers, for the status (every pass: no string copies).
template <class... R>
std::uint64_t rejected_of(const R&... r) {
  return (std::uint64_t{0} + ... + r.rejected());
}

// The hooks of a reader of orders, controllers, goals, injections, the configuration or the
// fault vector: woken by ctx.waker, and only writers that hold the topic's role hand samples
// over (bus::ReaderHooks::writers_by_role); a refused writer and a second writer are logged
// (refusals the 1st, 2nd, 4th, 8th... time) and counted in the reader's rejected().
// `base`: other hooks to check by role (its on_event is called too).
bus::ReaderHooks command_hooks(Context& ctx);
bus::ReaderHooks command_hooks(Context& ctx, bus::ReaderHooks base);

}  // namespace marc::service
