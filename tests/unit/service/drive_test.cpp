// service::Drive: who runs a service's pass. The vendor's listener is stood in for by calling
// the hook from threads (that is all a backend does with ReaderHooks::on_data).
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <stdexcept>
#include <thread>
#include <vector>

#include "marc/service/runtime.hpp"

using namespace std::chrono_literals;
using marc::service::Delivery;
using marc::service::Drive;

namespace {

bool woken(marc::bus::Waker& w) { return w.wait_for(0ms); }

TEST(Drive, ListenerDeliveryRunsThePassOnTheListenerThreadWithoutWakingTheService) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kListener);
  const auto hooks = drive.hooks();
  ASSERT_EQ(hooks.waker, nullptr);
  ASSERT_TRUE(hooks.on_data);
  std::thread::id ran_on;
  int passes = 0;
  bool ask_wake = false;
  drive.start([&] {
    ran_on = std::this_thread::get_id();
    ++passes;
    return ask_wake;
  });
  (void)woken(waker);  // start from a clean slate
  std::thread::id listener_id;
  std::thread t([&] {
    listener_id = std::this_thread::get_id();
    hooks.on_data();
  });
  t.join();
  EXPECT_EQ(passes, 1);
  EXPECT_EQ(ran_on, listener_id);
  EXPECT_FALSE(woken(waker)) << "a pass that needs nothing of the service's thread must not wake it";
  EXPECT_EQ(drive.listener_passes(), 1u);
  ask_wake = true;  // e.g. a step now waits for a deadline
  std::thread([&] { hooks.on_data(); }).join();
  EXPECT_EQ(passes, 2);
  EXPECT_TRUE(woken(waker));
}

TEST(Drive, BeforeStartAndAfterStopTheListenerOnlyWakesTheService) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kListener);
  const auto hooks = drive.hooks();
  int passes = 0;
  hooks.on_data();  // a sample during the service's construction
  EXPECT_TRUE(woken(waker));
  drive.start([&] {
    ++passes;
    return false;
  });
  hooks.on_data();
  EXPECT_EQ(passes, 1);
  drive.stop();
  hooks.on_data();
  EXPECT_EQ(passes, 1);
  EXPECT_TRUE(woken(waker));
}

TEST(Drive, AListenerFindingThePassTakenWakesTheServiceInstead) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kListener);
  const auto hooks = drive.hooks();
  int passes = 0;
  drive.start([&] {
    ++passes;
    return false;
  });
  (void)woken(waker);
  {
    Drive::Pass p(drive);  // the service's thread is in its pass
    std::thread([&] { hooks.on_data(); }).join();
    EXPECT_EQ(passes, 0) << "the pass ran twice at once";
  }
  EXPECT_TRUE(woken(waker)) << "the sample would wait for the next one";
}

TEST(Drive, LocalDeliveryInsideAPassDoesNotNestOrDeadlock) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kListener);
  const auto hooks = drive.hooks();
  int depth = 0, max_depth = 0, passes = 0;
  drive.start([&] {
    ++passes;
    max_depth = std::max(max_depth, ++depth);
    if (passes == 1) hooks.on_data();  // a write whose local reader is served on this thread
    --depth;
    return false;
  });
  (void)woken(waker);
  std::thread([&] { hooks.on_data(); }).join();
  EXPECT_EQ(passes, 1);
  EXPECT_EQ(max_depth, 1);
  EXPECT_TRUE(woken(waker));
  // The service's own pass: the same rule.
  {
    Drive::Pass p(drive);
    hooks.on_data();
  }
  EXPECT_EQ(passes, 1);
}

TEST(Drive, AnExceptionOfAListenersPassIsRethrownOnTheServicesThread) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kListener);
  const auto hooks = drive.hooks();
  int passes = 0;
  drive.start([&]() -> bool {
    if (++passes == 1) throw std::runtime_error("estimate out of range");
    return false;
  });
  std::thread([&] { hooks.on_data(); }).join();  // must not terminate the process
  EXPECT_TRUE(woken(waker));
  std::thread([&] { hooks.on_data(); }).join();
  EXPECT_EQ(passes, 1) << "no pass on a listener thread after a failure the service has not seen";
  try {
    Drive::Pass p(drive);
    FAIL() << "the failure was not rethrown";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), "estimate out of range");
  }
  { Drive::Pass p(drive); }  // rethrown once
  std::thread([&] { hooks.on_data(); }).join();
  EXPECT_EQ(passes, 2);
}

TEST(Drive, StopWaitsForAPassInProgress) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kListener);
  const auto hooks = drive.hooks();
  std::atomic<bool> in{false}, finished{false};
  drive.start([&] {
    in = true;
    std::this_thread::sleep_for(50ms);
    finished = true;
    return false;
  });
  std::thread t([&] { hooks.on_data(); });
  for (int i = 0; i < 2000 && !in; ++i) std::this_thread::sleep_for(1ms);
  ASSERT_TRUE(in);
  drive.stop();
  EXPECT_TRUE(finished) << "stop returned while a listener was still in the pass";
  t.join();
}

// Three listener threads call on_data() without pause while the service's thread runs its own
// passes: no two passes overlap, and every pass is counted once. The service's thread runs 20
// rounds of 1000 passes and, between rounds, waits (bounded) until a listener has had a pass,
// so the listener path is taken in every run: with back-to-back passes only, a loaded machine
// let every on_data() find the mutex held (0 listener passes: the test failed in one clean-clone
// run of 2026-12-18).
TEST(Drive, PassesFromManyThreadsNeverOverlap) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kListener);
  const auto hooks = drive.hooks();
  std::atomic<int> inside{0};
  std::atomic<int> overlaps{0};
  long passes = 0;  // not atomic: guarded by the drive's mutex only
  auto pass = [&] {
    if (inside.fetch_add(1) != 0) ++overlaps;
    ++passes;
    inside.fetch_sub(1);
  };
  drive.start([&] {
    pass();
    return false;
  });
  std::atomic<bool> stop{false};
  const auto deadline = std::chrono::steady_clock::now() + 20s;
  std::vector<std::thread> listeners;
  for (int k = 0; k < 3; ++k) {
    listeners.emplace_back([&] {
      while (!stop && std::chrono::steady_clock::now() < deadline) hooks.on_data();
    });
  }
  long own = 0;
  int rounds_with_a_listener_pass = 0;
  for (int round = 0; round < 20; ++round) {
    for (int i = 0; i < 1000; ++i) {
      Drive::Pass p(drive);
      pass();
      ++own;
    }
    const auto before = drive.listener_passes();
    const auto until = std::chrono::steady_clock::now() + 2s;
    while (drive.listener_passes() == before && std::chrono::steady_clock::now() < until) std::this_thread::yield();
    if (drive.listener_passes() > before) ++rounds_with_a_listener_pass;
  }
  stop = true;
  for (auto& t : listeners) t.join();
  drive.stop();
  EXPECT_EQ(overlaps.load(), 0);
  EXPECT_EQ(passes, own + static_cast<long>(drive.listener_passes()));
  EXPECT_EQ(rounds_with_a_listener_pass, 20);
}

TEST(Drive, WakerDeliveryLeavesEveryPassToTheService) {
  marc::bus::Waker waker;
  Drive drive(waker, Delivery::kWaker);
  const auto hooks = drive.hooks();
  EXPECT_EQ(hooks.waker, &waker);
  EXPECT_FALSE(hooks.on_data);
  int passes = 0;
  drive.start([&] {
    ++passes;
    return false;
  });
  EXPECT_EQ(passes, 0);
  EXPECT_EQ(drive.listener_passes(), 0u);
}

TEST(Drive, DeliveryNamesAreParsedAndABadOneIsNamed) {
  EXPECT_EQ(marc::service::parse_delivery("listener"), Delivery::kListener);
  EXPECT_EQ(marc::service::parse_delivery("waker"), Delivery::kWaker);
  try {
    (void)marc::service::parse_delivery("callback", "MARC_DELIVERY");
    FAIL();
  } catch (const marc::bus::ConfigError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("MARC_DELIVERY"), std::string::npos) << m;
    EXPECT_NE(m.find("'callback'"), std::string::npos) << m;
    EXPECT_NE(m.find("listener"), std::string::npos) << m;
    EXPECT_NE(m.find("waker"), std::string::npos) << m;
  }
}

}  // namespace
