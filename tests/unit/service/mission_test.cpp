// The mission's verdict (service::wait_for_goal, used by marc launch and marc outcome) on the
// memory bus: a "reached" claim counts only where the plant's ground truth agrees (issue 23 §2:
// a forged reference made a run 38 m from the goal report success at 5.7 s).
#include <gtest/gtest.h>

#include <chrono>
#include <memory>
#include <thread>

#include "marc/bus/bus.hpp"
#include "marc/bus/topics.hpp"
#include "marc/service/mission.hpp"
#include "marc/service/runtime.hpp"
#include "support/memory_bus.hpp"

using namespace marc;
using namespace std::chrono_literals;

namespace {

std::shared_ptr<const bus::QosFile> qos() { return test::shipped_qos(); }

sensors::GroundTruth truth(std::uint64_t step, double x, double y) {
  sensors::GroundTruth t;
  t.stamp().step(step);
  t.stamp().sim_time(static_cast<double>(step) * 0.01);
  t.x(x);
  t.y(y);
  return t;
}

estimation::Reference reached(std::uint64_t step) {
  estimation::Reference r;
  r.stamp().step(step);
  r.stamp().sim_time(static_cast<double>(step) * 0.01);
  r.goal_reached(true);
  return r;
}

// One run of wait_for_goal on domain `d` while `feed` writes from another thread as the plant
// (ground truth) and the navigator (goal, references): the judge believes only those roles.
service::Outcome run(int d, const std::function<void(bus::Participant& plant, bus::Participant& nav)>& feed) {
  auto judge = bus::make_participant({bus::Vendor::kMemory, d, "launch"}, qos());
  auto plant = bus::make_participant({bus::Vendor::kMemory, d, "plant"}, qos());
  auto nav = bus::make_participant({bus::Vendor::kMemory, d, "navigator"}, qos());
  bus::Writer<mission::Goal> gw(*nav, std::string(topics::kGoal.name));
  mission::Goal g;
  g.id(1);
  g.x(35.0);
  g.y(35.0);
  g.tolerance(0.25);
  EXPECT_TRUE(gw.write(g));  // durable: the judge's reader gets it when it is made
  std::thread t([&] {
    std::this_thread::sleep_for(100ms);  // the judge's readers exist by then
    feed(*plant, *nav);
  });
  auto o = service::wait_for_goal(*judge, service::ClockMode::kLockstep, std::nullopt, 1500ms, {});
  t.join();
  return o;
}

TEST(Mission, AReachedClaimTheGroundTruthContradictsIsRefusedAndTheRealArrivalCounts) {
  const auto o = run(3, [](bus::Participant& p, bus::Participant& nav) {
    const auto q = service::topic_qos(p.qos(), topics::kReference.name, service::ClockMode::kLockstep);
    bus::Writer<sensors::GroundTruth> tw(
        p, std::string(topics::kGroundTruth.name),
        service::topic_qos(p.qos(), topics::kGroundTruth.name, service::ClockMode::kLockstep));
    bus::Writer<estimation::Reference> rw(nav, std::string(topics::kReference.name), q);
    // The forged claim: step 570, the rover 38 m from the goal.
    EXPECT_TRUE(rw.write(reached(570)));
    EXPECT_TRUE(tw.write(truth(570, 8.0, 8.0)));
    std::this_thread::sleep_for(100ms);
    // The real arrival: step 2130, 0.3 m from the goal (the estimate's error; tolerance 0.25).
    EXPECT_TRUE(rw.write(reached(2130)));
    EXPECT_TRUE(tw.write(truth(2130, 34.8, 35.2)));
  });
  EXPECT_TRUE(o.reached);
  EXPECT_EQ(o.refused_claims, 1);
  EXPECT_NEAR(o.time_to_goal, 21.30, 1e-9);
  EXPECT_NEAR(o.final_error, std::hypot(0.2, 0.2), 1e-9);
}

TEST(Mission, AClaimAloneWithTheRoverFarFromTheGoalIsNotReached) {
  const auto o = run(4, [](bus::Participant& p, bus::Participant& nav) {
    bus::Writer<sensors::GroundTruth> tw(
        p, std::string(topics::kGroundTruth.name),
        service::topic_qos(p.qos(), topics::kGroundTruth.name, service::ClockMode::kLockstep));
    bus::Writer<estimation::Reference> rw(
        nav, std::string(topics::kReference.name),
        service::topic_qos(p.qos(), topics::kReference.name, service::ClockMode::kLockstep));
    EXPECT_TRUE(tw.write(truth(560, 7.9, 8.1)));
    EXPECT_TRUE(rw.write(reached(570)));
    EXPECT_TRUE(tw.write(truth(570, 8.0, 8.0)));
  });
  EXPECT_FALSE(o.reached);
  EXPECT_EQ(o.refused_claims, 1);
  EXPECT_NEAR(o.final_error, std::hypot(27.0, 27.0), 1e-9);
  EXPECT_EQ(o.steps, 570u);
}

// A writer without the role cannot make the judge believe anything (issue 23 §2): an intruder's
// "reached" reference with a ground truth at the goal for the same step, and a truth written by
// the navigator (which may not write it), are never taken; the real truth of step 100 is.
TEST(Mission, NeitherAClaimNorATruthFromWritersWithoutTheirRolesIsBelieved) {
  const auto o = run(5, [](bus::Participant& p, bus::Participant& nav) {
    auto intruder = bus::make_participant({bus::Vendor::kMemory, 5, "intruder"}, qos());
    const auto tq = service::topic_qos(p.qos(), topics::kGroundTruth.name, service::ClockMode::kLockstep);
    const auto rq = service::topic_qos(p.qos(), topics::kReference.name, service::ClockMode::kLockstep);
    bus::Writer<estimation::Reference> forged_ref(*intruder, std::string(topics::kReference.name), rq);
    bus::Writer<sensors::GroundTruth> forged_truth(*intruder, std::string(topics::kGroundTruth.name), tq);
    bus::Writer<sensors::GroundTruth> nav_truth(nav, std::string(topics::kGroundTruth.name), tq);
    bus::Writer<sensors::GroundTruth> tw(p, std::string(topics::kGroundTruth.name), tq);
    EXPECT_TRUE(tw.write(truth(100, 3.0, 4.0)));
    EXPECT_TRUE(forged_truth.write(truth(570, 35.0, 35.0)));
    EXPECT_TRUE(nav_truth.write(truth(571, 35.0, 35.0)));
    EXPECT_TRUE(forged_ref.write(reached(570)));
  });
  EXPECT_FALSE(o.reached);
  EXPECT_EQ(o.refused_claims, 0);  // the claim never reached the judge
  EXPECT_EQ(o.steps, 100u);
  EXPECT_NEAR(o.final_error, std::hypot(32.0, 31.0), 1e-9);
}

}  // namespace
