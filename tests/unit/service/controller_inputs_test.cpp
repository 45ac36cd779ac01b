// ControllerInputs on the memory bus (issue 23 §3): an estimate taken just before the process
// stopped, whose reference came only after it resumed, is as old as the backlog behind it and is
// skipped like the backlog. Before, its lateness was taken when the estimate was, so it looked
// fresh, ended the stall unskipped, and the whole backlog was answered (CI: 792 late commands).
#include "marc/service/controller_inputs.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "marc/bus/topics.hpp"
#include "support/memory_bus.hpp"

using namespace marc;
using namespace std::chrono_literals;

namespace {

template <class T>
T stamped(std::uint64_t step) {
  T s;
  s.stamp().step(step);
  s.stamp().sim_time(static_cast<double>(step) * 0.01);
  return s;
}

struct Rig {
  explicit Rig(int domain, service::ClockMode clock)
      : ctl(test::memory_participant(domain, "fbl")),
        sys(test::memory_participant(domain, "system")),
        in(*ctl, clock, {}, 200ms),
        est(service::make_writer(*sys, topics::kEstimate, clock)),
        ref(service::make_writer(*sys, topics::kReference, clock)) {}
  // Steps [from, to) as they come in a healthy run: both inputs, answered at once.
  void healthy(std::uint64_t from, std::uint64_t to) {
    for (auto n = from; n < to; ++n) {
      ASSERT_TRUE(est.write(stamped<estimation::StateEstimate>(n)));
      ASSERT_TRUE(ref.write(stamped<estimation::Reference>(n)));
      ASSERT_EQ(in.poll(), service::ControllerInputs::Due::kNewStep) << "step " << n;
      in.done();
    }
  }
  std::unique_ptr<bus::Participant> ctl, sys;
  service::ControllerInputs in;
  bus::Writer<estimation::StateEstimate> est;
  bus::Writer<estimation::Reference> ref;
};

TEST(ControllerInputs, AnEstimateTakenBeforeAStallAndAnsweredAfterItIsSkipped) {
  Rig r(31, service::ClockMode::kRealtime);
  r.healthy(1, 20);
  // Step 20's estimate is taken; its reference is late, and then the process stops.
  ASSERT_TRUE(r.est.write(stamped<estimation::StateEstimate>(20)));
  ASSERT_EQ(r.in.poll(), service::ControllerInputs::Due::kNothing);
  std::this_thread::sleep_for(700ms);  // > idle 200 ms + 250 ms: a stall
  ASSERT_TRUE(r.ref.write(stamped<estimation::Reference>(20)));
  EXPECT_EQ(r.in.poll(), service::ControllerInputs::Due::kNothing);  // 700 ms old: not answered
  EXPECT_EQ(r.in.skipped_stale(), 1u);
  EXPECT_EQ(r.in.last_done(), std::optional<std::uint64_t>(20));
  // The first fresh step ends the stall and is answered.
  r.healthy(21, 23);
  EXPECT_EQ(r.in.skipped_stale(), 1u);
}

// Lockstep has no stalls to judge: however long a step waits, it is answered.
TEST(ControllerInputs, LockstepAnswersAStepThatWaitedAnyTime) {
  Rig r(32, service::ClockMode::kLockstep);
  r.healthy(1, 5);
  ASSERT_TRUE(r.est.write(stamped<estimation::StateEstimate>(5)));
  ASSERT_EQ(r.in.poll(), service::ControllerInputs::Due::kNothing);
  std::this_thread::sleep_for(700ms);
  ASSERT_TRUE(r.ref.write(stamped<estimation::Reference>(5)));
  EXPECT_EQ(r.in.poll(), service::ControllerInputs::Due::kNewStep);
  EXPECT_EQ(r.in.skipped_stale(), 0u);
}

}  // namespace
