// `marc launch`: a shipped system reaches its goal and exits 0; a child killed with SIGKILL is
// restarted (respawn: on-failure) and the mission still ends well; SIGTERM to the supervisor
// stops every child it started. Domain ids 146..149 (this file only).
#include <gtest/gtest.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <regex>
#include <sstream>
#include <filesystem>
#include <string>
#include <thread>

#include "support/process.hpp"

using namespace std::chrono_literals;

namespace {

std::string marc() { return marc::test::bin_dir() + "/marc"; }
// Per test process: a file left by an earlier run must never be read as this run's output (the
// child truncates it only after fork, so the parent could read the old one first).
std::string tmp(const std::string& n) {
  return (std::filesystem::temp_directory_path() / ("marc_launch_test_" + std::to_string(::getpid()) + "_" + n)).string();
}
std::string slurp(const std::filesystem::path& p) { return marc::test::slurp(p.string()); }
std::string wait_for(const std::filesystem::path& path, const std::string& re, std::chrono::seconds limit) {
  return marc::test::wait_for_match(path.string(), re, limit);
}
bool alive(pid_t p) { return ::kill(p, 0) == 0; }

TEST(Launch, AShippedSystemReachesItsGoalAndExitsZero) {
  marc::test::Child sup({marc(), "launch", "fbl-mixed", "--domain", "146", "--log-dir", tmp("a")},
                        tmp("a.out"));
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
  marc::test::Child sup({marc(), "launch", "fbl-realtime", "--domain", "147", "--log-dir", tmp("b")},
                        tmp("b.out"));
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

TEST(Launch, SigtermStopsEveryChildItStarted) {
  marc::test::Child sup({marc(), "launch", "fbl-lockstep", "--domain", "148", "--no-mission",
                         "--log-dir", tmp("c")},
                        tmp("c.out"));
  std::vector<pid_t> pids;
  for (const char* role : {"plant", "estimator", "navigator", "fbl"}) {
    const auto p = wait_for(tmp("c.out"), std::string(role) + R"( \(\w+, cyclonedds, host local\) started, pid (\d+))", 30s);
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

TEST(Launch, ASupervisorKilledWithSigkillLeavesNoOrphans) {
  marc::test::Child sup({marc(), "launch", "fbl-lockstep", "--domain", "149", "--no-mission",
                         "--log-dir", tmp("d")},
                        tmp("d.out"));
  std::vector<pid_t> pids;
  for (const char* role : {"plant", "estimator", "navigator", "fbl"}) {
    const auto p = wait_for(tmp("d.out"), std::string(role) + R"( \(\w+, cyclonedds, host local\) started, pid (\d+))", 30s);
    ASSERT_FALSE(p.empty()) << role << "\n" << slurp(tmp("d.out"));
    pids.push_back(std::stoi(p));
  }
  sup.signal(SIGKILL);
  EXPECT_EQ(sup.wait(10s), 128 + SIGKILL);
  const auto end = std::chrono::steady_clock::now() + 15s;
  auto any_alive = [&] {
    return std::any_of(pids.begin(), pids.end(), [](pid_t p) { return alive(p); });
  };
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
  EXPECT_NE(slurp(tmp("bad.err")).find(tmp("bad.yaml") + ":3: key 'respawn' in a process: 'sometimes' is not one of never | on-failure"),
            std::string::npos)
      << slurp(tmp("bad.err"));
}

}  // namespace
