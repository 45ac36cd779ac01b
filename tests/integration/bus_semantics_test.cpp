// The bus's QoS semantics in one process, the same cases against Fast DDS, Cyclone DDS and the
// in-memory backend: so the fake the unit tests run Apps on cannot drift from the vendors.
// (What needs processes — kill -9, a peer of the other vendor — stays in bus_interop_test.)
// Domain ids come from test::lease_domain().
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <functional>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/memory.hpp"
#include "support/domains.hpp"
#include "support/topics.hpp"

using namespace marc;
using namespace std::chrono_literals;
using bus::Vendor;

namespace {

std::shared_ptr<const bus::QosFile> qos() {
  static auto q = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  return q;
}

// Waits (bounded) until `done` holds, waking on `w` or every 20 ms.
bool eventually(bus::Waker& w, const std::function<bool()>& done, std::chrono::milliseconds limit = 10s) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (!done()) {
    if (std::chrono::steady_clock::now() >= end) return false;
    w.wait_for(20ms);
  }
  return true;
}

struct Events {
  std::mutex m;
  std::vector<bus::Event> seen;
  bus::EventHandler handler() {
    return [this](const bus::Event& e) {
      std::lock_guard<std::mutex> lk(m);
      seen.push_back(e);
    };
  }
  int count(bus::EventKind k, std::function<bool(const bus::Event&)> also = {}) {
    std::lock_guard<std::mutex> lk(m);
    return static_cast<int>(std::count_if(seen.begin(), seen.end(),
                                          [&](const bus::Event& e) { return e.kind == k && (!also || also(e)); }));
  }
};

class BusSemantics : public testing::TestWithParam<Vendor> {
 protected:
  std::unique_ptr<bus::Participant> participant(const std::string& name) {
    return bus::make_participant({GetParam(), domain_.id(), name}, qos());
  }
  test::DomainLease domain_ = test::lease_domain();
};

std::string vendor_name(const testing::TestParamInfo<Vendor>& p) {
  switch (p.param) {
    case Vendor::kFastDds:
      return "Fast";
    case Vendor::kCycloneDds:
      return "Cyclone";
    case Vendor::kMemory:
      return "Memory";
  }
  return "?";
}

control::WheelCommand command(int wheel, std::uint64_t step) {
  control::WheelCommand c;
  c.wheel(static_cast<std::uint8_t>(wheel));
  c.stamp().step(step);
  c.torque(0.01 * static_cast<double>(step % 100));
  return c;
}

// ---- every type, every field ------------------------------------------------------------
struct AnyCheck {
  virtual ~AnyCheck() = default;
  virtual void write() = 0;
  virtual void drain() = 0;
  virtual bool complete() const = 0;
  virtual std::string problems() const = 0;
};

template <class T>
struct TypedCheck : AnyCheck {
  TypedCheck(bus::Participant& wp, bus::Participant& rp, bus::Waker* waker, int index)
      : w(wp, test::all_types_topic<T>(), qos()->profile("events")),
        r(rp, test::all_types_topic<T>(), qos()->profile("events"), {waker, {}}) {
    for (int i = 0; i < kCount; ++i) {
      expected.emplace_back();
      types::fill_pattern(expected.back(), static_cast<std::uint64_t>(index * 1000 + i));
    }
  }
  void write() override {
    for (const auto& s : expected) {
      if (!w.write(s)) bad += std::string(types::Reflect<T>::kTypeName) + ": write refused\n";
    }
  }
  // Instances (keys) may interleave: each sample must equal one expected, none twice.
  void drain() override {
    T s;
    while (r.take(s)) {
      auto it = std::find(expected.begin(), expected.end(), s);
      if (it == expected.end() || got_index[static_cast<std::size_t>(it - expected.begin())]) {
        bad += std::string(types::Reflect<T>::kTypeName) + ": unexpected " + types::to_json(s).dump().substr(0, 200) +
               "\n";
      } else {
        got_index[static_cast<std::size_t>(it - expected.begin())] = true;
      }
    }
  }
  bool complete() const override {
    return std::all_of(got_index.begin(), got_index.end(), [](bool b) { return b; });
  }
  std::string problems() const override { return bad; }
  static constexpr int kCount = 3;
  bus::Writer<T> w;
  bus::Reader<T> r;
  std::vector<T> expected;
  std::vector<bool> got_index = std::vector<bool>(kCount, false);
  std::string bad;
};

TEST_P(BusSemantics, EveryTypeEveryFieldArrivesIntact) {
  auto wp = participant("writer");
  auto rp = participant("reader");
  bus::Waker waker;
  std::vector<std::unique_ptr<AnyCheck>> checks;
  int index = 0;
#define MARC_C(T) checks.push_back(std::make_unique<TypedCheck<T>>(*wp, *rp, &waker, index++));
  MARC_FOR_EACH_TYPE(MARC_C)
#undef MARC_C
  ASSERT_EQ(checks.size(), types::type_registry().size());
  for (auto& c : checks) c->write();  // TRANSIENT_LOCAL, depth 64: matched or not yet, all arrive
  const bool all = eventually(waker, [&] {
    bool done = true;
    for (auto& c : checks) {
      c->drain();
      done = done && c->complete();
    }
    return done;
  });
  std::string problems;
  for (auto& c : checks) problems += c->problems();
  EXPECT_TRUE(all) << "not every sample of every type arrived";
  EXPECT_TRUE(problems.empty()) << problems;
}

// ---- TRANSIENT_LOCAL: a late joiner gets the writer's last N ----------------------------
TEST_P(BusSemantics, LateJoinerGetsTheLastNSamplesInOrder) {
  constexpr int kDepth = 5, kWritten = 12;
  auto wp = participant("writer");
  bus::QosProfile q = qos()->profile("events");
  q.depth = q.durability_service_depth = kDepth;
  bus::Writer<sensors::GpsSample> w(*wp, "test/late", q);
  for (int i = 0; i < kWritten; ++i) {
    sensors::GpsSample s;
    s.stamp().step(static_cast<std::uint64_t>(i));
    ASSERT_TRUE(w.write(s));
  }
  auto rp = participant("reader");
  bus::Waker waker;
  bus::Reader<sensors::GpsSample> r(*rp, "test/late", q, {&waker, {}});
  std::vector<std::uint64_t> steps;
  eventually(waker, [&] {
    sensors::GpsSample s;
    while (r.take(s)) steps.push_back(s.stamp().step());
    return steps.size() >= kDepth;
  });
  waker.wait_for(100ms);  // nothing more may come
  sensors::GpsSample s;
  while (r.take(s)) steps.push_back(s.stamp().step());
  EXPECT_EQ(steps, (std::vector<std::uint64_t>{7, 8, 9, 10, 11}));
}

// ---- KEEP_LAST depth counts per instance ------------------------------------------------
TEST_P(BusSemantics, KeepLastKeepsTheNewestDepthSamplesOfEachInstance) {
  auto wp = participant("writer");
  auto rp = participant("reader");
  bus::QosProfile wq = qos()->profile("events");
  wq.durability = bus::Durability::kVolatile;
  bus::QosProfile rq = wq;
  rq.depth = 2;
  bus::Waker waker;
  bus::Reader<control::WheelCommand> r(*rp, "test/keep_last", rq, {&waker, {}});
  bus::Writer<control::WheelCommand> w(*wp, "test/keep_last", wq);
  ASSERT_TRUE(eventually(waker, [&] { return w.matched_count() == 1 && r.matched_count() == 1; }));
  for (std::uint64_t step = 1; step <= 5; ++step) {
    for (int wheel = 1; wheel <= 2; ++wheel) ASSERT_TRUE(w.write(command(wheel, step)));
  }
  ASSERT_TRUE(w.wait_for_acks(5s));
  waker.wait_for(100ms);
  std::vector<std::pair<int, std::uint64_t>> got;
  control::WheelCommand c;
  while (r.take(c)) got.emplace_back(c.wheel(), c.stamp().step());
  std::sort(got.begin(), got.end());
  EXPECT_EQ(got, (std::vector<std::pair<int, std::uint64_t>>{{1, 4}, {1, 5}, {2, 4}, {2, 5}}));
}

// ---- EXCLUSIVE ownership: the strongest writer of an instance, then the next ------------
TEST_P(BusSemantics, ExclusiveOwnershipDeliversTheStrongestWriterThenHandsOver) {
  auto strong_p = participant("strong");
  auto weak_p = participant("weak");
  auto rp = participant("reader");
  bus::QosProfile q = qos()->profile("events");
  q.durability = bus::Durability::kVolatile;
  q.ownership = bus::Ownership::kExclusive;
  bus::QosProfile strong_q = q, weak_q = q;
  strong_q.ownership_strength = 20;
  weak_q.ownership_strength = 10;
  bus::Waker waker;
  bus::Reader<control::WheelCommand> r(*rp, "test/owned", q, {&waker, {}});
  auto strong = std::make_unique<bus::Writer<control::WheelCommand>>(*strong_p, "test/owned", strong_q);
  bus::Writer<control::WheelCommand> weak(*weak_p, "test/owned", weak_q);
  ASSERT_TRUE(eventually(waker, [&] { return r.matched_count() == 2; }));
  std::vector<std::uint64_t> got;
  auto drain = [&] {
    control::WheelCommand c;
    while (r.take(c)) got.push_back(c.stamp().step());
  };
  // Both write wheel 1 in turn: the strong one's steps are even, the weak one's odd.
  for (std::uint64_t i = 0; i < 10; ++i) {
    ASSERT_TRUE(strong->write(command(1, 2 * i)));
    ASSERT_TRUE(weak.write(command(1, 2 * i + 1)));
  }
  ASSERT_TRUE(strong->wait_for_acks(5s));
  ASSERT_TRUE(weak.wait_for_acks(5s));
  eventually(
      waker,
      [&] {
        drain();
        return got.size() >= 10;
      },
      3s);
  waker.wait_for(100ms);
  drain();
  // DDS lets the weak writer own the instance until the reader has seen the strong one.
  std::size_t first_strong = 0;
  while (first_strong < got.size() && got[first_strong] % 2 == 1) ++first_strong;
  ASSERT_LT(first_strong, got.size()) << "no sample of the strong writer";
  for (std::size_t i = first_strong; i < got.size(); ++i) {
    EXPECT_EQ(got[i] % 2, 0u) << "a weak writer's sample (step " << got[i]
                              << ") after the strong writer owned the instance";
  }
  got.clear();
  strong.reset();  // the owner leaves: the instance passes to the weak writer
  ASSERT_TRUE(eventually(waker, [&] { return r.matched_count() == 1; }));
  for (std::uint64_t i = 100; i < 105; ++i) ASSERT_TRUE(weak.write(command(1, i)));
  ASSERT_TRUE(eventually(waker, [&] {
    drain();
    return got.size() >= 5;
  }));
  EXPECT_EQ(got, (std::vector<std::uint64_t>{100, 101, 102, 103, 104}));
}

// ---- matched events, discovery, dispose ---------------------------------------------------
TEST_P(BusSemantics, MatchDiscoveryAndDisposeAreReported) {
  auto wp = participant("the_writer");
  auto rp = participant("the_reader");
  Events ev;
  bus::Waker waker;
  bus::QosProfile q = qos()->profile("events");
  bus::Reader<control::WheelCommand> r(*rp, "test/events", q, {&waker, ev.handler()});
  auto w = std::make_unique<bus::Writer<control::WheelCommand>>(*wp, "test/events", q);
  ASSERT_TRUE(eventually(waker, [&] {
    return ev.count(bus::EventKind::kSubscriptionMatched,
                    [](const bus::Event& e) { return e.current == 1 && e.change == 1; }) == 1;
  }));
  ASSERT_TRUE(eventually(waker, [&] {
    for (const auto& e : rp->discovered_endpoints()) {
      if (e.is_writer && e.topic == "test/events" && e.participant_name == "the_writer" &&
          e.type == "marc::control::WheelCommand" && e.reliability == bus::Reliability::kReliable &&
          e.durability == bus::Durability::kTransientLocal) {
        return true;
      }
    }
    return false;
  })) << "the reader's participant never discovered the writer with its name, type and QoS";

  ASSERT_TRUE(w->write(command(3, 1)));
  ASSERT_TRUE(w->dispose(command(3, 1)));
  std::vector<bus::InstanceState> states;
  bool got_data = false;
  ASSERT_TRUE(eventually(waker, [&] {
    control::WheelCommand c;
    bus::SampleInfo info;
    // The instance state rides on the sample taken: Cyclone DDS marks the not-yet-taken data
    // sample DISPOSED, Fast DDS and the memory bus add a sample without data.
    while (r.take(c, &info)) {
      states.push_back(info.instance_state);
      if (info.valid_data) got_data = true;
    }
    return std::find(states.begin(), states.end(), bus::InstanceState::kDisposed) != states.end();
  })) << "the dispose never reached the reader";
  EXPECT_TRUE(got_data);

  w.reset();
  EXPECT_TRUE(eventually(waker, [&] {
    return ev.count(bus::EventKind::kSubscriptionMatched,
                    [](const bus::Event& e) { return e.current == 0 && e.change == -1; }) == 1;
  })) << "no unmatch when the writer was deleted";
  EXPECT_EQ(r.matched_count(), 0);
}

// ---- incompatible QoS: reported, and no sample crosses -----------------------------------
TEST_P(BusSemantics, IncompatibleQosIsReportedAndNothingIsDelivered) {
  auto wp = participant("writer");
  auto rp = participant("reader");
  Events rev, wev;
  bus::Waker waker;
  bus::QosProfile reliable = qos()->profile("events");
  reliable.durability = bus::Durability::kVolatile;
  bus::QosProfile best_effort = reliable;
  best_effort.reliability = bus::Reliability::kBestEffort;
  bus::Reader<control::WheelCommand> r(*rp, "test/incompatible", reliable, {&waker, rev.handler()});
  bus::Writer<control::WheelCommand> w(*wp, "test/incompatible", best_effort, wev.handler());
  EXPECT_TRUE(eventually(waker, [&] {
    return rev.count(bus::EventKind::kIncompatibleQos) >= 1 && wev.count(bus::EventKind::kIncompatibleQos) >= 1;
  })) << "incompatible reliability not reported on both sides";
  ASSERT_TRUE(w.write(command(1, 1)));
  waker.wait_for(200ms);
  control::WheelCommand c;
  EXPECT_FALSE(r.take(c));
  EXPECT_EQ(r.matched_count(), 0);
  EXPECT_EQ(w.matched_count(), 0);
}

// ---- a malformed payload: counted, never delivered; the valid one after it is -----------
TEST_P(BusSemantics, AMalformedPayloadIsCountedAndTheNextValidOneDelivered) {
  if (GetParam() == Vendor::kCycloneDds) {
    GTEST_SKIP() << "Cyclone DDS encodes what it sends: no raw CDR writer (bus_interop_test "
                    "sends malformed samples to Cyclone readers from a Fast DDS peer)";
  }
  auto wp = participant("attacker");  // Fast DDS: a bytes writer needs a participant of its own
  auto rp = participant("reader");
  Events ev;
  bus::Waker waker;
  // Best effort: a Fast DDS reader that drops an undecodable reliable sample never acks it, and
  // the writer's stream stalls there (docs/attacks.md); the memory bus has no such stall.
  bus::QosProfile q = qos()->profile("stream");
  q.deadline = bus::kInfinite;
  bus::Reader<sensors::GpsSample> r(*rp, "test/malformed", q, {&waker, ev.handler()});
  auto bw = wp->create_bytes_writer({"test/malformed", &types::entry_of<sensors::GpsSample>()}, q);
  ASSERT_TRUE(eventually(waker, [&] { return bw->matched_count() == 1 && r.matched_count() == 1; }));
  std::vector<std::uint8_t> good;
  sensors::GpsSample valid;
  valid.stamp().step(7);
  ASSERT_TRUE(types::entry_of<sensors::GpsSample>().serialize(&valid, good));
  const std::vector<std::uint8_t> truncated(good.begin(), good.begin() + 6);
  ASSERT_TRUE(bw->write(truncated.data(), truncated.size()));
  // Taken before the valid one comes, as a listener-path reader does per sample: Fast DDS 2.9.1
  // also loses a valid sample that sits behind an undecodable one at the same take (found here,
  // in one process: the valid sample never came; docs/attacks.md).
  sensors::GpsSample c;
  ASSERT_TRUE(eventually(waker, [&] { return r.take(c) || r.stats().undecodable == 1; }));
  ASSERT_TRUE(bw->write(good.data(), good.size()));
  bool got = false;
  ASSERT_TRUE(eventually(waker, [&] { return got = got || r.take(c); }));
  EXPECT_EQ(c.stamp().step(), 7u);
  EXPECT_EQ(r.stats().undecodable, 1u);
  EXPECT_EQ(ev.count(bus::EventKind::kInvalidSample), 1);
}

INSTANTIATE_TEST_SUITE_P(ThreeBackends, BusSemantics,
                         testing::Values(Vendor::kFastDds, Vendor::kCycloneDds, Vendor::kMemory), vendor_name);

}  // namespace
