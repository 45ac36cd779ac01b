// Who may write what (marc/bus/roles.hpp) and the reader that checks it (ReaderHooks::
// writers_by_role), on the memory bus: a writer's identity comes from its participant's name and
// role; a reader that checks hands over only the samples of writers that hold the topic's role, a
// wheel command only from the wheel's own agent, counts and reports the others, and reports a
// second writer identity on a topic one process writes. A reader that does not check takes all.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/roles.hpp"
#include "marc/bus/topics.hpp"
#include "support/memory_bus.hpp"

using namespace marc;

namespace {

constexpr int kDomain = 71;

struct Events {
  std::vector<bus::Event> all;
  bus::EventHandler handler() {
    return [this](const bus::Event& e) { all.push_back(e); };
  }
  std::vector<bus::Event> of(bus::EventKind k) const {
    std::vector<bus::Event> out;
    for (const auto& e : all) {
      if (e.kind == k) out.push_back(e);
    }
    return out;
  }
};

std::unique_ptr<bus::Participant> participant(int domain, const std::string& name, const std::string& role = {}) {
  bus::ParticipantConfig cfg{bus::Vendor::kMemory, domain, name};
  cfg.role = role;
  return bus::make_participant(cfg, test::shipped_qos());
}

agents::AgentCommand shutdown(std::uint64_t seq) {
  agents::AgentCommand c;
  c.seq(seq);
  c.issuer("planner");
  c.target("*");
  c.kind(agents::CommandKind::CMD_SHUTDOWN);
  return c;
}

control::WheelCommand wheel(int k) {
  control::WheelCommand c;
  c.wheel(static_cast<std::uint8_t>(k));
  c.torque(0.5);
  c.agent_id("control." + std::to_string(k));
  return c;
}

}  // namespace

TEST(Roles, TheRoleOfAParticipantIsItsOwnOrTheOneItsNameImplies) {
  EXPECT_EQ(bus::role_of({bus::Vendor::kMemory, 0, "control.3"}), "control");
  EXPECT_EQ(bus::role_of({bus::Vendor::kMemory, 0, "control.3.standby"}), "control");
  EXPECT_EQ(bus::role_of({bus::Vendor::kMemory, 0, "planner"}), "planner");
  EXPECT_EQ(bus::role_of({bus::Vendor::kMemory, 0, "intruder"}), "");
  EXPECT_EQ(bus::role_of({bus::Vendor::kMemory, 0, "marc-operator"}), "");
  bus::ParticipantConfig tool{bus::Vendor::kMemory, 0, "marc-operator"};
  tool.role = std::string(bus::kOperatorRole);
  EXPECT_EQ(bus::role_of(tool), "operator");
}

TEST(Roles, OrdersComeFromThePlannerOrTheOperatorAndWheelsFromTheirOwnAgents) {
  const std::string cmd(topics::kAgentCommand.name), goal(topics::kGoal.name), inj(topics::kFaultInjection.name);
  EXPECT_TRUE(bus::may_write("planner", cmd));
  EXPECT_TRUE(bus::may_write("operator", cmd));
  for (const char* r : {"control", "monitor", "estimator", "observer", "launch", ""}) {
    EXPECT_FALSE(bus::may_write(r, cmd)) << r;
  }
  EXPECT_TRUE(bus::may_write("operator", inj));
  EXPECT_FALSE(bus::may_write("planner", inj));
  EXPECT_TRUE(bus::may_write("launch", goal));
  EXPECT_FALSE(bus::may_write("observer", goal));
  EXPECT_FALSE(bus::may_write("planner", "marc/not/a/topic"));

  EXPECT_TRUE(bus::may_command_wheel("control.2", "control", 2));
  EXPECT_TRUE(bus::may_command_wheel("control.2.standby", "control", 2));
  EXPECT_FALSE(bus::may_command_wheel("control.2", "control", 3));
  EXPECT_FALSE(bus::may_command_wheel("control.22", "control", 2));
  EXPECT_TRUE(bus::may_command_wheel("fbl", "fbl", 4));
  EXPECT_FALSE(bus::may_command_wheel("control.2", "planner", 2));

  EXPECT_TRUE(bus::single_writer(std::string(topics::kSystemConfig.name)));
  EXPECT_TRUE(bus::single_writer(std::string(topics::kFaultVector.name)));
  EXPECT_FALSE(bus::single_writer(cmd));  // the planner and the operator
  EXPECT_FALSE(bus::single_writer(std::string(topics::kWheelCommand.name)));
}

TEST(WriterCheck, ACheckingReaderTakesOrdersOnlyFromTheRoleAndCountsAndNamesTheOthers) {
  const std::string topic(topics::kAgentCommand.name);
  auto agent = participant(kDomain, "control.1");
  auto planner = participant(kDomain, "planner");
  auto tool = participant(kDomain, "marc-topic", "observer");
  auto intruder = participant(kDomain, "intruder");
  Events ev;
  bus::Waker waker;
  bus::ReaderHooks hooks{&waker, ev.handler()};
  hooks.writers_by_role = true;
  bus::Reader<agents::AgentCommand> checked(*agent, topic, hooks);
  bus::Reader<agents::AgentCommand> open(*agent, topic, bus::ReaderHooks{&waker, {}});

  bus::Writer<agents::AgentCommand> from_tool(*tool, topic);
  bus::Writer<agents::AgentCommand> from_intruder(*intruder, topic);
  bus::Writer<agents::AgentCommand> from_planner(*planner, topic);
  ASSERT_TRUE(from_tool.write(shutdown(1)));
  ASSERT_TRUE(from_intruder.write(shutdown(2)));
  ASSERT_TRUE(from_planner.write(shutdown(3)));

  agents::AgentCommand got;
  bus::SampleInfo info;
  ASSERT_TRUE(checked.take(got, &info));
  EXPECT_EQ(got.seq(), 3u);
  ASSERT_TRUE(info.writer_id);
  EXPECT_EQ(info.writer_id->name, "planner");
  EXPECT_EQ(info.writer_id->role, "planner");
  EXPECT_FALSE(checked.take(got));
  const auto s = checked.stats();
  EXPECT_EQ(s.accepted, 1u);
  EXPECT_EQ(s.refused_writers, 2u);
  EXPECT_EQ(s.rejected, 2u);
  EXPECT_EQ(checked.rejected(), 2u);  // what an agent's status reports
  const auto refused = ev.of(bus::EventKind::kRefusedWriter);
  ASSERT_EQ(refused.size(), 2u);
  EXPECT_EQ(refused[0].detail,
            "writer 'marc-topic' (role observer) may not write marc/agents/command; see `marc security grants`");
  EXPECT_EQ(refused[0].remote.participant(), tool->guid());
  EXPECT_EQ(refused[1].detail,
            "writer 'intruder' (role none) may not write marc/agents/command; see `marc security grants`");

  // The reader that does not check (a tool's) takes all three.
  int n = 0;
  while (open.take(got)) ++n;
  EXPECT_EQ(n, 3);
}

TEST(WriterCheck, AWheelCommandComesOnlyFromItsWheelsAgentItsStandbyOrFbl) {
  const std::string topic(topics::kWheelCommand.name);
  auto plant = participant(kDomain + 1, "plant");
  bus::Waker waker;
  bus::ReaderHooks hooks{&waker, {}};
  hooks.writers_by_role = true;
  bus::Reader<control::WheelCommand> r(*plant, topic, hooks);
  auto c1 = participant(kDomain + 1, "control.1");
  auto c2s = participant(kDomain + 1, "control.2.standby");
  auto fbl = participant(kDomain + 1, "fbl");
  bus::Writer<control::WheelCommand> w1(*c1, topic), w2s(*c2s, topic), wf(*fbl, topic);
  // One writer per wheel instance (the topic's ownership is EXCLUSIVE: the owner of an instance
  // is chosen by DDS before any check of ours).
  ASSERT_TRUE(w1.write(wheel(1)));
  ASSERT_TRUE(w2s.write(wheel(2)));
  ASSERT_TRUE(wf.write(wheel(3)));
  ASSERT_TRUE(w1.write(wheel(4)));  // control.1 for another wheel
  std::vector<std::string> taken;
  control::WheelCommand c;
  bus::SampleInfo info;
  while (r.take(c, &info)) taken.push_back(info.writer_id->name + ":" + std::to_string(c.wheel()));
  EXPECT_EQ(taken, (std::vector<std::string>{"control.1:1", "control.2.standby:2", "fbl:3"}));
  const auto s = r.stats();
  EXPECT_EQ(s.refused_writers, 1u);
  EXPECT_EQ(s.last_rejection,
            "writer 'control.1' (role control) may not command wheel 4: a control agent drives its own wheel only");
}

TEST(WriterCheck, ASecondWriterIdentityOnASingleWriterTopicIsReportedOnceAndARestartIsNot) {
  const std::string topic(topics::kSystemConfig.name);
  auto estimator = participant(kDomain + 2, "estimator");
  Events ev;
  bus::Waker waker;
  bus::ReaderHooks hooks{&waker, ev.handler()};
  hooks.writers_by_role = true;
  bus::Reader<mission::SystemConfig> r(*estimator, topic, hooks);
  mission::SystemConfig cfg;
  for (double& r_k : cfg.r()) r_k = 1.0;
  mission::SystemConfig got;
  int taken = 0;
  {
    auto planner = participant(kDomain + 2, "planner");
    bus::Writer<mission::SystemConfig> w(*planner, topic);
    cfg.version(1);
    ASSERT_TRUE(w.write(cfg));
    while (r.take(got)) ++taken;
  }
  {
    auto restarted = participant(kDomain + 2, "planner");  // the same identity, a new participant
    bus::Writer<mission::SystemConfig> w(*restarted, topic);
    cfg.version(2);
    ASSERT_TRUE(w.write(cfg));
    while (r.take(got)) ++taken;
  }
  EXPECT_TRUE(ev.of(bus::EventKind::kSecondWriter).empty());
  auto standby = participant(kDomain + 2, "planner.standby");
  bus::Writer<mission::SystemConfig> w(*standby, topic);
  for (std::uint32_t v = 3; v <= 5; ++v) {
    cfg.version(v);
    ASSERT_TRUE(w.write(cfg));
    while (r.take(got)) ++taken;  // a state topic: the reader keeps the last sample only
  }
  EXPECT_EQ(taken, 5);  // reported, not refused: the planner's hot standby takes over this way
  const auto second = ev.of(bus::EventKind::kSecondWriter);
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0].detail, "second writer 'planner.standby' of marc/mission/system_config beside 'planner'");
  EXPECT_EQ(r.stats().second_writers, 1u);
}
