// The bus across processes and vendors: every IDL type in every pairing, late joiners,
// liveliness after kill -9, deadline misses, malformed samples from a misbehaving peer.
// Writer and reader are always in different processes (this test + marc_bus_peer).
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/tool_qos.hpp"
#include "marc/bus/topics.hpp"
#include "support/cdr_corpus.hpp"
#include "support/domains.hpp"
#include "support/process.hpp"
#include "support/topics.hpp"

using namespace marc;
using namespace std::chrono_literals;
using bus::Vendor;

namespace {

struct Pairing {
  Vendor writer;
  Vendor reader;
  int domain_base;
};

std::string name_of(const testing::TestParamInfo<Pairing>& p) {
  auto n = [](Vendor v) { return v == Vendor::kFastDds ? std::string("Fast") : std::string("Cyclone"); };
  return n(p.param.writer) + "To" + n(p.param.reader);
}

const std::vector<Pairing> kPairings = {
    {Vendor::kFastDds, Vendor::kFastDds, 0},
    {Vendor::kCycloneDds, Vendor::kCycloneDds, 1},
    {Vendor::kFastDds, Vendor::kCycloneDds, 2},
    {Vendor::kCycloneDds, Vendor::kFastDds, 3},
};

// Domain ids: each test of this file owns a block of 4 (one per pairing); no other test
// binary uses 100..139.
constexpr int kDomainAllTypes = 100;
constexpr int kDomainLateJoiner = 104;
constexpr int kDomainLiveliness = 108;
constexpr int kDomainInvalid = 112;
constexpr int kDomainDeadline = 116;
constexpr int kDomainListener = 124;
constexpr int kDomainMalformed = 128;  // 128..133: reader vendor x topic

std::shared_ptr<const bus::QosFile> qos() {
  static auto q = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  return q;
}

std::string peer() { return test::bin_dir() + "/marc_bus_peer"; }

std::unique_ptr<bus::Participant> participant(Vendor v, int domain) {
  return bus::make_participant({v, domain, "test"}, qos());
}

class BusPairing : public testing::TestWithParam<Pairing> {};

// ---- every type, every field ---------------------------------------------------------
struct AnyCheck {
  virtual ~AnyCheck() = default;
  virtual void drain() = 0;
  virtual int received() const = 0;
  virtual std::string problems() const = 0;
};

template <class T>
struct TypedCheck : AnyCheck {
  TypedCheck(bus::Participant& p, const bus::QosProfile& q, bus::Waker* w, int index, int count)
      : r(p, test::all_types_topic<T>(), q, {w, {}}), index(index), count(count) {}
  // Samples of different instances (keys) may come in any order (DDS orders per instance):
  // each received sample must equal one not yet matched expected pattern.
  void drain() override {
    if (expected.empty()) {
      for (int i = 0; i < count; ++i) {
        expected.emplace_back();
        types::fill_pattern(expected.back(), static_cast<std::uint64_t>(index * 1000 + i));
      }
      matched.assign(static_cast<std::size_t>(count), false);
    }
    T s;
    while (r.take(s)) {
      bool found = false;
      for (std::size_t i = 0; i < expected.size() && !found; ++i) {
        if (!matched[i] && s == expected[i]) matched[i] = found = true;
      }
      if (!found) {
        bad += std::string(types::Reflect<T>::kTypeName) +
               ": a sample equal to none sent: " + types::to_json(s).dump().substr(0, 400) + "\n";
      }
      ++got;
    }
  }
  int received() const override { return got; }
  std::string problems() const override {
    return bad + (r.stats().rejected ? "rejected: " + r.stats().last_rejection : "");
  }
  bus::Reader<T> r;
  int index, count, got = 0;
  std::vector<T> expected;
  std::vector<bool> matched;
  std::string bad;
};

TEST_P(BusPairing, EveryTypeEveryFieldArrivesIntact) {
  const auto pr = GetParam();
  const int domain = kDomainAllTypes + pr.domain_base;
  constexpr int kCount = 3;
  auto part = participant(pr.reader, domain);
  bus::Waker waker;
  std::vector<std::unique_ptr<AnyCheck>> checks;
  int index = 0;
#define MARC_C(T) \
  checks.push_back(std::make_unique<TypedCheck<T>>(*part, qos()->profile("events"), &waker, index++, kCount));
  MARC_FOR_EACH_TYPE(MARC_C)
#undef MARC_C
  test::Child child({peer(), "write-all", "--dds", std::string(bus::to_string(pr.writer)), "--domain",
                     std::to_string(domain), "--count", std::to_string(kCount)});
  const auto end = std::chrono::steady_clock::now() + 20s;
  auto complete = [&] {
    for (auto& c : checks)
      if (c->received() < kCount) return false;
    return true;
  };
  while (!complete() && std::chrono::steady_clock::now() < end) {
    waker.wait_for(200ms);
    for (auto& c : checks) c->drain();
  }
  std::string problems;
  for (auto& c : checks) {
    EXPECT_EQ(c->received(), kCount) << c->problems();
    problems += c->problems();
  }
  EXPECT_TRUE(problems.empty()) << problems;
  EXPECT_EQ(checks.size(), types::type_registry().size());
  child.signal(SIGTERM);
  EXPECT_EQ(child.wait(10s), 0);
}

// ---- late joiner: the last N samples of a TRANSIENT_LOCAL topic ----------------------
TEST_P(BusPairing, LateJoinerGetsTheLastNSamples) {
  const auto pr = GetParam();
  const int domain = kDomainLateJoiner + pr.domain_base;
  constexpr int kDepth = 5, kWritten = 12;
  auto part = participant(pr.writer, domain);
  bus::QosProfile q = qos()->profile("events");
  q.depth = q.durability_service_depth = kDepth;
  bus::Writer<sensors::GpsSample> w(*part, "test/late", q);
  for (int i = 0; i < kWritten; ++i) {
    sensors::GpsSample s;
    s.stamp().step(static_cast<std::uint64_t>(i));
    s.position({1.0 * i, 2.0, 3.0});
    ASSERT_TRUE(w.write(s));
  }
  // The reader process starts only now, after every sample was written.
  test::Child child({peer(), "read-last", "--dds", std::string(bus::to_string(pr.reader)), "--domain",
                     std::to_string(domain), "--count", std::to_string(kDepth), "--first",
                     std::to_string(kWritten - kDepth), "--linger-ms", "15000"});
  EXPECT_EQ(child.wait(20s), 0) << "the late joiner did not get exactly steps 7..11 (see its output)";
}

// ---- liveliness: kill -9 of the writer process is noticed within lease + 50 ms -------
TEST_P(BusPairing, KilledWriterLosesLivelinessWithinLease) {
  const auto pr = GetParam();
  const int domain = kDomainLiveliness + pr.domain_base;
  auto part = participant(pr.reader, domain);
  const auto profile = qos()->profile("status_liveliness");
  std::mutex m;
  std::vector<std::pair<std::chrono::steady_clock::time_point, bus::Event>> events;
  bus::Waker waker;
  bus::Reader<agents::AgentStatus> r(*part, "test/alive", profile, {&waker, [&](const bus::Event& e) {
                                                                      std::lock_guard<std::mutex> lk(m);
                                                                      events.emplace_back(
                                                                          std::chrono::steady_clock::now(), e);
                                                                    }});
  test::Child child(
      {peer(), "alive", "--dds", std::string(bus::to_string(pr.writer)), "--domain", std::to_string(domain)});
  // Wait for the writer's sample (it is alive and matched).
  agents::AgentStatus s;
  bool got = false;
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (!got && std::chrono::steady_clock::now() < end) {
    waker.wait_for(100ms);
    got = r.take(s);
  }
  ASSERT_TRUE(got) << "no status sample from the peer";
  EXPECT_EQ(s.pid(), static_cast<std::uint32_t>(child.pid()));
  waker.wait_for(300ms);  // let liveliness settle at alive_count 1
  const auto killed = std::chrono::steady_clock::now();
  child.signal(SIGKILL);
  EXPECT_EQ(child.wait(5s), 128 + SIGKILL);
  std::chrono::steady_clock::time_point lost{};
  const auto end2 = killed + 3s;
  while (lost == std::chrono::steady_clock::time_point{} && std::chrono::steady_clock::now() < end2) {
    waker.wait_for(20ms);
    std::lock_guard<std::mutex> lk(m);
    for (const auto& [t, e] : events) {
      if (t >= killed && e.kind == bus::EventKind::kLivelinessChanged && e.current == 0) {
        lost = t;
        break;
      }
    }
  }
  ASSERT_NE(lost, std::chrono::steady_clock::time_point{}) << "liveliness loss never reported";
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(lost - killed).count();
  std::printf(
      "liveliness lost %lld ms after kill -9 (lease %lld ms)\n", static_cast<long long>(ms),
      static_cast<long long>(std::chrono::duration_cast<std::chrono::milliseconds>(profile.liveliness_lease).count()));
  EXPECT_LE(ms, std::chrono::duration_cast<std::chrono::milliseconds>(profile.liveliness_lease).count() + 50);
}

// ---- malformed samples from a misbehaving peer: rejected, counted, never delivered ----
TEST_P(BusPairing, MalformedSamplesAreRejectedAndCounted) {
  const auto pr = GetParam();
  const int domain = kDomainInvalid + pr.domain_base;
  constexpr int kCount = 9;  // even indices valid (5), odd ones NaN / wheel 9 / inf (4)
  auto part = participant(pr.reader, domain);
  bus::Waker waker;
  std::atomic<int> invalid_events{0};
  std::string last_detail;
  std::mutex m;
  bus::Reader<sensors::EncoderSample> r(*part, "test/invalid", qos()->profile("events"),
                                        {&waker, [&](const bus::Event& e) {
                                           if (e.kind == bus::EventKind::kInvalidSample) {
                                             ++invalid_events;
                                             std::lock_guard<std::mutex> lk(m);
                                             last_detail = e.detail;
                                           }
                                         }});
  test::Child child({peer(), "write-invalid", "--dds", std::string(bus::to_string(pr.writer)), "--domain",
                     std::to_string(domain), "--count", std::to_string(kCount)});
  std::vector<sensors::EncoderSample> accepted;
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (r.stats().accepted + r.stats().rejected < kCount && std::chrono::steady_clock::now() < end) {
    waker.wait_for(100ms);
    sensors::EncoderSample s;
    while (r.take(s)) accepted.push_back(s);
  }
  EXPECT_EQ(r.stats().accepted, 5u);
  EXPECT_EQ(r.stats().rejected, 4u);
  EXPECT_EQ(invalid_events.load(), 4);
  for (const auto& s : accepted) {
    EXPECT_EQ(s.stamp().step() % 2, 0u) << "a malformed sample was delivered";
    EXPECT_DOUBLE_EQ(s.omega(), 1.0 + static_cast<double>(s.stamp().step()));
  }
  std::lock_guard<std::mutex> lk(m);
  EXPECT_NE(last_detail.find("field '"), std::string::npos) << last_detail;
  child.signal(SIGTERM);
  child.wait(10s);
}

// The in-listener delivery path: the handler sees exactly the valid samples, in order, on the
// vendor's listener thread (not this one); the malformed ones are counted and never handed over.
TEST_P(BusPairing, ListenerPathDeliversOnlyValidSamples) {
  const auto pr = GetParam();
  const int domain = kDomainListener + pr.domain_base;
  constexpr int kCount = 9;
  auto part = participant(pr.reader, domain);
  bus::Waker done;
  std::mutex m;
  std::vector<std::uint64_t> steps;
  std::vector<double> omegas;
  std::atomic<int> on_test_thread{0};
  const auto test_thread = std::this_thread::get_id();
  bus::Reader<sensors::EncoderSample> r(*part, "test/invalid", qos()->profile("events"), {&done, {}},
                                        [&](const sensors::EncoderSample& s, const bus::SampleInfo& info) {
                                          if (std::this_thread::get_id() == test_thread) ++on_test_thread;
                                          std::lock_guard<std::mutex> lk(m);
                                          steps.push_back(s.stamp().step());
                                          omegas.push_back(s.omega());
                                          EXPECT_TRUE(info.valid_data);
                                        });
  test::Child child({peer(), "write-invalid", "--dds", std::string(bus::to_string(pr.writer)), "--domain",
                     std::to_string(domain), "--count", std::to_string(kCount)});
  // Until every sample is counted and every accepted one has been through the handler: the
  // count comes first, the handler after it on the listener thread (under ctest -j9 a check
  // between the two once saw 4 of the 5 steps).
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (std::chrono::steady_clock::now() < end) {
    const auto st = r.stats();
    bool handled = false;
    {
      std::lock_guard<std::mutex> lk(m);
      handled = steps.size() >= st.accepted;
    }
    if (st.accepted + st.rejected >= kCount && handled) break;
    done.wait_for(100ms);
  }
  EXPECT_EQ(r.stats().accepted, 5u);
  EXPECT_EQ(r.stats().rejected, 4u);
  EXPECT_EQ(on_test_thread.load(), 0);
  std::lock_guard<std::mutex> lk(m);
  EXPECT_EQ(steps, (std::vector<std::uint64_t>{0, 2, 4, 6, 8}));
  for (std::size_t i = 0; i < steps.size() && i < omegas.size(); ++i) {
    EXPECT_DOUBLE_EQ(omegas[i], 1.0 + static_cast<double>(steps[i]));
  }
  child.signal(SIGTERM);
  child.wait(10s);
}

INSTANTIATE_TEST_SUITE_P(AllPairings, BusPairing, testing::ValuesIn(kPairings), name_of);

// ---- undecodable samples over the wire (issue 23 item 1) --------------------------------
// A Fast DDS peer writes raw bytes — the malformed corpus of the topic's type (bool bytes of 7,
// sequence and string lengths past their bounds, truncated and oversized payloads, random
// damage), each round closed by one valid sample — on the system topics whose malformed
// samples ended every Fast DDS reader of them. The reader must survive, hand over exactly the
// samples its vendor's decoder and validation accept (bus::decode predicts which), and count
// every other one: what Cyclone drops before our code sees it included.
struct MalformedCase {
  Vendor reader;
  std::string topic;
  int domain;
};

class MalformedOverTheWire : public testing::TestWithParam<MalformedCase> {};

template <class T>
void expect_survives_and_counts(const MalformedCase& c) {
  constexpr int kRounds = 3;
  const types::TypeEntry& e = types::entry_of<T>();
  // What the peer writes, and what a reader of this vendor must accept of it.
  int sent = 0, written = 0, expect_accepted = 0;
  for (int round = 0; round < kRounds; ++round) {
    for (const auto& m : test::make_corpus(e, static_cast<std::uint64_t>(round) + 1, 8)) {
      if (m.expect == test::Expect::kValid) continue;
      // A DATA submessage with an empty payload is no sample: Fast DDS drops it unseen (or,
      // on a keyed topic, hands it to deserialize), Cyclone calls the datagram malformed.
      if (m.bytes.empty()) continue;  // (the peer does not send it)
      if (c.reader == Vendor::kCycloneDds && m.cyclone_drops_silently) continue;
      ++sent;
      // Fast DDS's reader history may hold payloads of at most the type's maximum serialized
      // size; it then drops a larger one unseen, logging an error (seen for FaultVector, not
      // for Reference or AgentStatus; docs/bus.md): not delivered, and not countable by us.
      if (c.reader == Vendor::kFastDds && (m.bytes.size() + 3) / 4 * 4 > T::getMaxCdrSerializedSize() + 8) {
        continue;
      }
      ++written;
      // RTPS carries a DATA submessage in whole 4-byte words: a payload arrives padded (with
      // zeros) to a multiple of 4, and XCDR1 has no field that says how much was padding.
      std::vector<std::uint8_t> wire = m.bytes;
      wire.resize((wire.size() + 3) / 4 * 4, 0);
      T s;
      if (bus::decode(c.reader, e, wire.data(), wire.size(), &s) && types::validate(s)) {
        ++expect_accepted;
      }
    }
    ++sent;  // the round's valid sample
    ++written;
    ++expect_accepted;
  }
  auto part = participant(c.reader, c.domain);
  bus::Waker waker;
  std::atomic<int> undecodable_events{0};
  std::mutex m;
  std::vector<T> valid;
  // Best effort, paced, taken on the listener: each datagram stands alone (a reliable stream
  // from this writer stalls at the first payload the reader's vendor cannot store, and the
  // later samples never come: docs/bus.md, "Undecodable samples").
  bus::Reader<T> r(*part, c.topic, qos()->profile("stream"),
                   {&waker,
                    [&](const bus::Event& ev) {
                      if (ev.kind == bus::EventKind::kInvalidSample && ev.detail.rfind("undecodable: ", 0) == 0) {
                        ++undecodable_events;
                      }
                    }},
                   [&](const T& s, const bus::SampleInfo&) {
                     std::lock_guard<std::mutex> lk(m);
                     valid.push_back(s);
                   });
  test::Child child({peer(), "write-malformed", "--dds", "fastdds", "--domain", std::to_string(c.domain), "--topic",
                     c.topic, "--count", std::to_string(kRounds), "--profile", "stream", "--period-ms", "5"});
  const auto end = std::chrono::steady_clock::now() + 30s;
  while (std::chrono::steady_clock::now() < end) {
    const auto st = r.stats();
    if (static_cast<int>(st.accepted + st.rejected) >= written) break;
    waker.wait_for(100ms);
  }
  std::this_thread::sleep_for(300ms);  // nothing more may come
  std::lock_guard<std::mutex> lk(m);
  const auto st = r.stats();
  std::printf(
      "%s reader on %s: sent %d, countable %d, accepted %llu (expected %d), rejected %llu "
      "of which undecodable %llu; last: %s\n",
      std::string(bus::to_string(c.reader)).c_str(), c.topic.c_str(), sent, written,
      static_cast<unsigned long long>(st.accepted), expect_accepted, static_cast<unsigned long long>(st.rejected),
      static_cast<unsigned long long>(st.undecodable), st.last_rejection.c_str());
  EXPECT_EQ(static_cast<int>(st.accepted), expect_accepted);
  // Every sample is delivered or counted, but for the oversized ones Fast DDS may drop first.
  EXPECT_GE(static_cast<int>(st.accepted + st.rejected), written) << "a sample went uncounted";
  EXPECT_LE(static_cast<int>(st.accepted + st.rejected), sent) << "a sample was counted twice";
  EXPECT_GT(st.undecodable, 0u);
  EXPECT_EQ(undecodable_events.load(), static_cast<int>(st.undecodable));
  EXPECT_EQ(r.rejected(), st.rejected);  // the count-only path the agents' status uses
  // Each round's valid sample came through, in order, equal to what was written.
  int found = 0;
  for (int round = 0; round < kRounds; ++round) {
    T want;
    types::fill_pattern(want, static_cast<std::uint64_t>(round) + 1000);
    for (const auto& s : valid) found += s == want ? 1 : 0;
  }
  EXPECT_EQ(found, kRounds);
  child.signal(SIGTERM);
  EXPECT_EQ(child.wait(10s), 0);
}

TEST_P(MalformedOverTheWire, TheReaderSurvivesDeliversOnlyWhatDecodesAndCountsTheRest) {
  const auto c = GetParam();
  if (c.topic == topics::kReference.name) {
    expect_survives_and_counts<estimation::Reference>(c);
  } else if (c.topic == topics::kFaultVector.name) {
    expect_survives_and_counts<monitor::FaultVector>(c);
  } else {
    expect_survives_and_counts<agents::AgentStatus>(c);
  }
}

INSTANTIATE_TEST_SUITE_P(
    SystemTopics, MalformedOverTheWire,
    testing::Values(MalformedCase{Vendor::kFastDds, std::string(topics::kReference.name), kDomainMalformed},
                    MalformedCase{Vendor::kCycloneDds, std::string(topics::kReference.name), kDomainMalformed + 1},
                    MalformedCase{Vendor::kFastDds, std::string(topics::kFaultVector.name), kDomainMalformed + 2},
                    MalformedCase{Vendor::kCycloneDds, std::string(topics::kFaultVector.name), kDomainMalformed + 3},
                    MalformedCase{Vendor::kFastDds, std::string(topics::kAgentStatus.name), kDomainMalformed + 4},
                    MalformedCase{Vendor::kCycloneDds, std::string(topics::kAgentStatus.name), kDomainMalformed + 5}),
    [](const testing::TestParamInfo<MalformedCase>& p) {
      std::string leaf = p.param.topic.substr(p.param.topic.rfind('/') + 1);
      leaf.erase(std::remove(leaf.begin(), leaf.end(), '_'), leaf.end());
      return (p.param.reader == Vendor::kFastDds ? std::string("FastReader") : std::string("CycloneReader")) + "_" +
             leaf;
    });

// ---- deadline: a silent stream is reported ------------------------------------------
class BusVendor : public testing::TestWithParam<Vendor> {};

TEST_P(BusVendor, DeadlineMissIsReported) {
  const Vendor v = GetParam();
  const int domain = kDomainDeadline + (v == Vendor::kFastDds ? 0 : 1);
  auto pw = participant(v, domain);
  auto pr = participant(v, domain);
  bus::QosProfile q = qos()->profile("stream");  // deadline 30 ms
  q.reliability = bus::Reliability::kReliable;
  std::atomic<int> missed{0};
  bus::Waker waker;
  bus::Reader<sensors::GpsSample> r(*pr, "test/deadline", q, {&waker, [&](const bus::Event& e) {
                                                                if (e.kind == bus::EventKind::kRequestedDeadlineMissed)
                                                                  ++missed;
                                                              }});
  bus::Writer<sensors::GpsSample> w(*pw, "test/deadline", q);
  const auto end = std::chrono::steady_clock::now() + 15s;
  while (r.matched_count() == 0 && std::chrono::steady_clock::now() < end) waker.wait_for(50ms);
  ASSERT_GT(r.matched_count(), 0);
  sensors::GpsSample s;
  for (int i = 0; i < 20; ++i) {  // 10 ms period: within the 30 ms deadline
    s.stamp().step(static_cast<std::uint64_t>(i));
    ASSERT_TRUE(w.write(s));
    waker.wait_for(10ms);
    while (r.take(s)) {
    }
  }
  const int before = missed.load();
  const auto silent = std::chrono::steady_clock::now();
  while (missed.load() == before && std::chrono::steady_clock::now() - silent < 2s) waker.wait_for(20ms);
  const auto ms =
      std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - silent).count();
  EXPECT_GT(missed.load(), before) << "no deadline miss reported after the writer went silent";
  EXPECT_LE(ms, 200) << "deadline miss reported late";
  std::printf("deadline miss reported %lld ms after the last sample (deadline 30 ms)\n", static_cast<long long>(ms));
}

// ---- a tool's reader of an EXCLUSIVE topic follows the owner's death as the system does ----
// Two control agents' writers of wheel 2 (strength 100 and 50, in their own processes); the
// strong one is killed with SIGKILL. A reader with tool_qos and the deadline the writers offer
// (marc topic echo, marc record) gets the weak one's commands within about a deadline; one
// without a deadline (the tools before, issue 23 §6) is measured beside it: on Fast DDS it kept
// the dead owner until the participant lease ended (~3 s).
TEST_P(BusVendor, AToolReaderOfAnExclusiveTopicGetsTheNextWriterSoonAfterTheOwnerIsKilled) {
  const Vendor v = GetParam();
  const auto lease = test::lease_domain();
  const std::string dds(bus::to_string(v)), dom = std::to_string(lease.id());
  const std::string topic = "marc/control/wheel_command";
  test::Child strong({peer(), "wheel", "--dds", dds, "--domain", dom, "--strength", "100", "--linger-ms", "30000"},
                     (std::filesystem::temp_directory_path() / "wheel_strong.out").string());
  test::Child weak({peer(), "wheel", "--dds", dds, "--domain", dom, "--strength", "50", "--linger-ms", "30000"},
                   (std::filesystem::temp_directory_path() / "wheel_weak.out").string());
  auto p = participant(v, lease.id());
  bus::Offered offered;
  const auto found = std::chrono::steady_clock::now() + 20s;
  while (offered.writers < 2 && std::chrono::steady_clock::now() < found) {
    std::this_thread::sleep_for(50ms);
    offered = bus::weakest_offered(p->discovered_endpoints(), topic);
  }
  ASSERT_EQ(offered.writers, 2);
  ASSERT_EQ(offered.deadline, qos()->profile_for_topic(topic).deadline);  // 30 ms, both offer it
  bus::Waker waker;
  bus::Reader<control::WheelCommand> tool(
      *p, topic, bus::tool_qos(*qos(), topic, offered.reliability, offered.durability, offered.deadline), {&waker, {}});
  bus::Reader<control::WheelCommand> old(
      *p, topic, bus::tool_qos(*qos(), topic, offered.reliability, offered.durability, bus::kInfinite), {&waker, {}});
  // Both readers get the owner's commands (torque 0.1) first.
  control::WheelCommand c;
  bool tool_owner = false, old_owner = false;
  const auto owned = std::chrono::steady_clock::now() + 20s;
  while (!(tool_owner && old_owner) && std::chrono::steady_clock::now() < owned) {
    waker.wait_for(20ms);
    while (tool.take(c)) tool_owner = tool_owner || c.torque() == 0.1;
    while (old.take(c)) old_owner = old_owner || c.torque() == 0.1;
  }
  ASSERT_TRUE(tool_owner && old_owner);
  strong.signal(SIGKILL);
  const auto killed = std::chrono::steady_clock::now();
  EXPECT_EQ(strong.wait(5s), 128 + SIGKILL);
  std::optional<long long> tool_ms, old_ms;
  while ((!tool_ms || !old_ms) && std::chrono::steady_clock::now() - killed < 6s) {
    waker.wait_for(10ms);
    const auto ms =
        std::chrono::duration_cast<std::chrono::milliseconds>(std::chrono::steady_clock::now() - killed).count();
    while (tool.take(c)) {
      if (c.torque() == 0.05 && !tool_ms) tool_ms = ms;
    }
    while (old.take(c)) {
      if (c.torque() == 0.05 && !old_ms) old_ms = ms;
    }
  }
  ASSERT_TRUE(tool_ms.has_value()) << "the tool's reader never got the next writer";
  EXPECT_LE(*tool_ms, 1000);
  std::printf("after kill -9 of the owner: next writer at the tool's reader %lld ms, without a deadline %s ms\n",
              *tool_ms, old_ms ? std::to_string(*old_ms).c_str() : "> 6000");
  weak.signal(SIGTERM);
  weak.wait(5s);
}

INSTANTIATE_TEST_SUITE_P(BothVendors, BusVendor, testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                         [](const testing::TestParamInfo<Vendor>& p) {
                           return p.param == Vendor::kFastDds ? "Fast" : "Cyclone";
                         });

}  // namespace
