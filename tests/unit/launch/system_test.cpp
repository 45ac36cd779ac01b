// SYSTEM.yaml: what loads, and every error names file:line, the key and the fix.
#include <gtest/gtest.h>

#include <algorithm>
#include <string>
#include <vector>

#include "marc/bus/qos.hpp"
#include "marc/launch/chaos.hpp"
#include "marc/launch/netlab.hpp"
#include "marc/launch/supervisor.hpp"
#include "marc/launch/system.hpp"

using namespace marc;
using launch::parse_system;

namespace {

std::string error_of(const std::string& yaml) {
  try {
    (void)parse_system(yaml, "sys.yaml");
  } catch (const bus::ConfigError& e) {
    return e.what();
  }
  return "";
}

TEST(SystemYaml, AFullSystemLoads) {
  const auto s = parse_system(R"(version: 1
name: demo
domain: 7
dds: fastdds
clock: lockstep
hosts:
  a: {netns: marc-a}
  b:
processes:
  - {name: plant, role: plant, args: [--case, "2"], respawn: on-failure, backoff: 250ms, max_restarts: 3}
  - {role: estimator, dds: cyclonedds, host: a, domain: 9}
  - {name: x, role: tool, exec: /bin/true, host: b}
mission:
  goal: [35, 35]
  tolerance: 0.5
  timeout: 90s
)",
                              "sys.yaml");
  EXPECT_EQ(s.name, "demo");
  EXPECT_EQ(s.domain, 7);
  EXPECT_EQ(s.dds, "fastdds");
  EXPECT_EQ(s.clock, "lockstep");
  ASSERT_EQ(s.processes.size(), 3u);
  EXPECT_EQ(s.processes[0].args, (std::vector<std::string>{"--case", "2"}));
  EXPECT_EQ(s.processes[0].respawn, launch::Respawn::kOnFailure);
  EXPECT_EQ(s.processes[0].backoff, std::chrono::milliseconds(250));
  EXPECT_EQ(s.processes[0].max_restarts, 3);
  EXPECT_EQ(s.processes[1].name, "estimator");  // name defaults to the role
  EXPECT_EQ(*s.processes[1].domain, 9);
  EXPECT_EQ(s.hosts.at("a").netns, "marc-a");
  EXPECT_EQ(s.hosts.at("b").netns, "");
  ASSERT_TRUE(s.mission.goal);
  EXPECT_EQ(s.mission.goal->first, 35.0);
  EXPECT_EQ(s.mission.timeout, std::chrono::milliseconds(90000));
}

TEST(SystemYaml, ErrorsNameTheLineTheKeyAndTheFix) {
  EXPECT_EQ(error_of("processes: [{role: plant}]\nclock: fast\n"),
            "sys.yaml:2: key 'clock' in the system: 'fast' is not one of realtime | lockstep");
  EXPECT_EQ(error_of("processes:\n  - {role: plant}\n  - {role: plant}\n"),
            "sys.yaml:3: process name 'plant' is used twice; names are agent ids and must be unique");
  EXPECT_EQ(error_of("processes:\n  - {role: plant, respawn: always}\n"),
            "sys.yaml:2: key 'respawn' in a process: 'always' is not one of never | on-failure");
  EXPECT_EQ(error_of("processes:\n  - {role: plant, host: far}\n"),
            "sys.yaml:2: host 'far' is not defined under 'hosts:'");
  EXPECT_EQ(error_of("processes:\n  - {role: plant, backoff: soon}\n"),
            "sys.yaml:2: key 'backoff' in a process must be a duration such as 500ms or 2s");
  EXPECT_NE(error_of("processes:\n  - {role: plant, colour: red}\n")
                .find("unknown key 'colour' in a process; known: args, backoff"),
            std::string::npos);
  EXPECT_EQ(error_of("processes:\n  - {role: plant, rt_priority: 120}\n"),
            "sys.yaml:2: key 'rt_priority' in a process must be an integer in [0, 99]");
  EXPECT_EQ(error_of("domain: 300\nprocesses: [{role: plant}]\n"),
            "sys.yaml:1: key 'domain' in the system must be an integer in [0, 232]");
  EXPECT_EQ(error_of("processes: []\n"), "sys.yaml:1: key 'processes' must be a non-empty list of {name, role, ...}");
  EXPECT_EQ(error_of("processes: [{role: plant}]\nmission: {goal: [1]}\n"),
            "sys.yaml:2: key 'goal' must be [X, Y] in metres, each a number within +-1e5");
  // A NaN or infinite goal was accepted and the goal silently never sent (issue 23 §2).
  EXPECT_EQ(error_of("processes: [{role: plant}]\nmission: {goal: [.nan, 35]}\n"),
            "sys.yaml:2: key 'goal' must be [X, Y] in metres, each a number within +-1e5");
  EXPECT_EQ(error_of("processes: [{role: plant}]\nmission: {goal: [35, -.inf]}\n"),
            "sys.yaml:2: key 'goal' must be [X, Y] in metres, each a number within +-1e5");
  // A key given twice: the first won, silently.
  EXPECT_EQ(error_of("processes: [{role: plant}]\nmission:\n  goal: [35, 35]\n  goal: [0, 0]\n"),
            "sys.yaml:4: key 'goal' is given twice (first at line 3): keep one");
  EXPECT_EQ(error_of("processes:\n  - {role: plant, respawn: never, respawn: on-failure}\n"),
            "sys.yaml:2: key 'respawn' is given twice (first at line 2): keep one");
  EXPECT_NE(error_of("processes: [{role: plant}\n").find("sys.yaml:2: not valid YAML"), std::string::npos);
  EXPECT_NE(error_of("processes:\n  - {name: p}\n").find("sys.yaml:2: a process needs 'role:'"), std::string::npos);
}

TEST(SystemYaml, TheSupervisorBuildsEachCommandFromTheFile) {
  const auto s = parse_system(R"(domain: 5
dds: cyclonedds
clock: lockstep
hosts: {a: {netns: ns-a}}
processes:
  - {name: plant, role: plant, dds: fastdds, args: [--case, "2"]}
  - {name: est, role: estimator, host: a}
)",
                              "sys.yaml");
  launch::SupervisorOptions o;
  o.bin_dir = "/opt/marc/bin";
  launch::Supervisor local(s, o);
  ASSERT_EQ(local.children().size(), 1u);  // only this host's share
  EXPECT_EQ(local.command_of(local.children()[0]),
            (std::vector<std::string>{"/opt/marc/bin/marc-plant", "--name", "plant", "--dds", "fastdds", "--domain",
                                      "5", "--clock", "lockstep", "--case", "2"}));
  o.host = "a";
  o.domain = 9;
  launch::Supervisor on_a(s, o);
  ASSERT_EQ(on_a.children().size(), 1u);
  EXPECT_EQ(on_a.command_of(on_a.children()[0]),
            (std::vector<std::string>{"/usr/sbin/ip", "netns", "exec", "ns-a", "/opt/marc/bin/marc-estimator", "--name",
                                      "est", "--dds", "cyclonedds", "--domain", "9", "--clock", "lockstep"}));
  // A role without an executable is refused with the list.
  const auto bad = parse_system("processes: [{role: painter}]\n", "sys.yaml");
  try {
    launch::Supervisor sup(bad, launch::SupervisorOptions{});
    FAIL() << "accepted an unknown role";
  } catch (const bus::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("role 'painter' has no marc-painter executable"), std::string::npos);
  }
}

// The tracking task as the mission (issue 18): `track:` instead of `goal:`, one definition that
// the supervisor passes to every navigator (and only to it) as --track and its judge scores.
TEST(SystemYaml, AMissionTrackIsPassedToEveryNavigatorAndRefusedBesideAGoalOrANavigatorsOwn) {
  const auto s = parse_system(R"(processes:
  - {name: plant, role: plant}
  - {name: navigator, role: navigator, args: [--state, nav.state]}
mission:
  track: circle,size=4,duration=30
  timeout: 60s
)",
                              "sys.yaml");
  ASSERT_TRUE(s.mission.track.has_value());
  EXPECT_FALSE(s.mission.goal.has_value());
  EXPECT_EQ(s.mission.track->trajectory.shape, plant::TrajectoryShape::kCircle);
  EXPECT_DOUBLE_EQ(s.mission.track->trajectory.size, 4.0);
  EXPECT_DOUBLE_EQ(s.mission.track->duration, 30.0);
  launch::SupervisorOptions o;
  o.bin_dir = "/b";
  launch::Supervisor sup(s, o);
  ASSERT_EQ(sup.children().size(), 2u);
  const auto plant_cmd = sup.command_of(sup.children()[0]);
  EXPECT_EQ(std::find(plant_cmd.begin(), plant_cmd.end(), "--track"), plant_cmd.end());
  const auto nav_cmd = sup.command_of(sup.children()[1]);
  ASSERT_GE(nav_cmd.size(), 4u);
  EXPECT_EQ((std::vector<std::string>(nav_cmd.end() - 4, nav_cmd.end())),
            (std::vector<std::string>{"--state", "nav.state", "--track", "circle,size=4,period=40,duration=30"}));

  EXPECT_EQ(error_of("processes: [{role: navigator}]\nmission:\n  goal: [1, 2]\n  track: circle\n"),
            "sys.yaml:4: key 'track' and key 'goal' are both given: a mission has one task");
  EXPECT_NE(error_of("processes: [{role: navigator}]\nmission: {track: square}\n")
                .find("sys.yaml:2: key 'track': track 'square': unknown shape 'square'; use figure-eight|circle"),
            std::string::npos);
  EXPECT_NE(error_of("processes: [{role: navigator, args: [--track, circle]}]\nmission: {track: figure-eight}\n")
                .find("process 'navigator' has its own --track"),
            std::string::npos);
}

// The system's arguments (issue 21): ${NAME} takes --set, then the environment, then the
// default under args:; one with none is an error naming the three ways.
// `marc launch|chaos --goal X,Y`: the mission's goal instead of the file's goal or track, the
// rest of the mission kept; bad text and a navigator with its own track are refused.
TEST(SystemYaml, AGoalGivenOnTheCommandLineReplacesTheFilesGoalOrTrack) {
  auto s = parse_system("processes: [{role: navigator}]\nmission: {track: circle, timeout: 50s}\n", "sys.yaml");
  launch::set_goal(s, "20,-7.5");
  ASSERT_TRUE(s.mission.goal.has_value());
  EXPECT_EQ(*s.mission.goal, std::make_pair(20.0, -7.5));
  EXPECT_FALSE(s.mission.track.has_value());
  EXPECT_EQ(s.mission.timeout, launch::Millis(50000));
  launch::set_goal(s, "1e2,3");
  EXPECT_EQ(*s.mission.goal, std::make_pair(100.0, 3.0));
  for (const char* bad : {"20", "20,", ",3", "20,20,1", "a,1", "1,nan", "2e5,0", "1,inf", "1 ,2x"}) {
    try {
      launch::set_goal(s, bad);
      ADD_FAILURE() << bad << " accepted";
    } catch (const bus::ConfigError& e) {
      EXPECT_EQ(std::string(e.what()), "--goal '" + std::string(bad) +
                                           "': give X,Y in metres, each a number within +-1e5 (e.g. --goal 20,20)");
    }
  }
  EXPECT_EQ(*s.mission.goal, std::make_pair(100.0, 3.0));  // a refused one changes nothing
  auto own = parse_system("name: t\nprocesses: [{role: navigator, args: [--track, circle]}]\n", "t.yaml");
  try {
    launch::set_goal(own, "5,5");
    ADD_FAILURE() << "a navigator tracking its own trajectory took a goal";
  } catch (const bus::ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("navigator 'navigator' of system 't' (t.yaml) tracks its own trajectory"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(own.mission.goal.has_value());
}

TEST(SystemYaml, ArgumentsComeFromSetThenTheEnvironmentThenTheirDefault) {
  const std::string yaml = R"(processes:
  - {name: plant, role: plant, args: [--case, "${MARC_T_CASE}", --seed, "${MARC_T_SEED}", --state, "${MARC_T_DIR}/p"]}
args:
  MARC_T_CASE: {default: "1", help: "thesis case"}
  MARC_T_SEED: "7"
)";
  ::unsetenv("MARC_T_CASE");
  ::unsetenv("MARC_T_SEED");
  ::unsetenv("MARC_T_DIR");
  auto s = parse_system(yaml, "sys.yaml");
  ASSERT_EQ(s.args.size(), 3u);  // two declared, one only used
  EXPECT_EQ(s.args.at("MARC_T_CASE").help, "thesis case");
  EXPECT_EQ(s.args.at("MARC_T_DIR").line, 0);
  launch::SupervisorOptions o;
  o.bin_dir = "/b";
  {
    launch::Supervisor sup(s, o);
    try {
      (void)sup.command_of(sup.children()[0]);
      FAIL() << "MARC_T_DIR has no value";
    } catch (const bus::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("needs MARC_T_DIR: give --set MARC_T_DIR=VALUE, set the environment "
                                           "variable MARC_T_DIR, or a default under args:"),
                std::string::npos)
          << e.what();
    }
  }
  launch::set_argument(s, "MARC_T_DIR=/run/x");
  ::setenv("MARC_T_SEED", "9", 1);  // the environment before the default
  launch::set_argument(s, "MARC_T_CASE=3c");
  ::setenv("MARC_T_CASE", "2", 1);  // --set before the environment
  {
    launch::Supervisor sup(s, o);
    EXPECT_EQ(sup.command_of(sup.children()[0]),
              (std::vector<std::string>{"/b/marc-plant", "--name", "plant", "--dds", "cyclonedds", "--domain", "0",
                                        "--clock", "realtime", "--case", "3c", "--seed", "9", "--state", "/run/x/p"}));
  }
  const auto shown = launch::describe_arguments(s);
  EXPECT_NE(shown.find("= 3c (--set)"), std::string::npos) << shown;
  EXPECT_NE(shown.find("= 9 (environment)"), std::string::npos) << shown;
  ::unsetenv("MARC_T_SEED");
  ::unsetenv("MARC_T_CASE");
  EXPECT_NE(launch::describe_arguments(s).find("= 7 (default)"), std::string::npos);
  // --set of a name the system does not have, or not NAME=VALUE.
  try {
    launch::set_argument(s, "MARC_T_CAES=2");
    FAIL() << "an unknown argument was taken";
  } catch (const bus::ConfigError& e) {
    EXPECT_NE(
        std::string(e.what()).find("has no argument MARC_T_CAES; its arguments: MARC_T_CASE, MARC_T_DIR, MARC_T_SEED"),
        std::string::npos)
        << e.what();
  }
  EXPECT_THROW(launch::set_argument(s, "MARC_T_CASE"), bus::ConfigError);
  EXPECT_NE(error_of("processes: [{role: plant}]\nargs: {9X: {default: 1}}\n").find("argument '9X'"),
            std::string::npos);
  EXPECT_NE(error_of("processes: [{role: plant}]\nargs: {A: {defualt: 1}}\n").find("unknown key 'defualt'"),
            std::string::npos);
}

TEST(SystemYaml, AStandbyRunsOnItsOwnHostWhenOneIsNamed) {
  const auto s = parse_system(R"(hosts: {a: {netns: ns-a}, b: {netns: ns-b}}
processes:
  - {name: planner, role: planner, host: a, standby: true, standby_host: b, args: [--memory, p.db]}
  - {name: control.1, role: control, host: a, standby: true}
)",
                              "sys.yaml");
  ASSERT_EQ(s.processes.size(), 4u);
  EXPECT_EQ(s.processes[0].host, "a");
  EXPECT_EQ(s.processes[1].name, "planner.standby");
  EXPECT_EQ(s.processes[1].host, "b");
  EXPECT_EQ(s.processes[1].standby_of, "planner");
  EXPECT_EQ(s.processes[1].args,
            (std::vector<std::string>{"--memory", "p.db.standby", "--strength", "50", "--peer", "planner"}));
  EXPECT_EQ(s.processes[3].name, "control.1.standby");
  EXPECT_EQ(s.processes[3].host, "a");  // default: the primary's host
  launch::SupervisorOptions o;
  o.bin_dir = "/opt/marc/bin";
  o.host = "b";
  launch::Supervisor on_b(s, o);
  ASSERT_EQ(on_b.children().size(), 1u);
  EXPECT_EQ(on_b.children()[0].spec.name, "planner.standby");
  EXPECT_EQ(error_of("hosts: {b: }\nprocesses:\n  - {role: planner, standby_host: b}\n"),
            "sys.yaml:3: 'standby_host' needs 'standby: true' in the same process");
  EXPECT_EQ(error_of("processes:\n  - {role: planner, standby: true, standby_host: far}\n"),
            "sys.yaml:2: host 'far' is not defined under 'hosts:'");
}

// The chaos checker's case-3c judgement: a side is without torque when every instance of both
// of its control agents is killed and not back (chaos seed 19 of 2026-12-18: control.4 killed at
// 15.62 s was back 311 ms later, so control.3's kill at 21.01 s left no side without torque).
TEST(ChaosChecker, ASideIsWithoutTorqueOnlyWhileEveryInstanceOfBothItsAgentsIsDown) {
  const auto spec = parse_system(R"(processes:
  - {name: control.1, role: control, args: [--wheel, "1"]}
  - {name: control.2, role: control, args: [--wheel, "2"], standby: true}
  - {name: control.3, role: control, args: [--wheel, "3"]}
  - {name: control.4, role: control, args: [--wheel, "4"]}
)",
                                 "sys.yaml");
  const auto kill = [](const std::string& p, double at, double rec) {
    launch::KillRecord k;
    k.process = p;
    k.role = "control";
    k.at_s = at;
    k.recovery_ms = rec;
    return k;
  };
  EXPECT_FALSE(launch::side_without_torque({kill("control.4", 15.62, 311), kill("control.3", 21.01, -1)}, spec));
  const auto right = launch::side_without_torque({kill("control.4", 15.62, 5500), kill("control.3", 21.01, -1)}, spec);
  ASSERT_TRUE(right);
  EXPECT_EQ(right->side, "right");
  EXPECT_DOUBLE_EQ(right->at_s, 21.01);
  EXPECT_EQ(right->who, "control.4 killed at 15.62 s, control.3 killed at 21.01 s");
  // Wheel 2 has a hot standby: its primary and wheel 1 down is no side without torque...
  EXPECT_FALSE(launch::side_without_torque({kill("control.1", 3, -1), kill("control.2", 4, -1)}, spec));
  // ...the standby down as well is.
  const auto left = launch::side_without_torque(
      {kill("control.1", 3, -1), kill("control.2", 4, -1), kill("control.2.standby", 5, 200)}, spec);
  ASSERT_TRUE(left);
  EXPECT_EQ(left->side, "left");
  EXPECT_DOUBLE_EQ(left->at_s, 5.0);
  // Different sides, or one after the other was back: none.
  EXPECT_FALSE(launch::side_without_torque({kill("control.1", 3, -1), kill("control.3", 4, -1)}, spec));
  EXPECT_FALSE(launch::side_without_torque({kill("control.3", 3, 900), kill("control.4", 4, -1)}, spec));
}

TEST(SystemYaml, EveryShippedSystemLoads) {
  const auto names = launch::shipped_systems();
  ASSERT_GE(names.size(), 3u);
  for (const auto& n : names) {
    const auto s = launch::load_system(launch::resolve_system(n));
    EXPECT_FALSE(s.processes.empty()) << n;
    launch::Supervisor sup(s, launch::SupervisorOptions{});  // every role has an executable
  }
}

}  // namespace

// marc chaos --net: the three faults parse; anything else is refused naming the valid forms.
TEST(NetFault, TheThreeFormsParse) {
  using K = marc::launch::NetFault::Kind;
  const auto loss = marc::launch::parse_net_fault("loss 20%");
  EXPECT_EQ(loss.kind, K::kLoss);
  EXPECT_DOUBLE_EQ(loss.loss, 0.2);
  const auto delay = marc::launch::parse_net_fault("delay 50ms");
  EXPECT_EQ(delay.kind, K::kDelay);
  EXPECT_EQ(delay.delay.count(), 50);
  EXPECT_EQ(marc::launch::parse_net_fault("delay 0.5s").delay.count(), 500);
  const auto part = marc::launch::parse_net_fault("partition control.2 2s");
  EXPECT_EQ(part.kind, K::kPartition);
  EXPECT_EQ(part.host, "control.2");
  EXPECT_EQ(part.duration.count(), 2000);
}

TEST(NetFault, BadTextIsRefusedWithTheValidForms) {
  for (const char* bad :
       {"", "loss 20", "loss 0%", "loss 150%", "loss x%", "loss 1e-400%", "delay 50", "delay -5ms", "delay 20s",
        "delay nanms", "partition a", "partition a 2", "partition a 0s", "jitter 5ms", "loss 10% extra"}) {
    try {
      (void)marc::launch::parse_net_fault(bad);
      ADD_FAILURE() << "accepted '" << bad << "'";
    } catch (const marc::bus::ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("valid: 'loss P%'"), std::string::npos) << e.what();
    }
  }
}

TEST(SystemYaml, SecurityNamesAKeystoreRelativeToTheFileAndCanBeSwitchedOff) {
  const std::string procs = "processes:\n  - {name: plant, role: plant}\n";
  const auto on = parse_system("version: 1\nsecurity: {keystore: keys}\n" + procs, "/etc/marc/sys.yaml");
  EXPECT_EQ(on.keystore, "/etc/marc/keys");
  const auto abs = parse_system("version: 1\nsecurity: {keystore: /var/keys}\n" + procs, "sys.yaml");
  EXPECT_EQ(abs.keystore, "/var/keys");
  const auto off = parse_system("version: 1\nsecurity: {keystore: keys, enabled: false}\n" + procs, "sys.yaml");
  EXPECT_TRUE(off.keystore.empty());
  EXPECT_TRUE(parse_system("version: 1\n" + procs, "sys.yaml").keystore.empty());
  EXPECT_NE(error_of("version: 1\nsecurity: {enabled: true}\n" + procs).find("key 'keystore' is required"),
            std::string::npos)
      << error_of("version: 1\nsecurity: {enabled: true}\n" + procs);
  EXPECT_NE(
      error_of("version: 1\nsecurity: {keystore: k, encrypt: yes}\n" + procs).find("unknown key 'encrypt' in security"),
      std::string::npos)
      << error_of("version: 1\nsecurity: {keystore: k, encrypt: yes}\n" + procs);
  EXPECT_NE(
      error_of("version: 1\nsecurity: {keystore: k, enabled: maybe}\n" + procs).find("is not one of true | false"),
      std::string::npos)
      << error_of("version: 1\nsecurity: {keystore: k, enabled: maybe}\n" + procs);
}
