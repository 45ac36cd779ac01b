// marc chaos on the shipped agents-realtime system (case 1): every role killed with SIGKILL at a
// seeded moment, and the checker's invariants must hold. The short variant runs in CI (label
// integration); MARC_CHAOS_SEEDS (default 1) and the soak binary run more.
// Domain ids 85, 86, 77 (CI) and 87, 88, 76 (soak); the --net runs are inside namespaces anyway.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <regex>
#include <string>

#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

#ifndef MARC_CHAOS_DOMAIN
#define MARC_CHAOS_DOMAIN 85
#endif
#ifndef MARC_CHAOS_SUITE
#define MARC_CHAOS_SUITE Chaos
#endif
#ifndef MARC_CHAOS_NET_DOMAIN
#define MARC_CHAOS_NET_DOMAIN 86
#endif
#ifndef MARC_CHAOS_EXCL_DOMAIN
#define MARC_CHAOS_EXCL_DOMAIN 77
#endif
#ifndef MARC_CHAOS_DEFAULT_SEEDS
#define MARC_CHAOS_DEFAULT_SEEDS 1
#endif

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }

TEST(MARC_CHAOS_SUITE, EveryRoleKilledOnceAndTheMissionStillReachesItsGoal) {
  const fs::path dir = fs::temp_directory_path() / ("marc_chaos_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const char* env = std::getenv("MARC_CHAOS_SEEDS");
  const int seeds = env ? std::atoi(env) : MARC_CHAOS_DEFAULT_SEEDS;
  ASSERT_GE(seeds, 1);
  for (int seed = 1; seed <= seeds; ++seed) {
    const fs::path run = dir / ("seed" + std::to_string(seed));
    fs::remove_all(run);
    fs::create_directories(run);
    marc::test::set_scenario_env("1", seed, run, controller);
    const fs::path out = run / "chaos.out";
    marc::test::Child c({bin("marc"), "chaos", "agents-realtime", "--seed", std::to_string(seed), "--kills", "8",
                         "--duration", "22", "--domain", std::to_string(MARC_CHAOS_DOMAIN), "--log-dir",
                         (run / "logs").string(), "--report", (run / "report.json").string()},
                        out.string(), (run / "chaos.err").string());
    const int rc = c.wait(150s);
    const std::string o = marc::test::slurp(out.string());
    EXPECT_EQ(rc, 0) << "seed " << seed << ":\n" << o;
    // 8 kills, one per process with respawn (estimator, navigator, monitor, planner, control x4).
    std::smatch m;
    ASSERT_TRUE(std::regex_search(o, m, std::regex(R"(chaos: seed \d+, (\d+) of 8 planned kill)"))) << o;
    EXPECT_EQ(m[1].str(), "8") << o;
    for (const char* inv : {"PASS mission: goal reached", "PASS recovered", "PASS agents", "PASS memory",
                            "PASS exclusions: no sensor excluded", "PASS shm"}) {
      EXPECT_NE(o.find(inv), std::string::npos) << "seed " << seed << ", " << inv << ":\n" << o;
    }
    // Every kill's recovery was measured (never "never").
    EXPECT_EQ(o.find(" never"), std::string::npos) << o;
  }
}

// Network faults (--net): the agents as network namespaces on the hub of marc chaos, with 10 %
// of the frames lost and 2 ms of delay from the warm-up on, control.2's host cut off for 2 s at
// a seeded moment, and two kills. The planner sees control.2 go (liveliness) and come back as
// the same instance (a partition, not a restart), the mission reaches its goal, the hub counted
// what it did, and no namespace is left behind.
TEST(MARC_CHAOS_SUITE, LossDelayAndAPartitionOnTheHubAndTheMissionStillReachesItsGoal) {
  const fs::path run = fs::temp_directory_path() / ("marc_chaos_net_" + std::to_string(::getpid()));
  fs::remove_all(run);
  fs::create_directories(run);
  const auto controller = marc::test::train_controller(run);
  marc::test::set_scenario_env("1", 1, run, controller);
  const fs::path out = run / "chaos.out";
  marc::test::Child c({bin("marc"),
                       "chaos",
                       "agents-realtime",
                       "--seed",
                       "3",
                       "--kills",
                       "2",
                       "--only",
                       "estimator,monitor",
                       "--duration",
                       "20",
                       "--net",
                       "loss 10%",
                       "--net",
                       "delay 2ms",
                       "--net",
                       "partition control.2 2s",
                       "--domain",
                       std::to_string(MARC_CHAOS_NET_DOMAIN),
                       "--log-dir",
                       (run / "logs").string(),
                       "--report",
                       (run / "report.json").string()},
                      out.string(), (run / "chaos.err").string());
  const int pid = c.pid();
  const int rc = c.wait(180s);
  const std::string o = marc::test::slurp(out.string());
  EXPECT_EQ(rc, 0) << o << marc::test::slurp((run / "chaos.err").string());
  for (const char* inv :
       {"PASS mission: goal reached", "PASS recovered", "PASS agents", "PASS memory", "PASS shm", "PASS network"}) {
    EXPECT_NE(o.find(inv), std::string::npos) << inv << ":\n" << o;
  }
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      o, m, std::regex(R"(hub: (\d+) frames, (\d+) delivered, (\d+) lost, (\d+) delayed, (\d+) cut off)")))
      << o;
  const double frames = std::stod(m[1].str()), lost = std::stod(m[3].str());
  EXPECT_GT(std::stod(m[4].str()), 0.0) << o;  // delayed
  EXPECT_GT(std::stod(m[5].str()), 0.0) << o;  // cut off
  EXPECT_GT(lost / frames, 0.05) << o;         // 10 % over most of the run
  EXPECT_LT(lost / frames, 0.15) << o;
  ASSERT_TRUE(std::regex_search(o, m, std::regex(R"(net  partition control\.2 2s +([0-9.]+) s \.\. +([0-9.]+) s)")))
      << o;
  EXPECT_NEAR(std::stod(m[2].str()) - std::stod(m[1].str()), 2.0, 0.3) << o;
  // Its wheel commands (best effort, every 10 ms) are back at the observer soon after the heal.
  ASSERT_TRUE(std::regex_search(o, m, std::regex(R"(control\.2 back after (\d+) ms)"))) << o;
  EXPECT_LT(std::stod(m[1].str()), 1000.0) << o;
  // The planner: control.2 lost through liveliness, back as the same instance.
  const auto planner = marc::test::slurp((run / "logs" / "planner.log").string());
  const auto lost_at = planner.find("control.2 lost: the liveliness");
  ASSERT_NE(lost_at, std::string::npos) << planner;
  EXPECT_NE(planner.find("control.2 back: alive again", lost_at), std::string::npos) << planner;
  // The monitor under the loss (issue 23 §7): its streams come reliably from the writers' history
  // and a step a stage skipped is held, so windows are analysed, its kill loses no window, and
  // case 1 raises no alarm. Before: it analysed no window with more than 6 steps missing (at
  // 20 % loss it never analysed), and the window of a restart was always lost.
  ASSERT_TRUE(std::regex_search(
      o, m,
      std::regex(
          R"(monitor +monitor +\d+ +\d+ ms \(first new window \d+ ms, -?\d+ ms after its last step; (-?\d+) window\(s\) lost\))")))
      << o;
  EXPECT_EQ(m[1].str(), "0") << o;
  const auto monitor = marc::test::slurp((run / "logs" / "monitor.log").string());
  EXPECT_EQ(monitor.find("fault vector ["), std::string::npos) << monitor;  // no alarm in case 1
  ASSERT_TRUE(std::regex_search(
      monitor, m,
      std::regex(R"(summary: steps \d+, windows (\d+),.* windows not analysed \(over 6 steps missing\) (\d+))")))
      << monitor;
  EXPECT_GE(std::stoi(m[1].str()), 4 * std::stoi(m[2].str())) << monitor;  // at most 1 in 5 windows lost
  // Every namespace of the run is gone.
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/run/netns", ec)) {
    EXPECT_NE(e.path().filename().string().rfind("mc" + std::to_string(pid) + "-", 0), 0u) << e.path();
  }
}

#ifdef MARC_CHAOS_SOAK
// Issue 23's target under loss, on Fast DDS: a control agent restarted under 20 % frame loss
// rejoins in seconds (SEDP's 1 s heartbeat is a constant of 2.9.1: docs/fault-tolerance.md), so
// the deployment for it is a hot standby per wheel. control.2 with a standby, killed 4 times
// under 20 % loss: the plant's longest silence on wheel 2 stays under the target (1.3 s) in every
// seed, while the restarted primaries' own recovery is printed beside it. Seeds 1..min(N, 10).
TEST(MARC_CHAOS_SUITE, OnFastDdsUnderLossAHotStandbyKeepsAWheelDrivenWhileItsPrimaryRestarts) {
  const fs::path dir = fs::temp_directory_path() / ("marc_chaos_standby_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const fs::path yaml = dir / "standby.yaml";
  {
    std::ofstream f(yaml);
    f << "version: 1\nname: agents-realtime-standby2\ndomain: " << MARC_CHAOS_NET_DOMAIN
      << "\ndds: fastdds\nclock: realtime\nprocesses:\n"
         "  - {name: plant, role: plant, args: [--case, '1', --seed, '${MARC_SEED}']}\n"
         "  - {name: estimator, role: estimator, respawn: on-failure}\n"
         "  - {name: navigator, role: navigator, respawn: on-failure, args: [--state, "
         "'${MARC_RUN_DIR}/navigator.state']}\n"
         "  - {name: monitor, role: monitor, respawn: on-failure, args: [--state, '${MARC_RUN_DIR}/monitor.state']}\n"
         "  - {name: planner, role: planner, respawn: on-failure,\n"
         "     args: [--memory, '${MARC_RUN_DIR}/planner.db', --controller, '${MARC_CONTROLLER}']}\n"
         "  - {name: control.1, role: control, args: [--wheel, '1'], respawn: on-failure}\n"
         "  - {name: control.2, role: control, args: [--wheel, '2'], respawn: on-failure, standby: true}\n"
         "  - {name: control.3, role: control, args: [--wheel, '3'], respawn: on-failure}\n"
         "  - {name: control.4, role: control, args: [--wheel, '4'], respawn: on-failure}\n"
         "args:\n  MARC_SEED: {default: '1', help: the plant's seed}\n  MARC_RUN_DIR: {help: the agents' state}\n"
         "  MARC_CONTROLLER: {help: the controller file}\n"
         "mission:\n  goal: [35, 35]\n  timeout: 180s\n";
  }
  const char* env = std::getenv("MARC_CHAOS_SEEDS");
  const int seeds = std::min(env ? std::atoi(env) : MARC_CHAOS_DEFAULT_SEEDS, 10);
  ASSERT_GE(seeds, 1);
  for (int seed = 1; seed <= seeds; ++seed) {
    const fs::path run = dir / ("seed" + std::to_string(seed));
    fs::create_directories(run);
    const fs::path out = run / "chaos.out";
    marc::test::Child c({bin("marc"),
                         "chaos",
                         yaml.string(),
                         "--seed",
                         std::to_string(seed),
                         "--kills",
                         "4",
                         "--only",
                         "control.2",
                         "--duration",
                         "22",
                         "--warmup",
                         "2",
                         "--net",
                         "loss 20%",
                         "--log-dir",
                         (run / "logs").string(),
                         "--set",
                         "MARC_SEED=" + std::to_string(seed),
                         "--set",
                         "MARC_RUN_DIR=" + run.string(),
                         "--set",
                         "MARC_CONTROLLER=" + controller.string()},
                        out.string(), (run / "chaos.err").string());
    const int rc = c.wait(240s);
    const std::string o = marc::test::slurp(out.string());
    EXPECT_EQ(rc, 0) << "seed " << seed << ":\n" << o;
    EXPECT_NE(o.find("PASS mission: goal reached"), std::string::npos) << "seed " << seed << ":\n" << o;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(o, m, std::regex(R"(recovery control +n 4 +p50 +(\d+) ms +p99 +(\d+) ms)"))) << o;
    const std::string restart_p50 = m[1].str(), restart_p99 = m[2].str();
    const std::string plant = marc::test::slurp((run / "logs" / "plant.log").string());
    ASSERT_TRUE(std::regex_search(
        plant, m,
        std::regex(R"(longest gap between two commands of wheel 1\.\.4: ([0-9.]+) ([0-9.]+) ([0-9.]+) ([0-9.]+) ms)")))
        << plant;
    std::printf(
        "[standby, 20 %% loss] seed %d: wheel 2 longest gap %s ms (wheels 1/3/4: %s %s %s ms); restarted "
        "primary's recovery p50 %s / p99 %s ms\n",
        seed, m[2].str().c_str(), m[1].str().c_str(), m[3].str().c_str(), m[4].str().c_str(), restart_p50.c_str(),
        restart_p99.c_str());
    EXPECT_LT(std::stod(m[2].str()), 1300.0) << "seed " << seed << ": wheel 2 was silent longer than the target";
  }
}
#endif

// The exclusions invariant: a sensor excluded in M_r when no sensor fault was injected fails the
// run. Case 2 (enc1 off) first: its exclusion passes; then case 1 on the same planner memory,
// where enc1 is still latched and nothing was injected: the checker calls it a false exclusion
// and the run fails. Lockstep, no kills (the checker is what is tested).
TEST(MARC_CHAOS_SUITE, AnExclusionWithoutAnInjectedSensorFaultFailsTheRun) {
  const fs::path run = fs::temp_directory_path() / ("marc_chaos_excl_" + std::to_string(::getpid()));
  fs::remove_all(run);
  fs::create_directories(run);
  const auto controller = marc::test::train_controller(run);
  std::string outs[2];
  int rcs[2] = {-1, -1};
  for (int i = 0; i < 2; ++i) {
    marc::test::set_scenario_env(i == 0 ? "2" : "1", 1, run, controller);
    const fs::path out = run / ("chaos" + std::to_string(i) + ".out");
    marc::test::Child c(
        {bin("marc"), "chaos", "agents", "--kills", "0", "--domain", std::to_string(MARC_CHAOS_EXCL_DOMAIN),
         "--log-dir", (run / ("logs" + std::to_string(i))).string()},
        out.string(), (run / "chaos.err").string());
    rcs[i] = c.wait(120s);
    outs[i] = marc::test::slurp(out.string());
  }
  EXPECT_EQ(rcs[0], 0) << outs[0];
  EXPECT_NE(outs[0].find("PASS exclusions: excluded enc1 (a sensor fault was injected)"), std::string::npos) << outs[0];
  EXPECT_EQ(rcs[1], 1) << outs[1];
  EXPECT_NE(outs[1].find("FAIL exclusions: excluded enc1 but no sensor fault was injected"), std::string::npos)
      << outs[1];
  EXPECT_NE(outs[1].find("PASS mission: goal reached"), std::string::npos) << outs[1];
}

}  // namespace
