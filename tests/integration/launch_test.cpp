// `marc launch`: a shipped system reaches its goal and exits 0; a child killed with SIGKILL is
// restarted (respawn: on-failure) and the mission still ends well; SIGTERM to the supervisor
// stops every child it started. Domain ids 146..149 and 67 (this file only).
#include <gtest/gtest.h>
#include <sched.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <thread>

#include "support/domains.hpp"
#include "support/process.hpp"

using namespace std::chrono_literals;

namespace {

std::string marc() { return marc::test::bin_dir() + "/marc"; }
// Per test process: a file left by an earlier run must never be read as this run's output (the
// child truncates it only after fork, so the parent could read the old one first).
std::string tmp(const std::string& n) {
  return (std::filesystem::temp_directory_path() / ("marc_launch_test_" + std::to_string(::getpid()) + "_" + n))
      .string();
}
std::string slurp(const std::filesystem::path& p) { return marc::test::slurp(p.string()); }
std::string wait_for(const std::filesystem::path& path, const std::string& re, std::chrono::seconds limit) {
  return marc::test::wait_for_match(path.string(), re, limit);
}
bool alive(pid_t p) { return ::kill(p, 0) == 0; }

TEST(Launch, AShippedSystemReachesItsGoalAndExitsZero) {
  marc::test::Child sup({marc(), "launch", "fbl-mixed", "--domain", "146", "--log-dir", tmp("a")}, tmp("a.out"));
  EXPECT_EQ(sup.wait(120s), 0) << slurp(tmp("a.out"));
  const auto out = slurp(tmp("a.out"));
  // 21.35 s when the goal reaches the navigator before its first step (as in-process); the
  // supervisor sends it as the processes start, so under load it comes up to ~250 steps later
  // (23.6 s seen with the unit tests running beside it).
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex(R"(reached +([0-9.]+) s +([0-9.]+) m)"))) << out;
  EXPECT_GE(std::stod(m[1].str()), 21.35);
  EXPECT_LE(std::stod(m[1].str()), 26.0);
  EXPECT_LT(std::stod(m[2].str()), 0.5);
  EXPECT_NE(out.find("plant          plant      fastdds"), std::string::npos) << out;
  EXPECT_NE(slurp(tmp("a/plant.log")).find("summary: steps"), std::string::npos);
}

TEST(Launch, AKilledChildIsRestartedAndTheMissionStillEndsWell) {
  marc::test::Child sup({marc(), "launch", "fbl-realtime", "--domain", "147", "--log-dir", tmp("b")}, tmp("b.out"));
  const std::string pid = wait_for(tmp("b.out"), R"(fbl \(fbl, fastdds, host local\) started, pid (\d+))", 30s);
  ASSERT_FALSE(pid.empty()) << slurp(tmp("b.out"));
  std::this_thread::sleep_for(2s);  // mid-run
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  EXPECT_FALSE(wait_for(tmp("b.out"), R"(fbl killed by signal 9 \(Killed\): restart 1/5)", 10s).empty());
  EXPECT_FALSE(wait_for(tmp("b.out"), R"(fbl \(fbl, fastdds, host local\) started, pid \d+, restart 1)", 10s).empty());
  EXPECT_EQ(sup.wait(90s), 0) << slurp(tmp("b.out"));
  const auto out = slurp(tmp("b.out"));
  EXPECT_NE(out.find("reached"), std::string::npos) << out;
  EXPECT_NE(out.find("fbl            fbl        fastdds     local   stopped     1"), std::string::npos) << out;
}

// A controller whose process did not run for 2 s (SIGSTOP, then SIGCONT) answers none of the
// backlog that queued meanwhile (issue 23 §3): before, marc-fbl sent 791 commands for steps long
// past (4 wheels x 198 steps), which the plant refused as late. On both vendors.
void a_resumed_controller_answers_no_backlog(const std::string& vendor, const std::string& tag) {
  const marc::test::DomainLease domain = marc::test::lease_domain();
  marc::test::Child sup({marc(), "launch", "fbl-realtime", "--dds", vendor, "--domain", std::to_string(domain.id()),
                         "--no-mission", "--log-dir", tmp(tag)},
                        tmp(tag + ".out"));
  const std::string pid = wait_for(tmp(tag + ".out"), R"(fbl \(fbl, \w+, host local\) started, pid (\d+))", 30s);
  ASSERT_FALSE(pid.empty()) << slurp(tmp(tag + ".out"));
  const std::string plant_log = tmp(tag) + "/plant.log", fbl_log = tmp(tag) + "/fbl.log";
  // The commands flow (a tool sees them; the plant's watchdog may never have zeroed a wheel when
  // they came in time), then 1 s of them: the inputs' floor.
  marc::test::Child echo({marc(), "topic", "echo", "marc/control/wheel_command", "--count", "4", "--timeout", "30",
                          "--dds", vendor, "--domain", std::to_string(domain.id())},
                         tmp(tag + ".echo"), tmp(tag + ".echo.err"));
  ASSERT_EQ(echo.wait(40s), 0) << slurp(tmp(tag + ".echo.err")) << slurp(plant_log);
  std::this_thread::sleep_for(1s);
  ASSERT_EQ(::kill(std::stoi(pid), SIGSTOP), 0);
  std::this_thread::sleep_for(2s);
  ASSERT_EQ(::kill(std::stoi(pid), SIGCONT), 0);
  const std::string skipped =
      wait_for(fbl_log, R"(did not run for \d+ ms \(stopped, or starved of the CPU\): (\d+) stale input)", 10s);
  ASSERT_FALSE(skipped.empty()) << slurp(fbl_log);
  EXPECT_GE(std::stoi(skipped), 150) << slurp(fbl_log);  // ~198 steps of 10 ms
  std::this_thread::sleep_for(1s);                       // commanding again
  sup.signal(SIGTERM);
  EXPECT_EQ(sup.wait(30s), 0) << slurp(tmp(tag + ".out"));
  const std::string late = wait_for(plant_log, R"(summary: [^\n]*late commands (\d+))", 5s);
  ASSERT_FALSE(late.empty()) << slurp(plant_log);
  EXPECT_LE(std::stoi(late), 8) << slurp(plant_log);  // at most the last 2 steps' of 4 wheels
}

TEST(Launch, AControllerResumedAfterAStallAnswersNoneOfItsBacklog) {
  a_resumed_controller_answers_no_backlog("fastdds", "stall_fast");
}
TEST(Launch, OnCycloneAControllerResumedAfterAStallAnswersNoneOfItsBacklog) {
  a_resumed_controller_answers_no_backlog("cyclonedds", "stall_cyc");
}

TEST(Launch, SigtermStopsEveryChildItStarted) {
  marc::test::Child sup({marc(), "launch", "fbl-lockstep", "--domain", "148", "--no-mission", "--log-dir", tmp("c")},
                        tmp("c.out"));
  std::vector<pid_t> pids;
  for (const char* role : {"plant", "estimator", "navigator", "fbl"}) {
    const auto p =
        wait_for(tmp("c.out"), std::string(role) + R"( \(\w+, cyclonedds, host local\) started, pid (\d+))", 30s);
    ASSERT_FALSE(p.empty()) << role << "\n" << slurp(tmp("c.out"));
    pids.push_back(std::stoi(p));
  }
  std::this_thread::sleep_for(1s);
  for (const pid_t p : pids) EXPECT_TRUE(alive(p));
  sup.signal(SIGTERM);
  EXPECT_EQ(sup.wait(30s), 0) << slurp(tmp("c.out"));
  for (const pid_t p : pids) EXPECT_FALSE(alive(p)) << "pid " << p << " still running";
  EXPECT_NE(slurp(tmp("c.out")).find("signal 15: stopping every process"), std::string::npos);
}

// `marc goal` succeeds when a navigator took the goal (it re-publishes the goal it pursues), not
// when a reader acknowledged it: here the only reader is `marc topic echo`, which acknowledges
// and pursues nothing, so the goal fails (exit 1) and says what to check. The path where the
// navigator takes it: Record.KilledWithSigkillTheFinishedChunksStayReadable.
TEST(Launch, AGoalAcknowledgedButTakenByNoNavigatorFails) {
  const auto domain = marc::test::lease_domain();
  const std::string d = std::to_string(domain.id());
  marc::test::Child echo({marc(), "topic", "echo", "marc/mission/goal", "--domain", d, "--timeout", "20"},
                         tmp("g_echo.out"), tmp("g_echo.err"));
  marc::test::Child goal({marc(), "goal", "3", "4", "--domain", d, "--wait", "3"}, tmp("g.out"), tmp("g.err"));
  EXPECT_EQ(goal.wait(30s), 1) << slurp(tmp("g.out")) << slurp(tmp("g.err"));
  EXPECT_NE(slurp(tmp("g.out")).find("goal: delivered to 1 reader(s) of marc/mission/goal"), std::string::npos)
      << slurp(tmp("g.out"));
  EXPECT_NE(slurp(tmp("g.err")).find("acknowledged by 1 reader(s), but no navigator took it within 3 s"),
            std::string::npos)
      << slurp(tmp("g.err"));
  // The echo saw the goal: the first write and the repeats of the same id.
  echo.signal(SIGTERM);
  (void)echo.wait(20s);
  EXPECT_NE(slurp(tmp("g_echo.out")).find("\"x\": 3.0"), std::string::npos) << slurp(tmp("g_echo.out"));
}

// What the supervisor gives a process besides its command line: MARC_LAUNCH_ID, the same across
// its restarts (a planner resumes its stored mode only within one launch) and different in the
// next launch; and `rt_priority: N` as SCHED_FIFO at N (the second process: the normal scheduler).
TEST(Launch, AProcessKeepsItsLaunchIdAcrossRestartsAndGetsItsRtPriority) {
  const std::string ids = tmp("ids"), yaml = tmp("e.yaml");
  std::ofstream(yaml) << "version: 1\nname: envtest\nprocesses:\n"
                         "  - {name: once, exec: /bin/sh, role: custom, respawn: on-failure, max_restarts: 1, "
                         "backoff: 100ms, args: [-c, 'echo \"$MARC_LAUNCH_ID\" >> "
                      << ids
                      << "; exit 3']}\n"
                         "  - {name: rt, exec: /bin/sleep, role: custom, rt_priority: 7, args: ['20']}\n"
                         "  - {name: plain, exec: /bin/sleep, role: custom, args: ['20']}\n";
  for (int launch = 0; launch < 2; ++launch) {
    const auto out = tmp("e" + std::to_string(launch) + ".out");
    marc::test::Child sup({marc(), "launch", yaml, "--domain", "67", "--no-mission", "--log-dir", tmp("e")}, out);
    const auto rt = wait_for(out, R"(rt \(custom, cyclonedds, host local\) started, pid (\d+), SCHED_FIFO 7)", 15s);
    const auto plain = wait_for(out, R"(plain \(custom, cyclonedds, host local\) started, pid (\d+))", 15s);
    ASSERT_FALSE(rt.empty() || plain.empty()) << slurp(out);
    sched_param sp{};
    EXPECT_EQ(::sched_getscheduler(std::stoi(rt)), SCHED_FIFO);
    ASSERT_EQ(::sched_getparam(std::stoi(rt), &sp), 0);
    EXPECT_EQ(sp.sched_priority, 7);
    EXPECT_EQ(::sched_getscheduler(std::stoi(plain)), SCHED_OTHER);
    EXPECT_FALSE(wait_for(out, R"(once .*restart 1)", 15s).empty()) << slurp(out);
    const auto end = std::chrono::steady_clock::now() + 10s;  // the restart has written its line
    auto lines = [&] {
      const std::string t = slurp(ids);
      return std::count(t.begin(), t.end(), '\n');
    };
    while (lines() < 2 * (launch + 1) && std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(50ms);
    }
    sup.signal(SIGTERM);
    EXPECT_EQ(sup.wait(30s), 1) << slurp(out);  // 1: `once` failed for good
  }
  std::istringstream in(slurp(ids));
  std::vector<std::string> got;
  for (std::string l; std::getline(in, l);) got.push_back(l);
  ASSERT_EQ(got.size(), 4u) << slurp(ids);
  EXPECT_FALSE(got[0].empty());
  EXPECT_EQ(got[0], got[1]) << "a restart within one launch keeps the id";
  EXPECT_EQ(got[2], got[3]);
  EXPECT_NE(got[0], got[2]) << "the next launch has its own";
}

TEST(Launch, ASupervisorKilledWithSigkillLeavesNoOrphans) {
  marc::test::Child sup({marc(), "launch", "fbl-lockstep", "--domain", "149", "--no-mission", "--log-dir", tmp("d")},
                        tmp("d.out"));
  std::vector<pid_t> pids;
  for (const char* role : {"plant", "estimator", "navigator", "fbl"}) {
    const auto p =
        wait_for(tmp("d.out"), std::string(role) + R"( \(\w+, cyclonedds, host local\) started, pid (\d+))", 30s);
    ASSERT_FALSE(p.empty()) << role << "\n" << slurp(tmp("d.out"));
    pids.push_back(std::stoi(p));
  }
  sup.signal(SIGKILL);
  EXPECT_EQ(sup.wait(10s), 128 + SIGKILL);
  const auto end = std::chrono::steady_clock::now() + 15s;
  auto any_alive = [&] { return std::any_of(pids.begin(), pids.end(), [](pid_t p) { return alive(p); }); };
  while (any_alive() && std::chrono::steady_clock::now() < end) std::this_thread::sleep_for(50ms);
  for (const pid_t p : pids) EXPECT_FALSE(alive(p)) << "orphan pid " << p;
}

TEST(Launch, ABrokenSystemFileIsRefusedWithFileLineAndKey) {
  {
    std::ofstream f(tmp("bad.yaml"));
    f << "version: 1\nprocesses:\n  - {role: plant, respawn: sometimes}\n";
  }
  marc::test::Child c({marc(), "launch", tmp("bad.yaml")}, "", tmp("bad.err"));
  EXPECT_EQ(c.wait(10s), 2);
  EXPECT_NE(slurp(tmp("bad.err"))
                .find(tmp("bad.yaml") + ":3: key 'respawn' in a process: 'sometimes' is not one of never | on-failure"),
            std::string::npos)
      << slurp(tmp("bad.err"));
}

}  // namespace
