// marc chaos as plan -> run -> check: the seeded plan (pure), each invariant on synthetic run
// records (one passing and one failing record each), and the report's JSON.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <set>
#include <string>

#include "marc/bus/qos.hpp"
#include "marc/launch/chaos.hpp"
#include "marc/launch/netlab.hpp"
#include "marc/launch/system.hpp"

using namespace marc;
using namespace std::chrono_literals;
using launch::ChaosOptions;
using launch::ChaosPlan;
using launch::ChaosRun;
using launch::make_plan;

namespace {

// Five killable processes, the plant (never killed) and a tool without respawn (never killed).
launch::SystemSpec five() {
  return launch::parse_system(R"(processes:
  - {name: plant, role: plant, respawn: on-failure}
  - {name: estimator, role: estimator, respawn: on-failure}
  - {name: navigator, role: navigator, respawn: on-failure}
  - {name: planner, role: planner, respawn: on-failure}
  - {name: control.1, role: control, args: [--wheel, "1"], respawn: on-failure}
  - {name: control.2, role: control, args: [--wheel, "2"], respawn: on-failure}
  - {name: tool, role: tool, exec: /bin/true}
)",
                              "five.yaml");
}

ChaosOptions options(std::uint64_t seed, int kills) {
  ChaosOptions o;
  o.seed = seed;
  o.kills = kills;
  o.warmup = 2000ms;
  o.duration = 12000ms;
  return o;
}

std::string plan_error(const launch::SystemSpec& spec, const ChaosOptions& o) {
  try {
    (void)make_plan(spec, o);
  } catch (const bus::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(ChaosPlan, TheSameSeedGivesTheSameScheduleAndAnotherSeedAnother) {
  const auto spec = five();
  const auto a = make_plan(spec, options(7, 12));
  const auto b = make_plan(spec, options(7, 12));
  EXPECT_EQ(a.to_json(), b.to_json());
  EXPECT_EQ(a.text(), b.text());
  const auto c = make_plan(spec, options(8, 12));
  EXPECT_NE(a.to_json(), c.to_json());
}

TEST(ChaosPlan, KillsAreTheCountInTheSpanOnlyOfEligibleProcessesEachOnceBeforeAnyTwice) {
  const auto spec = five();
  const std::set<std::string> eligible{"estimator", "navigator", "planner", "control.1", "control.2"};
  for (std::uint64_t seed = 1; seed <= 50; ++seed) {
    for (const int n : {0, 1, 3, 5, 11}) {
      const auto p = make_plan(spec, options(seed, n));
      ASSERT_EQ(p.kills.size(), static_cast<std::size_t>(n)) << seed;
      EXPECT_EQ(p.eligible, (std::vector<std::string>{"estimator", "navigator", "planner", "control.1", "control.2"}));
      std::set<std::string> round;
      for (std::size_t i = 0; i < p.kills.size(); ++i) {
        const auto& k = p.kills[i];
        EXPECT_GE(k.at, 2000ms) << seed;   // no kill in the warm-up
        EXPECT_LE(k.at, 12000ms) << seed;  // nor after the duration
        if (i > 0) {
          EXPECT_GT(k.at, p.kills[i - 1].at) << seed;
        }
        EXPECT_TRUE(eligible.count(k.process)) << k.process;
        EXPECT_EQ(k.role, k.process.rfind("control", 0) == 0 ? "control" : k.process);
        // Kill i falls in its own slot i of the span: [i + 0.25, i + 0.75] / n.
        const double slot = 10.0 / n;
        EXPECT_GE(k.at_s(), 2.0 + slot * (static_cast<double>(i) + 0.25) - 1e-9);
        EXPECT_LE(k.at_s(), 2.0 + slot * (static_cast<double>(i) + 0.75) + 1e-9);
        if (round.size() == eligible.size()) round.clear();
        EXPECT_TRUE(round.insert(k.process).second) << "seed " << seed << ": " << k.process << " twice in a round";
      }
    }
  }
}

TEST(ChaosPlan, OnlyTheProcessesOfOnlyAreKilled) {
  const auto spec = five();
  auto o = options(3, 9);
  o.only = {"navigator", "control.2"};
  const auto p = make_plan(spec, o);
  EXPECT_EQ(p.eligible, (std::vector<std::string>{"navigator", "control.2"}));
  ASSERT_EQ(p.kills.size(), 9u);
  for (const auto& k : p.kills) {
    EXPECT_TRUE(k.process == "navigator" || k.process == "control.2") << k.process;
  }
}

TEST(ChaosPlan, OptionsThatCannotRunAreRefusedBeforeAnythingStarts) {
  const auto spec = five();
  auto o = options(1, -1);
  EXPECT_EQ(plan_error(spec, o), "chaos: --kills must be >= 0");
  o = options(1, 2);
  o.duration = 2000ms;
  EXPECT_EQ(plan_error(spec, o), "chaos: --duration must be longer than the warm-up (2000 ms)");
  o = options(1, 2);
  o.only = {"plant"};
  EXPECT_EQ(plan_error(spec, o),
            "chaos: --only plant: no such process with respawn: on-failure on host local in five.yaml");
  o.only = {"tool"};
  EXPECT_NE(plan_error(spec, o).find("--only tool: no such process"), std::string::npos);
  const auto nothing =
      launch::parse_system("processes:\n  - {name: plant, role: plant, respawn: on-failure}\n", "p.yaml");
  EXPECT_EQ(plan_error(nothing, options(1, 1)),
            "chaos: p.yaml has no process with respawn: on-failure to kill (the plant is never killed)");
  EXPECT_EQ(plan_error(nothing, options(1, 0)), "");  // no kill asked: a run of the mission alone
  o = options(1, 2);
  o.net = {launch::parse_net_fault("partition far 2s")};
  EXPECT_EQ(plan_error(spec, o),
            "chaos: --net 'partition far 2s': no host 'far' in five.yaml (one host: each process is one; valid: plant, "
            "estimator, navigator, planner, control.1, control.2, tool)");
  o.net = {launch::parse_net_fault("partition planner 10s")};
  EXPECT_EQ(plan_error(spec, o),
            "chaos: --net 'partition planner 10s': the partition must be shorter than --duration minus --warmup");
}

TEST(ChaosPlan, NetworkFaultsHoldOverTheSpanAPartitionAtASeededTimeAndTheKillsStayTheSame) {
  const auto spec = five();
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    auto o = options(seed, 4);
    const auto bare = make_plan(spec, o);
    o.net = {launch::parse_net_fault("loss 10%"), launch::parse_net_fault("partition control.2 3s")};
    const auto p = make_plan(spec, o);
    ASSERT_EQ(p.kills.size(), bare.kills.size());
    for (std::size_t i = 0; i < p.kills.size(); ++i) {
      EXPECT_EQ(p.kills[i].at, bare.kills[i].at);
      EXPECT_EQ(p.kills[i].process, bare.kills[i].process);
    }
    ASSERT_EQ(p.net.size(), 4u);
    for (std::size_t i = 1; i < p.net.size(); ++i) {
      EXPECT_LE(p.net[i - 1].at, p.net[i].at);
    }
    std::chrono::nanoseconds loss_on{-1}, loss_off{-1}, cut_on{-1}, cut_off{-1};
    for (const auto& e : p.net) (e.fault == 0 ? (e.on ? loss_on : loss_off) : (e.on ? cut_on : cut_off)) = e.at;
    EXPECT_EQ(loss_on, 2000ms);
    EXPECT_EQ(loss_off, 12000ms);
    EXPECT_GE(cut_on, 2000ms);
    EXPECT_LE(cut_off, 12000ms);
    EXPECT_EQ(cut_off - cut_on, 3000ms);
  }
}

// The schedule is the one marc chaos drew before the plan was a step of its own: seed 19 of the
// 2026-12-15/18 soaks (agents-realtime --kills 8 --duration 22 --warmup 2) killed control.4 at
// 15.62 s and control.3 at 21.01 s (docs/fault-tolerance.md; a kill is done at the supervisor's
// next wake-up, within milliseconds of its planned time).
TEST(ChaosPlan, Seed19OfTheSoaksHasTheKillsTheDocsRecorded) {
  const auto spec = launch::load_system(launch::resolve_system("agents-realtime"));
  ChaosOptions o;
  o.seed = 19;
  o.kills = 8;
  o.duration = 22000ms;
  o.warmup = 2000ms;
  const auto p = make_plan(spec, o);
  ASSERT_EQ(p.kills.size(), 8u);
  const auto at = [&](const std::string& name) {
    for (const auto& k : p.kills) {
      if (k.process == name) return k.at_s();
    }
    return -1.0;
  };
  EXPECT_NEAR(at("control.4"), 15.62, 0.02) << p.text();
  EXPECT_NEAR(at("control.3"), 21.01, 0.02) << p.text();
}

TEST(ChaosPlan, TheTextAndTheJsonShowTheSchedule) {
  auto o = options(5, 2);
  o.net = {launch::parse_net_fault("delay 2ms")};
  o.allow_shutdown = true;
  const auto p = make_plan(five(), o);
  const auto t = p.text();
  EXPECT_EQ(t.rfind("chaos plan: seed 5, 2 kill(s) in [2.00 s, 12.00 s] of five.yaml\n", 0), 0u) << t;
  EXPECT_NE(t.find("eligible: estimator, navigator, planner, control.1, control.2\n"), std::string::npos) << t;
  EXPECT_NE(t.find("a safe shutdown is a correct end"), std::string::npos) << t;
  EXPECT_NE(t.find("\n1    "), std::string::npos) << t;
  EXPECT_NE(t.find("\n2    "), std::string::npos) << t;
  EXPECT_NE(t.find("net  delay 2ms                    on  at    2.00 s\n"), std::string::npos) << t;
  EXPECT_NE(t.find("net  delay 2ms                    off at   12.00 s\n"), std::string::npos) << t;
  const auto j = nlohmann::json::parse(p.to_json());
  EXPECT_EQ(j["seed"], 5);
  EXPECT_EQ(j["warmup_s"], 2.0);
  EXPECT_EQ(j["duration_s"], 12.0);
  EXPECT_EQ(j["allow_shutdown"], true);
  ASSERT_EQ(j["kills"].size(), 2u);
  EXPECT_EQ(j["kills"][0]["process"], p.kills[0].process);
  EXPECT_DOUBLE_EQ(j["kills"][0]["at_s"].get<double>(), p.kills[0].at_s());
  ASSERT_EQ(j["net"].size(), 2u);
  EXPECT_EQ(j["net"][0]["fault"], "delay 2ms");
  EXPECT_EQ(j["net"][0]["on"], true);
  EXPECT_EQ(j["faults"], nlohmann::json::array({"delay 2ms"}));
}

// ---- the invariants on synthetic runs ---------------------------------------------------------

launch::KillRecord kill(const std::string& p, const std::string& role, double at, double rec) {
  launch::KillRecord k;
  k.process = p;
  k.role = role;
  k.pid = 100;
  k.at_s = at;
  k.recovery_ms = rec;
  return k;
}

launch::AgentAtEnd agent(const std::string& p, const std::string& role, double age = 0.1,
                         agents::AgentMode mode = agents::AgentMode::MODE_RUNNING, std::uint32_t active = 1) {
  launch::AgentAtEnd a;
  a.process = p;
  a.role = role;
  a.seen = true;
  a.status_age_s = age;
  a.mode = mode;
  a.active_controller = active;
  return a;
}

// A run where everything held.
ChaosRun good_run() {
  ChaosRun r;
  r.outcome.reached = true;
  r.kills = {kill("estimator", "estimator", 3.5, 150), kill("control.1", "control", 6.25, 180)};
  r.agents = {agent("estimator", "estimator"), agent("planner", "planner"), agent("control.1", "control"),
              agent("control.2", "control")};
  launch::MemoryAtEnd m;
  m.path = "/tmp/planner.db";
  m.stored = {"1", "2"};
  m.excluded = std::vector<bool>(6, false);
  r.memory = m;
  r.published_controllers = {1, 2};
  r.shm_before = {"fastrtps_port7411"};
  r.shm_after = {"fastrtps_port7411"};
  return r;
}

ChaosPlan plan_of(bool allow_shutdown = false) {
  ChaosPlan p;
  p.seed = 1;
  p.allow_shutdown = allow_shutdown;
  return p;
}

TEST(ChaosCheck, MissionHoldsForTheGoalAnAllowedShutdownOrASideReallyWithoutTorque) {
  auto r = good_run();
  EXPECT_TRUE(launch::check_mission(plan_of(), r).ok);
  EXPECT_EQ(launch::check_mission(plan_of(), r).detail, "goal reached");
  EXPECT_EQ(launch::check_mission(plan_of(), r).name, "mission");

  r.outcome.reached = false;
  auto v = launch::check_mission(plan_of(), r);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.detail, "neither the goal nor a shutdown");

  r.outcome.shutdown = true;
  r.outcome.shutdown_reason = "learning failed";
  r.outcome.actions = "learn, shutdown";
  v = launch::check_mission(plan_of(), r);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.detail,
            "safe shutdown ordered by the planner (not a correct end here: pass --allow-shutdown for a case that must "
            "shut down); planner: learn, shutdown");
  EXPECT_TRUE(launch::check_mission(plan_of(true), r).ok);

  // "one side lost" is correct only when the kills really left that side without torque.
  r.outcome.shutdown_reason = "control agents of one side lost";
  r.outcome.actions.clear();
  EXPECT_FALSE(launch::check_mission(plan_of(), r).ok);
  r.side_down = launch::SideDown{21.01, "right", "control.4 killed at 15.62 s, control.3 killed at 21.01 s"};
  v = launch::check_mission(plan_of(), r);
  EXPECT_TRUE(v.ok);
  EXPECT_EQ(v.detail,
            "safe shutdown ordered by the planner, correct: the kills left the right side without torque at 21.01 s "
            "(control.4 killed at 15.62 s, control.3 killed at 21.01 s)");
}

TEST(ChaosCheck, RecoveredHoldsOnlyWhenEveryKilledProcessCameBack) {
  auto r = good_run();
  auto v = launch::check_recovered(r);
  EXPECT_TRUE(v.ok);
  EXPECT_EQ(v.name, "recovered");
  EXPECT_EQ(v.detail, "2 kill(s), every process back");
  r.kills.push_back(kill("control.2", "control", 9.0, -1));
  v = launch::check_recovered(r);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.detail, "no new output from control.2 killed at 9.00 s");
}

TEST(ChaosCheck, AgentsHoldWhenEveryAgentIsAliveAndTheControlAgentsAgree) {
  auto r = good_run();
  auto v = launch::check_agents(r);
  EXPECT_TRUE(v.ok);
  EXPECT_EQ(v.name, "agents");

  auto missing = good_run();
  missing.agents[1].seen = false;
  missing.agents[0].status_age_s = 3.5;  // its last status more than 3 s before the end
  v = launch::check_agents(missing);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.detail, "no live status from estimator, planner; ");

  auto disagree = good_run();
  disagree.agents[3].active_controller = 2;
  v = launch::check_agents(disagree);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.detail, "disagree on mode/controller: control.2");
  disagree.outcome.shutdown = true;  // after a shutdown they need not agree
  EXPECT_TRUE(launch::check_agents(disagree).ok);
}

TEST(ChaosCheck, MemoryHoldsWhenIntactWithEveryPublishedControllerStoredOnce) {
  auto r = good_run();
  auto v = launch::check_memory(r);
  ASSERT_TRUE(v);
  EXPECT_TRUE(v->ok);
  EXPECT_EQ(v->name, "memory");
  EXPECT_EQ(v->detail, "2 controller(s) in /tmp/planner.db");

  auto bad = good_run();
  bad.memory->integrity_ok = false;
  bad.memory->stored = {"1", "1"};
  bad.published_controllers = {1, 2};
  v = launch::check_memory(bad);
  ASSERT_TRUE(v);
  EXPECT_FALSE(v->ok);
  EXPECT_EQ(v->detail, "integrity check failed; controller 1 twice; controller 2 published but not stored");

  auto unreadable = good_run();
  unreadable.memory->error = "file is not a database";
  v = launch::check_memory(unreadable);
  ASSERT_TRUE(v);
  EXPECT_FALSE(v->ok);
  EXPECT_EQ(v->detail, "/tmp/planner.db: file is not a database");

  auto none = good_run();
  none.memory.reset();  // no planner with a memory file: nothing to check
  EXPECT_FALSE(launch::check_memory(none));
}

TEST(ChaosCheck, ExclusionsHoldUnlessASensorIsExcludedWithoutAnInjectedSensorFault) {
  auto r = good_run();
  auto v = launch::check_exclusions(r);
  ASSERT_TRUE(v);
  EXPECT_TRUE(v->ok);
  EXPECT_EQ(v->name, "exclusions");
  EXPECT_EQ(v->detail, "no sensor excluded");

  r.memory->excluded[0] = true;
  r.memory->excluded[4] = true;
  v = launch::check_exclusions(r);
  ASSERT_TRUE(v);
  EXPECT_FALSE(v->ok);
  EXPECT_EQ(v->detail, "excluded enc1, gps but no sensor fault was injected: a false exclusion");

  r.injected_kinds = 1u << 0;  // a kind that is no sensor fault
  EXPECT_FALSE(launch::check_exclusions(r)->ok);
  r.injected_kinds = 1u << 1;  // sensor off
  v = launch::check_exclusions(r);
  EXPECT_TRUE(v->ok);
  EXPECT_EQ(v->detail, "excluded enc1, gps (a sensor fault was injected)");

  r.memory->error = "locked";  // unreadable: the memory check fails, this one has nothing to judge
  EXPECT_FALSE(launch::check_exclusions(r));
  r.memory.reset();
  EXPECT_FALSE(launch::check_exclusions(r));
}

TEST(ChaosCheck, ShmHoldsWhenNothingNewIsLeftInDevShm) {
  auto r = good_run();
  auto v = launch::check_shm(r);
  EXPECT_TRUE(v.ok);
  EXPECT_EQ(v.name, "shm");
  EXPECT_EQ(v.detail, "nothing left in /dev/shm");
  r.shm_after.insert("fast_datasharing_01.0f_1234");
  r.shm_after.insert("iox_0");
  v = launch::check_shm(r);
  EXPECT_FALSE(v.ok);
  EXPECT_EQ(v.detail, "left: fast_datasharing_01.0f_1234 iox_0");
}

TEST(ChaosCheck, NetworkHoldsWhenEveryFaultWasOnAndOffActedAndTheCutHostWasHeardAgain) {
  auto p = plan_of();
  auto r = good_run();
  EXPECT_FALSE(launch::check_network(p, r));  // no --net: nothing to check

  p.faults = {launch::parse_net_fault("loss 10%"), launch::parse_net_fault("partition control.2 2s")};
  r.net = {{"loss 10%", 2.0, 20.0, {}}, {"partition control.2 2s", 8.0, 10.0, {{"control.2", 27.0}}}};
  launch::NetLab::Counters hub;
  hub.frames = 1000;
  hub.delivered = 5000;
  hub.lost = 100;
  hub.cut = 20;
  r.hub = hub;
  auto v = launch::check_network(p, r);
  ASSERT_TRUE(v);
  EXPECT_TRUE(v->ok);
  EXPECT_EQ(v->name, "network");
  EXPECT_EQ(v->detail, "hub: 1000 frames, 5000 delivered, 100 lost, 0 delayed, 20 cut off, 0 overflow");

  auto bad = r;
  bad.net[0].to_s = -1;            // the mission ended before it was switched off
  bad.hub->cut = 0;                // the partition cut nothing
  bad.net[1].back[0].second = -1;  // and control.2 was never heard again
  v = launch::check_network(p, bad);
  ASSERT_TRUE(v);
  EXPECT_FALSE(v->ok);
  EXPECT_EQ(v->detail,
            "loss 10% was not applied (the mission ended first); partition control.2 2s: no frame affected; control.2 "
            "not heard again after partition control.2 2s (hub: 1000 frames, 5000 delivered, 100 lost, 0 delayed, 0 "
            "cut off, 0 overflow)");

  auto no_hub = r;
  no_hub.hub.reset();
  v = launch::check_network(p, no_hub);
  ASSERT_TRUE(v);
  EXPECT_FALSE(v->ok);
}

TEST(ChaosCheck, CheckGivesTheInvariantsThatApplyInOrder) {
  const auto names = [](const std::vector<launch::Verdict>& vs) {
    std::vector<std::string> n;
    for (const auto& v : vs) n.push_back(v.name);
    return n;
  };
  auto p = plan_of();
  auto r = good_run();
  EXPECT_EQ(names(launch::check(p, r)),
            (std::vector<std::string>{"mission", "recovered", "agents", "memory", "exclusions", "shm"}));
  p.faults = {launch::parse_net_fault("delay 2ms")};
  r.net = {{"delay 2ms", 2.0, 20.0, {}}};
  r.hub = launch::NetLab::Counters{};
  r.hub->delayed = 5;
  const auto all = launch::check(p, r);
  EXPECT_EQ(names(all),
            (std::vector<std::string>{"mission", "recovered", "agents", "memory", "exclusions", "shm", "network"}));
  for (const auto& v : all) {
    EXPECT_TRUE(v.ok) << v.name << ": " << v.detail;
  }
  r.memory.reset();
  EXPECT_EQ(names(launch::check(p, r)), (std::vector<std::string>{"mission", "recovered", "agents", "shm", "network"}));
}

// ---- the report ---------------------------------------------------------------------------

launch::ChaosReport report_of(ChaosRun run) {
  launch::ChaosReport rep;
  rep.plan = make_plan(five(), options(2, 2));
  rep.run = std::move(run);
  rep.verdicts = launch::check(rep.plan, rep.run);
  return rep;
}

TEST(ChaosReport, TheJsonEscapesEveryStringAndKeepsTheFieldsOfBefore) {
  auto run = good_run();
  run.kills[0].process = "est\"imator";
  run.kills[1] = kill("monitor", "monitor", 6.25, 900);
  run.kills[1].new_window_ms = 1200;
  run.net = {{"loss 10%", 2.0, 12.0, {{"a\\b", 12.5}}}};
  run.hub = launch::NetLab::Counters{};
  auto rep = report_of(run);
  rep.verdicts.push_back({"mission", false, "the planner said \"no\"\nthen\ttabbed \\ and \x01 and \xff"});
  const std::string s = rep.to_json();
  EXPECT_EQ(s.find('\n'), std::string::npos) << s;  // one line
  const auto j = nlohmann::json::parse(s);          // valid JSON, whatever the strings held
  EXPECT_EQ(j["seed"], 2);
  EXPECT_EQ(j["ok"], false);
  EXPECT_EQ(j["reached"], true);
  EXPECT_EQ(j["shutdown"], false);
  EXPECT_EQ(j["planned_kills"], 2);
  ASSERT_EQ(j["kills"].size(), 2u);
  EXPECT_EQ(j["kills"][0]["process"], "est\"imator");
  EXPECT_EQ(j["kills"][0]["role"], "estimator");
  EXPECT_EQ(j["kills"][0]["pid"], 100);
  EXPECT_EQ(j["kills"][0]["at_s"], 3.5);
  EXPECT_EQ(j["kills"][0]["recovery_ms"], 150.0);
  EXPECT_FALSE(j["kills"][0].contains("new_window_ms"));  // the monitor's only
  EXPECT_EQ(j["kills"][1]["new_window_ms"], 1200.0);
  EXPECT_EQ(j["net"][0]["fault"], "loss 10%");
  EXPECT_EQ(j["net"][0]["from_s"], 2.0);
  EXPECT_EQ(j["net"][0]["to_s"], 12.0);
  EXPECT_EQ(j["net"][0]["back_ms"]["a\\b"], 12.5);
  EXPECT_EQ(j["hub"]["frames"], 0);
  ASSERT_TRUE(j["invariants"].is_array());
  const auto& last = j["invariants"].back();
  EXPECT_EQ(last["name"], "mission");
  EXPECT_EQ(last["ok"], false);
  const std::string detail = last["detail"].get<std::string>();
  EXPECT_EQ(detail.rfind("the planner said \"no\"\nthen\ttabbed \\ and \x01 and ", 0), 0u) << detail;
  EXPECT_EQ(detail.substr(detail.size() - 3), "\xef\xbf\xbd");  // the byte that is not UTF-8: U+FFFD
  EXPECT_EQ(j["invariants"][0]["detail"], "goal reached");
  EXPECT_EQ(j["plan"]["seed"], 2);
  EXPECT_EQ(j["plan"]["kills"].size(), 2u);
  EXPECT_EQ(j["outcome"]["reached"], true);
  EXPECT_TRUE(j["shm_left"].empty());
}

TEST(ChaosReport, TheTextKeepsItsLines) {
  auto run = good_run();
  run.kills.pop_back();
  const auto rep = report_of(run);
  const auto t = rep.text();
  EXPECT_EQ(t.rfind("chaos: seed 2, 1 of 2 planned kill(s)\n", 0), 0u) << t;
  EXPECT_NE(t.find("\n1       3.50 s estimator    estimator  100      150 ms\n"), std::string::npos) << t;
  EXPECT_NE(t.find("recovery estimator  n 1   p50    150 ms  p99    150 ms  max    150 ms\n"), std::string::npos) << t;
  EXPECT_NE(t.find("PASS mission: goal reached\n"), std::string::npos) << t;
  EXPECT_NE(t.find("PASS exclusions: no sensor excluded\n"), std::string::npos) << t;
  EXPECT_NE(t.find("chaos: every invariant holds\n"), std::string::npos) << t;
  EXPECT_TRUE(rep.ok());
}

}  // namespace
