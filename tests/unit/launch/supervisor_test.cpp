// The supervisor's verdict on its processes (issue 23 §2 and §5), with /bin/sh children and the
// mission judged on the memory bus (the test plays the plant and the navigator there): a process
// exiting with a configuration error stops the launch (exit 2, not a run on to the timeout); a
// crash loop that exhausts its restarts makes a reached goal degraded (exit 3, named).
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <thread>

#include "marc/bus/bus.hpp"
#include "marc/bus/topics.hpp"
#include "marc/launch/supervisor.hpp"
#include "marc/launch/system.hpp"
#include "marc/service/runtime.hpp"

using namespace marc;
using namespace std::chrono_literals;

namespace {

std::string log_dir(const std::string& tag) {
  const auto d = std::filesystem::temp_directory_path() / ("marc_supervisor_test_" + tag);
  std::filesystem::remove_all(d);
  return d.string();
}

launch::SupervisorOptions options(const std::string& tag, int domain) {
  launch::SupervisorOptions o;
  o.bin_dir = "/nonexistent";  // every process here has its own exec
  o.log_dir = log_dir(tag);
  o.dds = "memory";  // the mission's participant: in this process
  o.domain = domain;
  o.quiet = true;
  return o;
}

TEST(Supervisor, AProcessExitingWithAConfigurationErrorStopsTheLaunchAtOnceWithItsReason) {
  const auto spec = launch::parse_system(R"(domain: 5
processes:
  - {name: steady, role: plant, exec: /bin/sh, args: [-c, "sleep 30"], respawn: on-failure}
  - {name: typo, role: estimator, exec: /bin/sh, respawn: on-failure,
     args: [-c, "echo 'qos/x.yaml:12: topic marc/estimation/stat is not a topic; use one of ...' >&2; exit 2"]}
mission: {goal: [35, 35], timeout: 60s}
)",
                                         "sys.yaml");
  launch::Supervisor sup(spec, options("config", 31));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_EQ(sup.run(), 2);
  EXPECT_LT(std::chrono::steady_clock::now() - t0, 15s);  // not the mission's 60 s timeout
  ASSERT_EQ(sup.children().size(), 2u);
  EXPECT_EQ(sup.children()[1].state, launch::ChildState::kFailed);
  EXPECT_EQ(sup.children()[1].restarts, 0);  // the same configuration would fail again
  EXPECT_EQ(sup.children()[0].state, launch::ChildState::kStopped);
  EXPECT_EQ(sup.outcome().given_up, "typo");
}

TEST(Supervisor, ACrashLoopThatExhaustsItsRestartsMakesAReachedGoalDegraded) {
  const auto spec = launch::parse_system(R"(domain: 5
processes:
  - {name: steady, role: plant, exec: /bin/sh, args: [-c, "sleep 30"], respawn: on-failure}
  - {name: control.3, role: control, exec: /bin/sh, args: [-c, "exit 1"], respawn: on-failure,
     max_restarts: 2, backoff: 0ms}
mission: {goal: [35, 35], tolerance: 0.25, timeout: 30s}
)",
                                         "sys.yaml");
  launch::Supervisor sup(spec, options("loop", 32));
  // Before any thread of ours: threads inherit the blocked mask, and SIGCHLD must reach the
  // supervisor's signal thread (as marc chaos does before its observer starts).
  service::StopSignal::install();
  // The rover arrives once control.3 is given up on (3 exits within ~0.3 s).
  std::thread rover([] {
    std::this_thread::sleep_for(1500ms);
    // The judge believes the truth from the plant and the reference from the navigator only.
    const auto q = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
    auto p = bus::make_participant({bus::Vendor::kMemory, 32, "plant"}, q);
    auto nav = bus::make_participant({bus::Vendor::kMemory, 32, "navigator"}, q);
    const auto clock = service::ClockMode::kRealtime;
    bus::Writer<sensors::GroundTruth> tw(*p, std::string(topics::kGroundTruth.name),
                                         service::topic_qos(p->qos(), topics::kGroundTruth.name, clock));
    bus::Writer<estimation::Reference> rw(*nav, std::string(topics::kReference.name),
                                          service::topic_qos(p->qos(), topics::kReference.name, clock));
    estimation::Reference r;
    r.stamp().step(2100);
    r.stamp().sim_time(21.0);
    r.goal_reached(true);
    sensors::GroundTruth t;
    t.stamp().step(2100);
    t.x(35.1);
    t.y(34.9);
    EXPECT_TRUE(rw.write(r));
    EXPECT_TRUE(tw.write(t));
  });
  const int rc = sup.run();
  rover.join();
  EXPECT_TRUE(sup.outcome().reached);
  EXPECT_EQ(sup.outcome().given_up, "control.3");
  EXPECT_EQ(rc, 3);
  ASSERT_EQ(sup.children().size(), 2u);
  EXPECT_EQ(sup.children()[1].state, launch::ChildState::kFailed);
  EXPECT_EQ(sup.children()[1].restarts, 2);
}

}  // namespace

namespace {

// A primary that dies for good while its hot standby runs on is covered: not degraded; a process
// with nobody in its place is. (The standby gets the primary's args and "--strength 50": "$1" is
// 50 only in the standby, which runs 1 s and ends cleanly.)
TEST(Supervisor, APrimaryCoveredByItsRunningStandbyIsNotGivenUp) {
  const auto spec = launch::parse_system(R"(domain: 5
processes:
  - {name: control.2, role: control, exec: /bin/sh, standby: true,
     args: [-c, 'if [ "$1" = 50 ]; then sleep 1; exit 0; fi; exit 1']}
  - {name: lonely, role: monitor, exec: /bin/sh, args: [-c, "exit 1"]}
)",
                                         "sys.yaml");
  launch::Supervisor sup(spec, options("standby", 33));
  ASSERT_EQ(sup.children().size(), 3u);  // control.2, control.2.standby, lonely
  EXPECT_EQ(sup.run(), 1);               // no mission: not every process ended cleanly
  EXPECT_EQ(sup.children()[0].state, launch::ChildState::kFailed);
  EXPECT_EQ(sup.children()[1].state, launch::ChildState::kExited);
  EXPECT_EQ(sup.outcome().given_up, "lonely");
}

}  // namespace
