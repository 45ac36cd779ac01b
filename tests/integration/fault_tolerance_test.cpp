// Agent-level fault tolerance, first pieces (issue 6): SIGKILL of a Fast DDS process leaves no
// shared-memory files behind (SHM transport off); the planner killed mid-mission comes back
// from its SQLite memory with the latched exclusion and the mission still ends well.
// Domain ids: leased at run time (tests/support/domains.hpp).
#include <gtest/gtest.h>
#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <thread>

#include "marc/brains/memory_store.hpp"
#include "marc/bus/bus.hpp"
#include "marc/service/runtime.hpp"
#include "support/domains.hpp"
#include "support/process.hpp"
#include "support/trained.hpp"

using namespace std::chrono_literals;
namespace fs = std::filesystem;

namespace {

std::string bin(const std::string& n) { return marc::test::bin_dir() + "/" + n; }
std::string slurp(const std::filesystem::path& p) { return marc::test::slurp(p.string()); }
std::set<std::string> shm_files() {
  std::set<std::string> s;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/dev/shm", ec)) s.insert(e.path().filename().string());
  return s;
}
std::string wait_for(const std::filesystem::path& path, const std::string& re, std::chrono::seconds limit,
                     std::size_t from = 0) {
  return marc::test::wait_for_match(path.string(), re, limit, from);
}

// A realtime case-1 system of its own: plant, estimator, navigator, monitor, planner (its memory
// in `dir`, the trained controller) and control 1-4 on `vendor`, goal (35, 35). `more` adds to a
// process's entry, e.g. {"control.2", "respawn: on-failure, backoff: 1s"}.
fs::path system_file(const fs::path& dir, const std::string& name, int domain, const std::string& vendor, int seed,
                     const fs::path& controller, const std::map<std::string, std::string>& more = {}) {
  fs::path yaml = dir / (name + ".yaml");
  std::ofstream f(yaml);
  f << "version: 1\nname: " << name << "\ndomain: " << domain << "\ndds: " << vendor
    << "\nclock: realtime\nprocesses:\n";
  auto entry = [&](const std::string& n, const std::string& role, const std::string& args) {
    f << "  - {name: " << n << ", role: " << role << (args.empty() ? "" : ", args: [" + args + "]");
    if (const auto m = more.find(n); m != more.end()) f << ", " << m->second;
    f << "}\n";
  };
  entry("plant", "plant", "--case, '1', --seed, '" + std::to_string(seed) + "'");
  entry("estimator", "estimator", "");
  entry("navigator", "navigator", "");
  entry("monitor", "monitor", "");
  entry("planner", "planner",
        "--memory, '" + (dir / "planner.db").string() + "', --controller, '" + controller.string() + "'");
  for (int k = 1; k <= 4; ++k) entry("control." + std::to_string(k), "control", "--wheel, '" + std::to_string(k) + "'");
  f << "mission:\n  goal: [35, 35]\n  timeout: 120s\n";
  return yaml;
}

TEST(FaultTolerance, SigkillOfAFastDdsProcessLeavesNoSharedMemory) {
  const auto before = shm_files();
  const marc::test::DomainLease domain = marc::test::lease_domain();
  for (int i = 0; i < 3; ++i) {
    marc::test::Child p({bin("marc_bus_peer"), "alive", "--dds", "fastdds", "--domain", std::to_string(domain.id())});
    std::this_thread::sleep_for(500ms);
    p.signal(SIGKILL);
    EXPECT_EQ(p.wait(5s), 128 + SIGKILL);
  }
  const auto after = shm_files();
  std::string leaked;
  for (const auto& f : after) {
    if (!before.count(f)) leaked += f + " ";
  }
  EXPECT_TRUE(leaked.empty()) << "left in /dev/shm: " << leaked;
}

TEST(FaultTolerance, ThePlannerKilledMidMissionComesBackWithItsMemory) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_planner_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  marc::test::set_scenario_env("2", 2, dir, controller);
  const fs::path out = dir / "launch.out";
  const marc::test::DomainLease domain = marc::test::lease_domain();
  marc::test::Child sup({bin("marc"), "launch", "agents-realtime", "--domain", std::to_string(domain.id()), "--log-dir",
                         (dir / "logs").string()},
                        out.string());
  // After the planner excluded enc1 (the fault is at 5 s), kill it with SIGKILL.
  ASSERT_FALSE(wait_for(dir / "logs" / "planner.log", "action set_sensor_r: mode 3", 40s).empty())
      << slurp(dir / "logs" / "planner.log");
  const auto pid = wait_for(out, R"(planner \(planner, cyclonedds, host local\) started, pid (\d+))", 5s);
  ASSERT_FALSE(pid.empty());
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  // The supervisor restarts it; it reloads M_r from SQLite: enc1 still excluded.
  EXPECT_FALSE(wait_for(out, R"(planner \(planner, cyclonedds, host local\) started, pid \d+, restart 1)", 15s).empty())
      << slurp(out);
  EXPECT_FALSE(
      wait_for(dir / "logs" / "planner.log", R"(revision \d+\): 1 controller\(s\), excluded sensors mask 0x1)", 15s)
          .empty())
      << slurp(dir / "logs" / "planner.log");
  EXPECT_EQ(sup.wait(90s), 0) << slurp(out);
  const auto o = slurp(out);
  EXPECT_NE(o.find("reached"), std::string::npos) << o;
  EXPECT_NE(o.find("planner        planner    cyclonedds  local   stopped     1"), std::string::npos) << o;
  // The restarted planner did not order anything that undoes the exclusion.
  EXPECT_EQ(slurp(dir / "logs" / "estimator.log").find("R of enc1 = 2"), std::string::npos);
}

// The planner's failure detector (liveliness of the status writers, lease 200 ms): a control
// agent killed with SIGKILL is noticed as lost (its motor is zeroed by the plant's watchdog, one
// motor is tolerated: carry on), comes back through the supervisor and drives again; a killed
// monitor means "no fault detection" until it is back. The mission still reaches its goal.
TEST(FaultTolerance, ThePlannerNoticesKilledAgentsThroughLivelinessAndCarriesOn) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_liveness_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const fs::path out = dir / "launch.out";
  const fs::path plog = dir / "logs" / "planner.log";
  // agents-realtime, with control.2 and the monitor restarted only after 1 s: their leases
  // (200 ms) expire first, so the planner's failure detector declares them lost.
  const std::string again = "respawn: on-failure", later = "respawn: on-failure, backoff: 1s";
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const fs::path yaml = system_file(dir, "liveness", domain.id(), "cyclonedds", 5, controller,
                                    {{"estimator", again},
                                     {"navigator", again},
                                     {"monitor", later},
                                     {"planner", again},
                                     {"control.1", again},
                                     {"control.2", later},
                                     {"control.3", again},
                                     {"control.4", again}});
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--log-dir", (dir / "logs").string()}, out.string());
  ASSERT_FALSE(wait_for(plog, "action task_enable", 40s).empty()) << slurp(out);
  ASSERT_FALSE(wait_for(dir / "logs" / "navigator.log", R"(goal \d+ \(35\.00)", 20s).empty());
  std::this_thread::sleep_for(2s);  // driving
  for (const std::string who : {"control.2", "monitor"}) {
    const auto pid = wait_for(out, who + R"( \(\w+, cyclonedds, host local\) started, pid (\d+))", 5s);
    ASSERT_FALSE(pid.empty()) << slurp(out);
    const auto from = slurp(plog).size();
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
    const auto lost = wait_for(plog, "(" + who + " lost: the liveliness)", 5s, from);
    const auto dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    EXPECT_FALSE(lost.empty()) << slurp(plog);
    std::printf("[liveness] %s: kill -9 -> planner noticed (%s) after <= %.0f ms\n", who.c_str(), lost.c_str(),
                dt * 1000);
    EXPECT_LT(dt, 2.0);  // loose bound for a loaded machine (figures: docs/fault-tolerance.md)
    EXPECT_FALSE(wait_for(plog, who + " back: a new instance", 15s, from).empty()) << slurp(plog);
  }
  const auto log = slurp(plog);
  EXPECT_NE(log.find("one motor is tolerated (case 3a), carry on"), std::string::npos) << log;
  EXPECT_NE(log.find("the system runs without fault detection until it is back"), std::string::npos) << log;
  EXPECT_EQ(sup.wait(120s), 0) << slurp(out);
  const auto o = slurp(out);
  EXPECT_NE(o.find("reached"), std::string::npos) << o;
  EXPECT_NE(o.find("control.2      control    cyclonedds  local   stopped     1"), std::string::npos) << o;
  EXPECT_NE(o.find("monitor        monitor    cyclonedds  local   stopped     1"), std::string::npos) << o;
  // The restarted control agent drove again (task enable from the latched commands).
  const auto c2 = slurp(dir / "logs" / "control.2.log");
  EXPECT_GE(std::count(c2.begin(), c2.end(), '\n'), 2);
  EXPECT_NE(c2.rfind("runs controller 1"), c2.find("runs controller 1")) << c2;
}

// The failure detector on Fast DDS, in a whole system (9 participants): control.3 is killed
// at a chosen step (64k + 56, late in a monitor window) and comes back only after 1 s. The
// planner must notice within the 200 ms lease (+ 100 ms): before marc::bus asserted the status
// writers itself (manual_by_topic), Fast DDS 2.9 kept the dead writer alive while the other
// participants asserted theirs (eProsima/Fast-DDS#4373) and the planner noticed after 2.9 s,
// at the participant lease — a test with one writer (BusPairing.KilledWriterLoses...) cannot
// see that.
// The alarm hold, deterministically: right after the kill (before the loss can be noticed, and
// before the monitor's own vector of that window, due 80 ms later at step 64(k+1)) the test
// publishes the window's fault vector with f_unc raised, as the monitor does when a dead motor
// disturbs a window (chaos seed 19 of 2026-12-15). The planner holds the alarm (--alarm-hold-ms 300), takes the loss
// first, and must call the alarm explained by the outage: no learning, no shutdown, the goal reached. With
// --alarm-hold-ms 0 the planner ordered learning on it (measured, in the closing note).
TEST(FaultTolerance, OnFastDdsAKilledAgentIsNoticedWithinItsLeaseInAWholeSystem) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_lease_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const fs::path out = dir / "launch.out";
  const fs::path plog = dir / "logs" / "planner.log";
  const marc::test::DomainLease lease = marc::test::lease_domain();
  const int domain = lease.id();
  const std::string again = "respawn: on-failure";
  const fs::path yaml = system_file(dir, "hold", domain, "fastdds", 3, controller,
                                    {{"estimator", again},
                                     {"navigator", again},
                                     {"monitor", again},
                                     {"planner", again},
                                     {"control.1", again},
                                     {"control.2", again},
                                     {"control.3", "respawn: on-failure, backoff: 1s"},
                                     {"control.4", again}});
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--log-dir", (dir / "logs").string()}, out.string());
  ASSERT_FALSE(wait_for(plog, "action task_enable", 60s).empty()) << slurp(out);
  const auto pid = wait_for(out, R"(control\.3 \(\w+, fastdds, host local\) started, pid (\d+))", 10s);
  ASSERT_FALSE(pid.empty()) << slurp(out);
  // The kill, at a chosen step: a reader of the plant's tick kills control.3 from its handler.
  auto qos = std::make_shared<marc::bus::QosFile>(marc::bus::QosFile::load(marc::bus::QosFile::default_path()));
  // It plays the monitor's alarm: the planner takes a fault vector only from the monitor's role.
  marc::bus::ParticipantConfig pc{marc::bus::Vendor::kFastDds, domain, "ft-hold"};
  pc.role = "monitor";
  auto part = marc::bus::make_participant(pc, qos);
  marc::bus::Writer<marc::monitor::FaultVector> alarm_w(*part, "marc/monitor/fault_vector");
  std::atomic<std::uint64_t> killed_at{0};
  const int victim = std::stoi(pid);
  marc::bus::Reader<marc::sensors::PlantTick> ticks(
      *part, "marc/sim/tick", marc::service::topic_qos(*qos, "marc/sim/tick", marc::service::ClockMode::kRealtime), {},
      [&](const marc::sensors::PlantTick& t, const marc::bus::SampleInfo&) {
        const auto n = t.stamp().step();
        std::uint64_t none = 0;
        if (n >= 400 && n % 64 == 56 && killed_at.compare_exchange_strong(none, n)) ::kill(victim, SIGKILL);
      });
  for (int i = 0; i < 30000 && killed_at == 0; ++i) std::this_thread::sleep_for(1ms);
  ASSERT_NE(killed_at.load(), 0u) << "no plant tick reached the test";
  const std::uint64_t window = (killed_at - 1) / 64 + 1;
  {
    marc::monitor::FaultVector f;
    f.stamp(marc::service::stamp_of(window * 64));
    f.window(static_cast<std::uint32_t>(window));
    f.status({1, 1, 1, 1, 1, 1, 2});  // f_unc
    f.enabled(true);
    ASSERT_TRUE(alarm_w.write(f));
  }
  std::printf("[lease] control.3 killed at step %llu (window %llu ends at step %llu)\n",
              static_cast<unsigned long long>(killed_at.load()), static_cast<unsigned long long>(window),
              static_cast<unsigned long long>(window * 64));
  EXPECT_EQ(sup.wait(120s), 0) << slurp(out);
  const auto o = slurp(out);
  EXPECT_NE(o.find("reached"), std::string::npos) << o;
  const auto log = slurp(plog);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(log, m, std::regex(R"(step (\d+): control\.3 lost: the liveliness)"))) << log;
  const auto noticed = std::stoull(m[1].str());
  std::printf("[lease] control.3 killed at step %llu, the planner noticed at step %llu (%llu ms)\n",
              static_cast<unsigned long long>(killed_at.load()), static_cast<unsigned long long>(noticed),
              static_cast<unsigned long long>((noticed - killed_at) * 10));
  EXPECT_LE(noticed, killed_at + 30) << "the 200 ms lease did not expire in time (10 ms steps)";
  EXPECT_EQ(log.find("action safe_shutdown"), std::string::npos) << log;
  // The alarm of the window of the kill came before the loss, and was held past it.
  EXPECT_NE(log.find("alarm {1,1,1,1,1,1,2} of window " + std::to_string(window) + " (steps to " +
                     std::to_string(window * 64) + ") explained by the agent outage"),
            std::string::npos)
      << log;
  EXPECT_EQ(log.find("action start_learning"), std::string::npos) << log;
}

// A starved planner: SIGSTOP for 700 ms mid-mission (realtime, Cyclone). When it runs again
// every status lease it watches has expired at once, and the agents come back within a few
// hundred ms. The loss that would leave a side without torque is held (--loss-hold-ms 250 ms, stretched after a late
// run) instead of shutting the rover down; with --loss-hold-ms 0 this run ended in a safe shutdown (measured: NOT
// REACHED, "action safe_shutdown ... control agents of one side lost").
TEST(FaultTolerance, AStarvedPlannerThatSeesEveryLeaseExpireAtOnceDoesNotShutDown) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_starved_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const fs::path out = dir / "launch.out";
  const fs::path plog = dir / "logs" / "planner.log";
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const fs::path yaml = system_file(dir, "starved", domain.id(), "cyclonedds", 3, controller);
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--log-dir", (dir / "logs").string()}, out.string());
  ASSERT_FALSE(wait_for(plog, "action task_enable", 60s).empty()) << slurp(out);
  const auto pid = wait_for(out, R"(planner \(\w+, cyclonedds, host local\) started, pid (\d+))", 10s);
  ASSERT_FALSE(pid.empty()) << slurp(out);
  std::this_thread::sleep_for(3s);  // driving
  const int planner = std::stoi(pid);
  ASSERT_EQ(::kill(planner, SIGSTOP), 0);
  std::this_thread::sleep_for(700ms);
  ASSERT_EQ(::kill(planner, SIGCONT), 0);
  EXPECT_EQ(sup.wait(120s), 0) << slurp(out);
  const auto o = slurp(out);
  EXPECT_NE(o.find("reached"), std::string::npos) << o;
  const auto log = slurp(plog);
  // Every control agent was seen lost at once. Whether a loss completed a side (and was held)
  // depends on the order the losses and returns came in: counted, not required.
  for (const char* a : {"control.1", "control.2", "control.3", "control.4"}) {
    EXPECT_NE(log.find(std::string(a) + " lost: the liveliness"), std::string::npos) << a << "\n" << log;
  }
  int held = 0;
  const std::string tag = "lost with its partner on the same side: held";
  for (auto at = log.find(tag); at != std::string::npos; at = log.find(tag, at + 1)) ++held;
  std::printf("[starved] %d loss(es) of a side held\n", held);
  EXPECT_EQ(log.find("action safe_shutdown"), std::string::npos) << log;
  EXPECT_NE(log.find("ms late (starved of the CPU or stopped)"), std::string::npos) << log;
}

// Hot standby: control.2 runs with a standby (EXCLUSIVE ownership of wheel 2's commands,
// strength 100 against 50). The primary is killed for good (respawn never): the plant takes the
// standby's commands once the primary's liveliness lease (35 ms) runs out, the mission reaches
// its goal, and the plant's longest silence on wheel 2 is the failover gap.
void standby_takes_over(const std::string& vendor) {
  const marc::test::DomainLease lease = marc::test::lease_domain();
  const int domain = lease.id();
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_standby_" + vendor + "_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const fs::path yaml = system_file(dir, "standby", domain, vendor, 2, controller, {{"control.2", "standby: true"}});
  const fs::path out = dir / "launch.out";
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--log-dir", (dir / "logs").string()}, out.string());
  ASSERT_FALSE(wait_for(dir / "logs" / "navigator.log", R"(goal \d+ \(35\.00)", 40s).empty()) << slurp(out);
  const auto standby =
      wait_for(out, R"(control\.2\.standby \(control, )" + vendor + R"(, host local\) started, pid (\d+))", 5s);
  ASSERT_FALSE(standby.empty()) << slurp(out);
  EXPECT_FALSE(wait_for(dir / "logs" / "control.2.standby.log", "runs controller 1", 20s).empty());
  std::this_thread::sleep_for(3s);  // driving
  const auto pid = wait_for(out, R"(control\.2 \(control, )" + vendor + R"(, host local\) started, pid (\d+))", 5s);
  ASSERT_FALSE(pid.empty()) << slurp(out);
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  EXPECT_EQ(sup.wait(120s), 0) << slurp(out);
  const auto o = slurp(out);
  EXPECT_NE(o.find("reached"), std::string::npos) << o;
  char row[96];
  std::snprintf(row, sizeof row, "control.2      control    %-11s local   failed", vendor.c_str());
  EXPECT_NE(o.find(row), std::string::npos) << o;  // never respawned
  const auto plant = slurp(dir / "logs" / "plant.log");
  std::smatch m;
  ASSERT_TRUE(std::regex_search(plant, m, std::regex(R"(wheel 1\.\.4: ([0-9.]+) ([0-9.]+) ([0-9.]+) ([0-9.]+) ms)")))
      << plant;
  const double gap = std::stod(m[2].str());
  std::printf("[standby] %s: wheel 2: longest command gap %.1f ms (failover), wheels 1/3/4: %s %s %s ms\n",
              vendor.c_str(), gap, m[1].str().c_str(), m[3].str().c_str(), m[4].str().c_str());
  EXPECT_GT(gap, 20.0);   // the kill was seen: more than two periods without wheel 2's commands
  EXPECT_LT(gap, 250.0);  // and the standby took over (target 50 ms: docs/fault-tolerance.md)
}

TEST(FaultTolerance, AHotStandbyTakesOverTheWheelOfAKilledControlAgent) { standby_takes_over("cyclonedds"); }

// The same on Fast DDS, whose AUTOMATIC liveliness kept a killed writer alive while other
// participants asserted theirs (eProsima/Fast-DDS#4373): the failover must not wait for the
// 3 s participant lease.
TEST(FaultTolerance, OnFastDdsAHotStandbyTakesOverTheWheelOfAKilledControlAgent) { standby_takes_over("fastdds"); }

// Both control agents of the left side killed, one of them with a hot standby: wheel 2 is still
// driven (by control.2.standby), so the left side has torque and the planner must not take it
// for case 3c. control.2 is killed for good; once the planner has seen it lost, control.1 is
// killed and restarted by the supervisor 1 s later. The planner holds control.1's loss, sees the
// side still driven when the hold falls due, holds it again, and never shuts down; the goal is
// reached. Before 2026-12-18 the planner shut down here (the loss hold handed control.1's loss
// to the rules after 250 ms). Realtime, Cyclone.
TEST(FaultTolerance, BothAgentsOfASideKilledWithAHotStandbyOnOneIsNoSideWithoutTorque) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_driven_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  const marc::test::DomainLease domain = marc::test::lease_domain();
  const fs::path yaml =
      system_file(dir, "driven", domain.id(), "cyclonedds", 2, controller,
                  {{"control.2", "standby: true"}, {"control.1", "respawn: on-failure, backoff: 1s"}});
  const fs::path out = dir / "launch.out", plog = dir / "logs" / "planner.log";
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--log-dir", (dir / "logs").string()}, out.string());
  ASSERT_FALSE(wait_for(dir / "logs" / "navigator.log", R"(goal \d+ \(35\.00)", 40s).empty()) << slurp(out);
  EXPECT_FALSE(wait_for(dir / "logs" / "control.2.standby.log", "runs controller 1", 20s).empty());
  std::this_thread::sleep_for(3s);  // driving
  const auto pid2 = wait_for(out, R"(control\.2 \(control, cyclonedds, host local\) started, pid (\d+))", 5s);
  const auto pid1 = wait_for(out, R"(control\.1 \(control, cyclonedds, host local\) started, pid (\d+))", 5s);
  ASSERT_FALSE(pid2.empty() || pid1.empty()) << slurp(out);
  ASSERT_EQ(::kill(std::stoi(pid2), SIGKILL), 0);
  ASSERT_FALSE(wait_for(plog, R"(control\.2 lost: control agent 2 lost)", 5s).empty()) << slurp(plog);
  ASSERT_EQ(::kill(std::stoi(pid1), SIGKILL), 0);
  EXPECT_FALSE(wait_for(plog, "control.1 lost with its partner on the same side: held", 5s).empty()) << slurp(plog);
  EXPECT_FALSE(wait_for(plog, "control.1 still lost after the loss hold, but its side is still driven", 5s).empty())
      << slurp(plog);
  EXPECT_FALSE(wait_for(plog, R"(control\.1 back after \d+ ms, within the loss hold)", 10s).empty()) << slurp(plog);
  EXPECT_EQ(sup.wait(120s), 0) << slurp(out);
  const auto o = slurp(out);
  EXPECT_NE(o.find("reached"), std::string::npos) << o;
  const auto p = slurp(plog);
  EXPECT_EQ(p.find("safe_shutdown"), std::string::npos) << p;
}

TEST(FaultTolerance, TheEstimatorKilledMidMissionRejoinsFromTheNextFix) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_estimator_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const fs::path out = dir / "launch.out";
  const marc::test::DomainLease domain = marc::test::lease_domain();
  marc::test::Child sup({bin("marc"), "launch", "fbl-realtime", "--domain", std::to_string(domain.id()), "--log-dir",
                         (dir / "logs").string()},
                        out.string());
  const auto pid = wait_for(out, R"(estimator \(estimator, fastdds, host local\) started, pid (\d+))", 20s);
  ASSERT_FALSE(pid.empty()) << slurp(out);
  // Mid-run: 5 s after the navigator took the goal (under load the goal can come late).
  ASSERT_FALSE(wait_for(dir / "logs" / "navigator.log", R"(goal \d+ \(35\.00, 35\.00\))", 30s).empty());
  std::this_thread::sleep_for(5s);
  // In realtime the plant runs before the first estimator is up, so that one too may log a
  // join (near the start); only what the restarted instance writes counts.
  const auto before_kill = slurp(dir / "logs" / "estimator.log").size();
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  const auto joined =
      wait_for(dir / "logs" / "estimator.log", R"(joined a running system: initialised from the fix at \(([0-9.]+), )",
               20s, before_kill);
  ASSERT_FALSE(joined.empty()) << slurp(dir / "logs" / "estimator.log");
  EXPECT_GT(std::stod(joined), 1.0);  // not the initial state (0, 0)
  EXPECT_EQ(sup.wait(90s), 0) << slurp(out);
  const auto o = slurp(out);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(o, m, std::regex(R"(reached +[0-9.]+ s +([0-9.]+) m)"))) << o;
  EXPECT_LT(std::stod(m[1].str()), 1.0) << o;
  EXPECT_NE(o.find("estimator      estimator  fastdds     local   stopped     1"), std::string::npos) << o;
}

// The monitor killed in a lockstep run (case 2, after its first alarm): the restarted instance
// matches the plant's, the estimator's and the navigator's writers one after the other, so its
// first steps are partial; it starts at the first whole step (it used to wait 4096 steps for a
// step that could not complete any more, and analysed nothing for the rest of the mission),
// restores its networks from --state, publishes again the last fault vector saved there, begins
// at the next window boundary (windows are steps 64(w-1)+1 .. 64w) and flags the switched-off
// encoder again.
TEST(FaultTolerance, TheMonitorKilledInALockstepRunResumesAfterItsLastWindowAndDetectsAgain) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_monitor_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const auto controller = marc::test::train_controller(dir);
  marc::test::set_scenario_env("2", 3, dir, controller);
  const fs::path out = dir / "launch.out";
  const fs::path log = dir / "logs" / "monitor.log";
  const marc::test::DomainLease domain = marc::test::lease_domain();
  marc::test::Child sup(
      {bin("marc"), "launch", "agents", "--domain", std::to_string(domain.id()), "--log-dir", (dir / "logs").string()},
      out.string());
  const auto pid = wait_for(out, R"(monitor \(monitor, cyclonedds, host local\) started, pid (\d+))", 20s);
  ASSERT_FALSE(pid.empty()) << slurp(out);
  const auto alarm = wait_for(log, R"(window (\d+): fault vector \[2 )", 60s);
  ASSERT_FALSE(alarm.empty()) << slurp(log);
  const auto before_kill = slurp(log).size();
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  // It resumes after the last window the killed one analysed (the writers' history brings
  // that window's steps again: they are not learned twice).
  const auto resumed = wait_for(log, R"(resuming after step (\d+) )", 30s, before_kill);
  ASSERT_FALSE(resumed.empty()) << slurp(log).substr(before_kill);
  EXPECT_GE(std::stoul(resumed), 64u * std::stoul(alarm)) << "the restarted monitor began before the alarm's window";
  EXPECT_FALSE(wait_for(log, R"(restored the networks from)", 1s, before_kill).empty());
  // Before anything else it published again the last fault vector the killed one had saved:
  // the alarm's window or a later one.
  const auto again = wait_for(log, R"(re-published the restored output of window (\d+) )", 1s, before_kill);
  ASSERT_FALSE(again.empty()) << slurp(log).substr(before_kill);
  EXPECT_GE(std::stoul(again), std::stoul(alarm));
  EXPECT_EQ(sup.wait(120s), 0) << slurp(out);
  const auto after = slurp(log).substr(before_kill);
  EXPECT_NE(after.find("fault vector [2 "), std::string::npos) << after;  // enc1 flagged again
  std::smatch m;
  // Its windows are the original's: window w ends at step 64 w, whenever the monitor started.
  ASSERT_TRUE(std::regex_search(after, m, std::regex(R"(step (\d+): window (\d+): fault vector)"))) << after;
  EXPECT_EQ(std::stoul(m[1].str()), 64 * std::stoul(m[2].str())) << after;
  ASSERT_TRUE(std::regex_search(after, m, std::regex(R"(summary: steps (\d+), windows (\d+))"))) << after;
  EXPECT_GT(std::stoul(m[1].str()), 640u) << after;  // it analysed the rest of the mission
  EXPECT_NE(slurp(out).find("reached"), std::string::npos) << slurp(out);
}

// Hot standby of the planner (planner: standby: true): planner.standby mirrors M_s and M_r
// from the primary's outputs into its own memory; the primary is killed after it latched the
// exclusion of enc1 (case 2); the standby takes the role within the liveliness lease with the
// exclusion in its memory; the supervisor restarts the primary (after 2 s: a restart within the
// lease is no outage, the restarted primary just goes on), which takes the role back
// (handback) once it has mirrored what the standby published; the mission reaches its goal
// and nothing ever un-excludes enc1.
TEST(FaultTolerance, AHotStandbyPlannerTakesOverWithTheLatchedExclusionAndHandsBack) {
  const fs::path dir = fs::temp_directory_path() / ("marc_ft_planner_standby_" + std::to_string(::getpid()));
  fs::create_directories(dir / "logs");
  const auto controller = marc::test::train_controller(dir);
  std::string sys = marc::test::slurp(MARC_SYSTEMS_DIR "/agents-realtime.yaml");
  const std::string from = "  - {name: planner, role: planner, respawn: on-failure,";
  ASSERT_NE(sys.find(from), std::string::npos);
  sys.replace(sys.find(from), from.size(),
              "  - {name: planner, role: planner, respawn: on-failure, standby: true, backoff: 2s,");
  const fs::path yaml = dir / "standby.yaml";
  std::ofstream(yaml) << sys;
  marc::test::set_scenario_env("2", 2, dir, controller);
  const fs::path out = dir / "launch.out";
  const marc::test::DomainLease domain = marc::test::lease_domain();
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--domain", std::to_string(domain.id()), "--log-dir",
                         (dir / "logs").string()},
                        out.string());
  const fs::path primary = dir / "logs" / "planner.log", standby = dir / "logs" / "planner.standby.log";
  ASSERT_FALSE(wait_for(primary, "action set_sensor_r: mode 3", 40s).empty()) << slurp(primary);
  ASSERT_FALSE(wait_for(standby, R"(mirrored system config \d+ \(excluded mask 0x1\))", 10s).empty()) << slurp(standby);
  EXPECT_EQ(slurp(standby).find("active:"), std::string::npos) << "the standby acted while the primary lived";
  const auto pid = wait_for(out, R"(planner \(planner, cyclonedds, host local\) started, pid (\d+))", 5s);
  ASSERT_FALSE(pid.empty());
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  EXPECT_FALSE(wait_for(standby, R"(active: planner lost)", 10s).empty()) << slurp(standby);
  EXPECT_FALSE(wait_for(standby, R"(controller\(s\), excluded sensors mask 0x1)", 5s).empty()) << slurp(standby);
  // The restarted primary takes the role back; the standby stands by again.
  const auto before = slurp(primary).size();
  EXPECT_FALSE(wait_for(primary, R"(active: taking the role back from planner\.standby)", 20s, before).empty())
      << slurp(primary).substr(before);
  EXPECT_FALSE(wait_for(standby, R"(standing by: planner is active with strength 100)", 10s).empty()) << slurp(standby);
  EXPECT_EQ(sup.wait(120s), 0) << slurp(out);
  EXPECT_NE(slurp(out).find("reached"), std::string::npos) << slurp(out);
  EXPECT_EQ(slurp(dir / "logs" / "estimator.log").find("R of enc1 = 2"), std::string::npos);
  marc::brains::MemoryStore st(dir / "planner.db.standby");
  EXPECT_TRUE(st.integrity_ok());
  EXPECT_TRUE(st.load_resources().excluded[0]);
  EXPECT_EQ(st.list_controllers().size(), 1u);
}

// The planner's mode across its restart: killed with SIGKILL in the middle of a learning
// session it ordered (lockstep Cyclone, the session of Agents.AnOrderedLearningSession…), the
// planner is restarted by the supervisor in the same launch, finds mode learning and the order
// in its SQLite memory, sends the order again with its own sequence number (a duplicate for the
// navigator and the four agents: the session goes on, no second one), takes the four parts of
// that session (from the learned topic's history when it ended while the planner was down),
// stores the controller and resumes the task with it; killed again, it comes back running that
// controller. With `--resume never` (a restart taken for a new mission, the behaviour before)
// the session's result was never stored (docs/fault-tolerance.md).
void planner_killed_mid_learning(const std::string& vendor) {
  const marc::test::DomainLease lease = marc::test::lease_domain();
  const int domain = lease.id();
  const fs::path dir =
      fs::temp_directory_path() / ("marc_ft_planner_learning_" + vendor + "_" + std::to_string(::getpid()));
  fs::create_directories(dir / "logs");
  const auto controller = marc::test::train_controller(dir);
  const auto yaml = dir / "learn.yaml";
  {
    std::ofstream f(yaml);
    f << "version: 1\nname: learn\ndomain: " << domain << "\ndds: " << vendor
      << "\nclock: lockstep\nprocesses:\n"
         "  - {name: plant, role: plant, args: [--case, '1', --seed, '4']}\n"
         "  - {name: estimator, role: estimator}\n"
         "  - {name: navigator, role: navigator, args: [--learn-horizon, '300', --learn-test-every, '1', "
         "--learn-no-test-first]}\n"
         "  - {name: monitor, role: monitor}\n"
         "  - {name: planner, role: planner, respawn: on-failure, backoff: 1s, args: [--memory, '"
      << (dir / "planner.db").string() << "', --controller, '" << controller.string()
      << "', --xi-v, '0.06', --xi-omega, '0.6']}\n";
    for (int k = 1; k <= 4; ++k) {
      f << "  - {name: control." << k << ", role: control, args: [--wheel, '" << k << "']}\n";
    }
  }
  const fs::path out = dir / "launch.out", planner = dir / "logs" / "planner.log";
  marc::test::Child sup({bin("marc"), "launch", yaml.string(), "--no-mission", "--log-dir", (dir / "logs").string()},
                        out.string(), (dir / "launch.err").string());
  ASSERT_FALSE(wait_for(planner, "action task_enable", 30s).empty()) << slurp(dir / "launch.err");
  marc::test::Child op(
      {bin("marc"), "operator", "learn", "--budget", "60", "--reason", "ft test", "--domain", std::to_string(domain)},
      (dir / "operator.out").string(), (dir / "operator.err").string());
  EXPECT_EQ(op.wait(30s), 0) << slurp(dir / "operator.err");
  ASSERT_FALSE(wait_for(dir / "logs" / "control.1.log", "learning session 1 begins", 60s).empty())
      << slurp(dir / "logs" / "control.1.log");
  const auto pid = wait_for(out, "planner \\(planner, " + vendor + R"(, host local\) started, pid (\d+))", 5s);
  ASSERT_FALSE(pid.empty()) << slurp(out);
  const auto killed_at = slurp(planner).size();
  ASSERT_EQ(::kill(std::stoi(pid), SIGKILL), 0);
  EXPECT_FALSE(
      wait_for(out, "planner \\(planner, " + vendor + R"(, host local\) started, pid \d+, restart 1)", 15s).empty())
      << slurp(out);
  // The restarted planner resumes the stored mode and the order.
  const auto resumed = wait_for(
      planner, R"(stored mode learning \(launch '[^']+'\) resumed: a restart, learning order (\d+))", 15s, killed_at);
  ASSERT_FALSE(resumed.empty()) << slurp(planner).substr(killed_at);
  EXPECT_FALSE(wait_for(planner, "learning order " + resumed + " of step \\d+ again", 5s, killed_at).empty());
  // The session's result, stored and run by the restarted planner.
  EXPECT_FALSE(wait_for(planner, "learned controller from the 4 control agents, session 1", 120s, killed_at).empty())
      << slurp(planner).substr(killed_at) << slurp(dir / "logs" / "navigator.log");
  EXPECT_FALSE(wait_for(planner, "g2: resume the task with 2", 30s, killed_at).empty())
      << slurp(planner).substr(killed_at);
  EXPECT_FALSE(wait_for(dir / "logs" / "control.1.log", "runs controller 2", 30s).empty());
  // Killed again while it runs the learned controller: it comes back running controller 2, not
  // the default controller 1 that a start would send.
  const auto pid2 =
      wait_for(out, "planner \\(planner, " + vendor + R"(, host local\) started, pid (\d+), restart 1)", 5s);
  ASSERT_FALSE(pid2.empty()) << slurp(out);
  const auto killed2_at = slurp(planner).size();
  const auto ctl_at = slurp(dir / "logs" / "control.1.log").size();
  ASSERT_EQ(::kill(std::stoi(pid2), SIGKILL), 0);
  EXPECT_FALSE(wait_for(planner, "resume: mode running with controller 2", 20s, killed2_at).empty())
      << slurp(out) << slurp(planner).substr(killed2_at);
  EXPECT_FALSE(wait_for(planner, R"(action task_enable\(g2\): g2: run the task with 2)", 5s, killed2_at).empty());
  EXPECT_FALSE(wait_for(dir / "logs" / "control.1.log", "from planner: task_enable", 10s, ctl_at).empty());
  EXPECT_EQ(slurp(dir / "logs" / "control.1.log").substr(ctl_at).find("runs controller 1"), std::string::npos);
  sup.signal(SIGTERM);
  EXPECT_EQ(sup.wait(60s), 0) << slurp(out) << slurp(dir / "launch.err");
  // One session: the order sent again was a duplicate for the navigator and for every agent.
  const auto nav = slurp(dir / "logs" / "navigator.log");
  EXPECT_NE(nav.find("session 1 converged"), std::string::npos) << nav;
  EXPECT_EQ(nav.find("learning session 2"), std::string::npos) << nav;
  for (int k = 1; k <= 4; ++k) {
    const auto ctl = slurp(dir / "logs" / ("control." + std::to_string(k) + ".log"));
    EXPECT_EQ(ctl.find("learning session 2"), std::string::npos) << "control." << k << ":\n" << ctl;
    // No task_enable between the order and the session's end (a restarted planner's start
    // would have dropped the order).
    const auto order = ctl.find("from planner: learn (");
    const auto end = ctl.find("learning session 1 converged");
    ASSERT_NE(order, std::string::npos) << ctl;
    ASSERT_NE(end, std::string::npos) << ctl;
    EXPECT_EQ(ctl.substr(order, end - order).find("task_enable"), std::string::npos) << "control." << k << ":\n" << ctl;
  }
  marc::brains::MemoryStore st(dir / "planner.db");
  EXPECT_TRUE(st.integrity_ok());
  ASSERT_TRUE(st.get_controller("2").has_value());
  EXPECT_EQ(st.get_controller("2")->provenance.parent_id, "1");
  ASSERT_TRUE(st.load_mode().has_value());
  EXPECT_EQ(st.load_mode()->mode, marc::brains::PlannerMode::kRunning);
  EXPECT_EQ(st.load_mode()->active_controller, "2");
}
TEST(FaultTolerance, ThePlannerKilledMidLearningResumesTheSessionAndStoresItsResult) {
  planner_killed_mid_learning("cyclonedds");
}
TEST(FaultTolerance, OnFastDdsThePlannerKilledMidLearningResumesTheSessionAndStoresItsResult) {
  planner_killed_mid_learning("fastdds");
}

}  // namespace
