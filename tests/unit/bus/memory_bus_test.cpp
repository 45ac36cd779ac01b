// The in-memory backend's own behaviour: what a test does to peers (kill, stall, loss), the
// synchronous delivery without re-entry, and a write + take that allocate nothing. The QoS
// cases it shares with the vendors run in tests/integration/bus_semantics_test.cpp.
#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/memory.hpp"
#include "support/alloc_counter.hpp"
#include "support/memory_bus.hpp"

using namespace marc;

namespace {

std::shared_ptr<const bus::QosFile> qos() { return test::shipped_qos(); }
std::unique_ptr<bus::Participant> participant(int domain, const std::string& name) {
  return test::memory_participant(domain, name);
}

struct Recorder {
  std::vector<bus::Event> events;
  bus::EventHandler handler() {
    return [this](const bus::Event& e) { events.push_back(e); };
  }
  std::vector<bus::Event> of(bus::EventKind k) const {
    std::vector<bus::Event> out;
    for (const auto& e : events) {
      if (e.kind == k) out.push_back(e);
    }
    return out;
  }
};

agents::AgentStatus status(const std::string& id, std::uint64_t step) {
  agents::AgentStatus s;
  s.agent_id(id);
  s.stamp().step(step);
  return s;
}

TEST(MemoryBus, AKilledParticipantLosesLivelinessThenUnmatchesAndItsInstancesHaveNoWriters) {
  auto agent = participant(1, "agent");
  auto planner = participant(1, "planner");
  EXPECT_EQ(bus::memory::participant_count(1), 2u);
  Recorder rec;
  bus::Waker waker;
  bus::Reader<agents::AgentStatus> r(*planner, "test/status", qos()->profile("status_liveliness"),
                                     {&waker, rec.handler()});
  bus::Writer<agents::AgentStatus> w(*agent, "test/status", qos()->profile("status_liveliness"));
  ASSERT_EQ(r.matched_count(), 1);  // synchronous: matched when the constructor returned
  ASSERT_TRUE(w.write(status("control.1", 1)));
  agents::AgentStatus s;
  ASSERT_TRUE(r.take(s));
  EXPECT_EQ(s.agent_id(), "control.1");

  bus::memory::kill(*agent);
  const auto live = rec.of(bus::EventKind::kLivelinessChanged);
  ASSERT_EQ(live.size(), 2u);  // alive at the match, lost at the kill
  EXPECT_EQ(live[1].current, 0);
  EXPECT_EQ(live[1].change, -1);
  const auto matched = rec.of(bus::EventKind::kSubscriptionMatched);
  ASSERT_EQ(matched.size(), 2u);
  EXPECT_EQ(matched[1].current, 0);
  EXPECT_EQ(matched[1].remote, w.guid());
  // The liveliness loss comes before the unmatch, as a lease expiring does.
  const auto pos = [&](bus::EventKind k, int change) {
    for (std::size_t i = 0; i < rec.events.size(); ++i) {
      if (rec.events[i].kind == k && rec.events[i].change == change) return i;
    }
    return rec.events.size();
  };
  EXPECT_LT(pos(bus::EventKind::kLivelinessChanged, -1), pos(bus::EventKind::kSubscriptionMatched, -1));
  bus::SampleInfo info;
  ASSERT_TRUE(r.take(s, &info));
  EXPECT_FALSE(info.valid_data);
  EXPECT_EQ(info.instance_state, bus::InstanceState::kNoWriters);
  // The killed process's writer does nothing any more.
  EXPECT_FALSE(w.write(status("control.1", 2)));
  EXPECT_FALSE(r.take(s));
  EXPECT_EQ(w.matched_count(), 0);
}

TEST(MemoryBus, AStalledWriterLosesLivelinessWritesNothingAndIsAliveAgainWhenResumed) {
  auto agent = participant(2, "agent");
  auto planner = participant(2, "planner");
  Recorder rr, wr;
  bus::Reader<agents::AgentStatus> r(*planner, "test/status", qos()->profile("status_liveliness"),
                                     {nullptr, rr.handler()});
  bus::Writer<agents::AgentStatus> w(*agent, "test/status", qos()->profile("status_liveliness"), wr.handler());
  bus::memory::stall(*agent);
  ASSERT_EQ(rr.of(bus::EventKind::kLivelinessChanged).size(), 2u);
  EXPECT_EQ(rr.of(bus::EventKind::kLivelinessChanged).back().current, 0);
  EXPECT_EQ(rr.of(bus::EventKind::kLivelinessChanged).back().not_alive, 1);
  EXPECT_EQ(wr.of(bus::EventKind::kLivelinessLost).size(), 1u);
  EXPECT_EQ(r.matched_count(), 1);  // still matched: the process is only stopped
  EXPECT_FALSE(w.write(status("control.2", 4)));
  w.assert_liveliness();  // what marc::bus's asserter thread does every 25 ms: ignored
  EXPECT_EQ(rr.of(bus::EventKind::kLivelinessChanged).size(), 2u);
  bus::memory::resume(*agent);
  ASSERT_EQ(rr.of(bus::EventKind::kLivelinessChanged).size(), 3u);
  ASSERT_TRUE(w.write(status("control.2", 5)));
  EXPECT_EQ(rr.of(bus::EventKind::kLivelinessChanged).back().current, 1);
  agents::AgentStatus s;
  ASSERT_TRUE(r.take(s));
  EXPECT_EQ(s.stamp().step(), 5u);
}

TEST(MemoryBus, LossDropsThatFractionOfBestEffortSamplesOnlyAndIsDeterministic) {
  auto a = participant(3, "a");
  bus::QosProfile be = qos()->profile("stream");
  be.deadline = bus::kInfinite;
  be.history = bus::HistoryKind::kKeepAll;
  bus::QosProfile rel = be;
  rel.reliability = bus::Reliability::kReliable;
  bus::Reader<control::WheelCommand> rbe(*a, "test/lossy", be);
  bus::Reader<control::WheelCommand> rrel(*a, "test/lossy_rel", rel);
  bus::Writer<control::WheelCommand> wbe(*a, "test/lossy", be);
  bus::Writer<control::WheelCommand> wrel(*a, "test/lossy_rel", rel);
  auto run = [&] {
    int got_be = 0, got_rel = 0;
    control::WheelCommand c;
    c.wheel(1);
    for (int i = 0; i < 1000; ++i) {
      EXPECT_TRUE(wbe.write(c));
      EXPECT_TRUE(wrel.write(c));
      while (rbe.take(c)) ++got_be;
      while (rrel.take(c)) ++got_rel;
    }
    return std::pair<int, int>{got_be, got_rel};
  };
  bus::memory::set_loss(3, "test/lossy", 0.3);
  bus::memory::set_loss(3, "test/lossy_rel", 0.3);
  const auto first = run();
  EXPECT_NEAR(first.first, 700, 60);
  EXPECT_EQ(first.second, 1000);                // reliable: never dropped
  bus::memory::set_loss(3, "test/lossy", 0.3);  // restarts the sequence
  EXPECT_EQ(run().first, first.first);
  bus::memory::set_loss(3, "test/lossy", 0.0);
  EXPECT_EQ(run().first, 1000);
  EXPECT_THROW(bus::memory::set_loss(3, "test/lossy", 1.5), bus::ConfigError);
}

TEST(MemoryBus, AWriteFromInsideAListenerIsDeliveredAfterItReturnsNotInsideIt) {
  auto p = participant(4, "relay");
  bus::QosProfile q = qos()->profile("events");
  q.durability = bus::Durability::kVolatile;
  bus::Writer<control::WheelCommand> second_w(*p, "test/second", q);
  int depth = 0, max_depth = 0;
  std::vector<std::string> order;
  bus::Reader<control::WheelCommand> second_r(*p, "test/second", q, {},
                                              [&](const control::WheelCommand&, const bus::SampleInfo&) {
                                                max_depth = std::max(max_depth, depth + 1);
                                                order.push_back("second");
                                              });
  bus::Reader<control::WheelCommand> first_r(*p, "test/first", q, {},
                                             [&](const control::WheelCommand& c, const bus::SampleInfo&) {
                                               ++depth;
                                               max_depth = std::max(max_depth, depth);
                                               EXPECT_TRUE(second_w.write(c));
                                               order.push_back("first done");
                                               --depth;
                                             });
  bus::Writer<control::WheelCommand> first_w(*p, "test/first", q);
  control::WheelCommand c;
  c.wheel(2);
  ASSERT_TRUE(first_w.write(c));
  EXPECT_EQ(order, (std::vector<std::string>{"first done", "second"}));
  EXPECT_EQ(max_depth, 1);
}

// A CI run's planner hung in its constructor (gdb: the listener thread, holding Fast DDS's
// reader lock, waited for the Reader's delivery mutex; the constructor's delivery, holding that
// mutex, waited in take for the reader lock). The memory bus's take holds the lock its listeners
// run under, as Fast DDS does: readers with a handler built while another thread writes must
// never deadlock. Run in a child so that a deadlock fails the test instead of hanging it.
TEST(MemoryBus, AReaderWithAHandlerBuiltWhileAnotherThreadWritesDoesNotDeadlock) {
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    auto writer_p = participant(8, "writer");
    auto reader_p = participant(8, "reader");
    bus::QosProfile q = qos()->profile("state_durable");
    bus::Writer<agents::AgentStatus> w(*writer_p, "test/inversion", q);
    std::atomic<bool> stop{false};
    std::atomic<std::uint64_t> written{0};
    std::thread t([&] {
      for (std::uint64_t i = 0; !stop.load(); ++i) {
        (void)w.write(status("control.1", i));
        written.store(i + 1);
      }
    });
    for (int i = 0; i < 5000 && written.load() == 0; ++i) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    std::uint64_t handled = 0;
    // At least 400 readers; more (bounded) until a handler has run: on a loaded machine the
    // writer's thread may not have run beside the first ones.
    for (int i = 0; i < 400 || (handled == 0 && i < 20000); ++i) {
      bus::Reader<agents::AgentStatus> r(*reader_p, "test/inversion", q, {},
                                         [&](const agents::AgentStatus&, const bus::SampleInfo&) { ++handled; });
      agents::AgentStatus s;
      (void)r.take(s);  // from this thread while the writer's thread delivers
    }
    stop = true;
    t.join();
    ::_exit(handled > 0 ? 0 : 3);
  }
  int st = 0;
  pid_t done = 0;
  for (int i = 0; i < 300 && done == 0; ++i) {  // 30 s at most
    done = ::waitpid(child, &st, WNOHANG);
    if (done == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  if (done == 0) {
    ::kill(child, SIGKILL);
    ::waitpid(child, &st, 0);
    FAIL() << "deadlocked: 400 readers with a handler were not built and taken from within 30 s";
  }
  ASSERT_TRUE(WIFEXITED(st));
  EXPECT_EQ(WEXITSTATUS(st), 0) << "3: no handler ran";
}

TEST(MemoryBus, AWriteAndTakeAllocateNothingOnceWarm) {
  auto p = participant(5, "steady");
  bus::QosProfile q = qos()->profile("stream_reliable");
  bus::Waker waker;
  bus::Reader<agents::AgentStatus> r(*p, "test/steady", q, {&waker, {}});
  bus::Writer<agents::AgentStatus> w(*p, "test/steady", q);
  agents::AgentStatus in = status("control.3", 0), out;
  for (int i = 0; i < 50; ++i) {  // warm: buffers, ring, notification queue, instance map
    ASSERT_TRUE(w.write(in));
    ASSERT_TRUE(r.take(out));
  }
  test::AllocationScope scope;
  for (std::uint64_t i = 0; i < 1000; ++i) {
    in.stamp().step(i);
    ASSERT_TRUE(w.write(in));
    ASSERT_TRUE(r.take(out));
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(out.stamp().step(), 999u);
}

TEST(MemoryBus, ParticipantsLeaveTheRegistryAndNothingIsDiscoveredAfter) {
  {
    auto a = participant(6, "a");
    auto b = participant(6, "b");
    bus::Writer<control::WheelCommand> w(*a, "test/disc", qos()->profile("events"));
    ASSERT_EQ(b->discovered_endpoints().size(), 1u);
    EXPECT_EQ(b->discovered_endpoints()[0].vendor, "memory");
    EXPECT_EQ(b->discovered_endpoints()[0].participant_name, "a");
    EXPECT_EQ(bus::memory::participant_count(6), 2u);
  }
  EXPECT_EQ(bus::memory::participant_count(6), 0u);
  auto c = participant(6, "c");
  EXPECT_TRUE(c->discovered_endpoints().empty());
}

}  // namespace
