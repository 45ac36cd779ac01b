// marc_bus_peer: the other process of the bus integration tests and of `scripts/bench bus`.
//   write-all     write N pattern samples of every IDL type, then stay until signalled
//   alive         write one AgentStatus (liveliness profile), then stay until killed
//   write-invalid write valid and malformed EncoderSamples alternately, bypassing validation
//   write-malformed  on --topic (a system topic: its type and QoS from the tables), through a
//                 Fast DDS BytesWriter: --count rounds of the malformed corpus of the topic's type
//                 (tests/support/cdr_corpus.hpp), each round followed by one valid sample
//                 (fill pattern of seed round + 1000; --valid 0: none; --refused-only 1: only
//                 the mutants both vendors' readers refuse as they arrive, padded to 4-byte
//                 words; the others decode as valid, forged samples); prints
//                 "malformed M valid V"
//   pong          echo every GpsSample on test/ping back on test/pong (round-trip benchmark)
//   pong-listener the same, answered on the listener thread (the in-listener delivery path)
//   stream        wait for a reader of --topic, then write --count GpsSamples (steps 1..count);
//                 with --echo-topic, first step-0 samples until one is echoed (at most 3 s)
//                 every --period-ms, with --reliability and a keep-last --depth; prints
//                 "published N" (recorder loss test, wire capture)
//   relay         republish every GpsSample of --topic on --echo-topic from the listener, with
//                 position[2] set to --first (a stage of `scripts/bench system`'s chain floor;
//                 --echo-topic "" only takes: a passive reader like the monitor; --profile P, the
//                 QoS profile of both, default stream)
#include <signal.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/topics.hpp"
#include "support/cdr_corpus.hpp"
#include "support/topics.hpp"

using namespace marc;
using namespace std::chrono_literals;

namespace {

struct Args {
  std::string mode;
  std::string dds = "cyclonedds";
  int domain = 0;
  int count = 3;
  int linger_ms = 20000;
  int first = 0;
  std::string topic = "test/stream";
  int period_ms = 10;
  int depth = 4;
  std::string reliability = "reliable";
  std::string echo_topic;
  std::string profile = "stream";
  bool profile_given = false;
  int valid = 1;
  bool refused_only = false;
  int strength = 100;
};

Args parse(int argc, char** argv) {
  Args a;
  if (argc < 2) throw std::runtime_error("usage: marc_bus_peer MODE [--dds V] [--domain D] [--count N]");
  a.mode = argv[1];
  for (int i = 2; i + 1 < argc; i += 2) {
    const std::string k = argv[i], v = argv[i + 1];
    if (k == "--dds")
      a.dds = v;
    else if (k == "--domain")
      a.domain = std::stoi(v);
    else if (k == "--count")
      a.count = std::stoi(v);
    else if (k == "--linger-ms")
      a.linger_ms = std::stoi(v);
    else if (k == "--first")
      a.first = std::stoi(v);
    else if (k == "--topic")
      a.topic = v;
    else if (k == "--period-ms")
      a.period_ms = std::stoi(v);
    else if (k == "--depth")
      a.depth = std::stoi(v);
    else if (k == "--reliability")
      a.reliability = v;
    else if (k == "--echo-topic")
      a.echo_topic = v;
    else if (k == "--profile")
      a.profile = v, a.profile_given = true;
    else if (k == "--valid")
      a.valid = std::stoi(v);
    else if (k == "--refused-only")
      a.refused_only = std::stoi(v) != 0;
    else if (k == "--strength")
      a.strength = std::stoi(v);
    else
      throw std::runtime_error("unknown option " + k);
  }
  return a;
}

// Blocks until SIGTERM/SIGINT or the linger time passes.
void wait_for_signal(int linger_ms) {
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  timespec ts{linger_ms / 1000, (linger_ms % 1000) * 1000000L};
  sigtimedwait(&set, nullptr, &ts);
}

// Whether a reader of either vendor refuses these bytes as they arrive (RTPS pads a payload
// to whole 4-byte words with zeros).
bool refused_by_both(const types::TypeEntry& e, std::vector<std::uint8_t> b) {
  b.resize((b.size() + 3) / 4 * 4, 0);
  for (const auto v : {bus::Vendor::kFastDds, bus::Vendor::kCycloneDds}) {
    void* s = e.create();
    const bool valid = bus::decode(v, e, b.data(), b.size(), s) && e.validate(s, nullptr);
    e.destroy(s);
    if (valid) return false;
  }
  return true;
}

struct AnyWriter {
  virtual ~AnyWriter() = default;
  virtual void write_pattern(int index, int count) = 0;
  virtual int matched() = 0;
};

template <class T>
struct TypedWriter : AnyWriter {
  TypedWriter(bus::Participant& p, const bus::QosProfile& q) : w(p, test::all_types_topic<T>(), q) {}
  void write_pattern(int index, int count) override {
    for (int i = 0; i < count; ++i) {
      T s;
      types::fill_pattern(s, static_cast<std::uint64_t>(index * 1000 + i));
      if (!w.write(s)) std::fprintf(stderr, "peer: write %s failed\n", w.topic().c_str());
    }
  }
  int matched() override { return w.matched_count(); }
  bus::Writer<T> w;
};

}  // namespace

int main(int argc, char** argv) try {
  // Block the stop signals so sigtimedwait receives them.
  sigset_t set;
  sigemptyset(&set);
  sigaddset(&set, SIGTERM);
  sigaddset(&set, SIGINT);
  pthread_sigmask(SIG_BLOCK, &set, nullptr);

  const Args a = parse(argc, argv);
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  auto part = bus::make_participant({bus::parse_vendor(a.dds), a.domain, "peer-" + a.mode}, qos);

  if (a.mode == "write-all") {
    bus::QosProfile q = qos->profile("events");
    std::vector<std::unique_ptr<AnyWriter>> writers;
#define MARC_W(T) writers.push_back(std::make_unique<TypedWriter<T>>(*part, q));
    MARC_FOR_EACH_TYPE(MARC_W)
#undef MARC_W
    for (std::size_t i = 0; i < writers.size(); ++i) writers[i]->write_pattern(static_cast<int>(i), a.count);
    std::printf("written %zu types x %d\n", writers.size(), a.count);
    std::fflush(stdout);
    wait_for_signal(a.linger_ms);
  } else if (a.mode == "alive") {
    bus::Writer<agents::AgentStatus> w(*part, "test/alive", qos->profile("status_liveliness"));
    agents::AgentStatus s;
    s.agent_id("peer");
    s.pid(static_cast<std::uint32_t>(::getpid()));
    if (!w.write(s)) std::fprintf(stderr, "peer: status refused\n");
    std::printf("alive %d\n", static_cast<int>(::getpid()));
    std::fflush(stdout);
    wait_for_signal(a.linger_ms);
  } else if (a.mode == "write-malformed") {
    const types::TypeEntry* type = nullptr;
    for (const auto& t : topics::all()) {
      if (t.name == a.topic) type = types::find_type(t.type);
    }
    if (!type) throw std::runtime_error("write-malformed: " + a.topic + " is not a system topic");
    auto w = part->create_bytes_writer({a.topic, type},
                                       a.profile_given ? qos->profile(a.profile) : qos->profile_for_topic(a.topic));
    const auto until = std::chrono::steady_clock::now() + 10s;
    while (w->matched_count() < 1 && std::chrono::steady_clock::now() < until) {
      std::this_thread::sleep_for(10ms);
    }
    int malformed = 0, valid = 0;
    for (int round = 0; round < a.count; ++round) {
      for (const auto& m : test::make_corpus(*type, static_cast<std::uint64_t>(round) + 1, 8)) {
        if (m.expect == test::Expect::kValid || m.bytes.empty()) continue;  // empty: no sample
        if (a.refused_only && !refused_by_both(*type, m.bytes)) continue;
        if (w->write(m.bytes.data(), m.bytes.size())) ++malformed;
        if (a.period_ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(a.period_ms));
      }
      // One valid sample per round: its fill pattern's seed is the round number + 1000.
      if (a.valid > 0) {
        const auto good = test::valid_bytes(*type, static_cast<std::uint64_t>(round) + 1000);
        if (w->write(good.data(), good.size())) ++valid;
      }
    }
    std::printf("malformed %d valid %d\n", malformed, valid);
    std::fflush(stdout);
    wait_for_signal(a.linger_ms);
  } else if (a.mode == "write-invalid") {
    // The raw writer skips the typed layer's validation: this is a misbehaving remote peer.
    auto raw =
        part->create_writer({"test/invalid", &types::entry_of<sensors::EncoderSample>()}, qos->profile("events"), {});
    for (int i = 0; i < a.count; ++i) {
      sensors::EncoderSample s;
      s.wheel(1);
      s.stamp().step(static_cast<std::uint64_t>(i));
      s.omega(1.0 + i);
      if (i % 2 == 1) {
        switch ((i / 2) % 3) {
          case 0:
            s.omega(std::numeric_limits<double>::quiet_NaN());
            break;
          case 1:
            s.wheel(9);
            break;  // unknown wheel id
          case 2:
            s.omega(std::numeric_limits<double>::infinity());
            break;
        }
      }
      raw->write(&s);
    }
    std::printf("written %d\n", a.count);
    std::fflush(stdout);
    wait_for_signal(a.linger_ms);
  } else if (a.mode == "read-last") {
    // Late joiner: expects exactly the last `count` GpsSamples (steps first..first+count-1).
    bus::Waker waker;
    bus::QosProfile q = qos->profile("events");
    q.depth = q.durability_service_depth = a.count;
    bus::Reader<sensors::GpsSample> r(*part, "test/late", q, {&waker, {}});
    std::vector<std::uint64_t> steps;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(a.linger_ms);
    sensors::GpsSample s;
    while (std::chrono::steady_clock::now() < end && static_cast<int>(steps.size()) < a.count) {
      waker.wait_for(100ms);
      while (r.take(s)) steps.push_back(s.stamp().step());
    }
    // A little longer: more than `count` samples would be a failure too.
    waker.wait_for(300ms);
    while (r.take(s)) steps.push_back(s.stamp().step());
    std::string got;
    for (auto st : steps) got += std::to_string(st) + " ";
    std::printf("got %s\n", got.c_str());
    if (static_cast<int>(steps.size()) != a.count) return 3;
    for (int i = 0; i < a.count; ++i) {
      if (steps[static_cast<std::size_t>(i)] != static_cast<std::uint64_t>(a.first + i)) return 4;
    }
    return 0;
  } else if (a.mode == "wheel") {
    // A control agent's writer of wheel 2 on marc/control/wheel_command (stream_exclusive) with
    // --strength S, every --period-ms; torque S / 1000 says which writer a reader got.
    bus::QosProfile q = qos->profile_for_topic("marc/control/wheel_command");
    q.ownership_strength = a.strength;
    bus::Writer<control::WheelCommand> w(*part, "marc/control/wheel_command", q);
    control::WheelCommand c;
    c.wheel(2);
    c.torque(a.strength / 1000.0);
    c.agent_id("peer");
    std::printf("wheel writer strength %d pid %d\n", a.strength, static_cast<int>(::getpid()));
    std::fflush(stdout);
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(a.linger_ms);
    for (std::uint64_t n = 0; std::chrono::steady_clock::now() < end; ++n) {
      c.stamp().step(n);
      if (!w.write(c)) std::fprintf(stderr, "peer: wheel command refused\n");
      std::this_thread::sleep_for(std::chrono::milliseconds(a.period_ms));
    }
  } else if (a.mode == "stream") {
    bus::QosProfile q = qos->profile("stream");
    q.name = "peer-stream";
    q.reliability = a.reliability == "best_effort" ? bus::Reliability::kBestEffort : bus::Reliability::kReliable;
    q.max_blocking_time = std::chrono::milliseconds(50);
    q.history = bus::HistoryKind::kKeepLast;
    q.depth = a.depth;
    bus::Writer<sensors::GpsSample> w(*part, a.topic, q);
    // --echo-topic: also count what comes back there (a pong peer's answers).
    std::unique_ptr<bus::Reader<sensors::GpsSample>> echo;
    if (!a.echo_topic.empty()) {
      echo = std::make_unique<bus::Reader<sensors::GpsSample>>(*part, a.echo_topic, qos->profile("stream_reliable"));
    }
    int echoed = 0, warm_echoes = 0;
    auto take_echoes = [&] {
      sensors::GpsSample e;
      while (echo && echo->take(e)) ++(e.stamp().step() == 0 ? warm_echoes : echoed);
    };
    const auto match_end = std::chrono::steady_clock::now() + std::chrono::milliseconds(a.linger_ms);
    while (w.matched_count() == 0 && std::chrono::steady_clock::now() < match_end) std::this_thread::sleep_for(10ms);
    if (w.matched_count() == 0) {
      std::fprintf(stderr, "marc_bus_peer: no reader of %s\n", a.topic.c_str());
      return 3;
    }
    std::this_thread::sleep_for(200ms);  // the reader's side of the match too
    // With --echo-topic: a sample of step 0 every 50 ms until one comes back, at most 3 s. The
    // writer's match says nothing of the reader's side: a Cyclone reader that learns of a Fast DDS
    // writer only after its samples were written starts after them (a capture test lost all 40
    // pings so in a clean clone, 2026-12-18). An echo is both sides matched. Its echoes are not
    // counted; without one after 3 s the stream goes on (a Fast DDS reader may take no Cyclone
    // samples: docs/recording.md), the reader having had those 3 s to match.
    if (echo) {
      const auto warm_end = std::chrono::steady_clock::now() + 3s;
      while (warm_echoes == 0 && std::chrono::steady_clock::now() < warm_end) {
        sensors::GpsSample s0;
        (void)w.write(s0);
        std::this_thread::sleep_for(50ms);
        take_echoes();
      }
      std::printf("warm-up echoes %d\n", warm_echoes);
    }
    int published = 0;
    auto next = std::chrono::steady_clock::now();
    for (int i = 1; i <= a.count; ++i) {
      sensors::GpsSample s;
      s.stamp().step(static_cast<std::uint64_t>(i));
      s.stamp().sim_time(0.01 * i);
      s.position({0.1 * i, 0.0, 0.0});
      if (w.write(s)) ++published;
      take_echoes();
      next += std::chrono::milliseconds(a.period_ms);
      std::this_thread::sleep_until(next);
    }
    w.wait_for_acks(std::chrono::seconds(2));
    if (echo) {
      const auto echo_end = std::chrono::steady_clock::now() + 2s;
      while (echoed < published && std::chrono::steady_clock::now() < echo_end) {
        std::this_thread::sleep_for(10ms);
        take_echoes();
      }
      std::printf("echoed %d\n", echoed);
    }
    std::printf("published %d\n", published);
    std::fflush(stdout);
    wait_for_signal(500);
  } else if (a.mode == "relay") {
    // A stage with no work: the floor of one hop of the system's control path.
    const auto q = qos->profile(a.profile);
    std::unique_ptr<bus::Writer<sensors::GpsSample>> w;
    if (!a.echo_topic.empty()) w = std::make_unique<bus::Writer<sensors::GpsSample>>(*part, a.echo_topic, q);
    std::mutex wm;
    const double mark = a.first;
    bus::Reader<sensors::GpsSample> r(*part, a.topic, q, {}, [&](const sensors::GpsSample& s, const bus::SampleInfo&) {
      if (!w) return;
      sensors::GpsSample o = s;
      o.position()[2] = mark;
      std::lock_guard<std::mutex> lk(wm);
      if (!w->write(o)) std::fprintf(stderr, "peer: sample refused\n");
    });
    wait_for_signal(a.linger_ms);
  } else if (a.mode == "pong-listener") {
    // The listener delivery path: each ping is answered on the vendor's listener thread.
    const auto q = qos->profile("stream_reliable");
    bus::Writer<sensors::GpsSample> w(*part, "test/pong", q);
    std::mutex wm;
    bus::Reader<sensors::GpsSample> r(*part, "test/ping", q, {},
                                      [&](const sensors::GpsSample& s, const bus::SampleInfo&) {
                                        std::lock_guard<std::mutex> lk(wm);
                                        if (!w.write(s)) std::fprintf(stderr, "peer: pong refused\n");
                                      });
    wait_for_signal(a.linger_ms);
  } else if (a.mode == "pong") {
    bus::Waker waker;
    const auto q = qos->profile("stream_reliable");
    bus::Writer<sensors::GpsSample> w(*part, "test/pong", q);
    bus::Reader<sensors::GpsSample> r(*part, "test/ping", q, {&waker, {}});
    sigset_t pending;
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(a.linger_ms);
    sensors::GpsSample s;
    while (std::chrono::steady_clock::now() < end) {
      waker.wait_for(50ms);
      while (r.take(s)) {
        if (!w.write(s)) std::fprintf(stderr, "peer: echo refused\n");
      }
      sigpending(&pending);
      if (sigismember(&pending, SIGTERM) || sigismember(&pending, SIGINT)) break;
    }
  } else {
    std::fprintf(stderr, "marc_bus_peer: unknown mode '%s'\n", a.mode.c_str());
    return 2;
  }
  return 0;
} catch (const std::exception& e) {
  std::fprintf(stderr, "marc_bus_peer: %s\n", e.what());
  return 1;
}
