// The grants table: every system topic has a row and a writer, the roles write only what the
// issue's least privilege says, the readers of every topic are roles that exist.
#include <gtest/gtest.h>

#include <algorithm>
#include <set>
#include <string>

#include "marc/bus/topics.hpp"
#include "marc/security/grants.hpp"

namespace sec = marc::security;
namespace topics = marc::topics;

namespace {
bool has(const std::vector<std::string>& v, std::string_view x) { return std::find(v.begin(), v.end(), x) != v.end(); }
std::set<std::string> writers_of(std::string_view topic) {
  std::set<std::string> w;
  for (auto r : sec::roles()) {
    if (has(sec::grant_of(r).publish, topic)) w.insert(std::string(r));
  }
  return w;
}
}  // namespace

TEST(Grants, EverySystemTopicHasOneRowWithAWriterAndKnownRoles) {
  std::set<std::string> rows;
  for (const auto& t : sec::topic_grants()) {
    EXPECT_TRUE(rows.insert(std::string(t.topic)).second) << t.topic << " has two rows";
    EXPECT_FALSE(t.writers.empty()) << t.topic;
    for (auto r : t.writers) EXPECT_NE(std::find(sec::roles().begin(), sec::roles().end(), r), sec::roles().end()) << r;
    for (auto r : t.readers) EXPECT_NE(std::find(sec::roles().begin(), sec::roles().end(), r), sec::roles().end()) << r;
  }
  for (const auto& t : topics::all()) EXPECT_TRUE(rows.count(std::string(t.name))) << t.name << " has no row";
  EXPECT_EQ(rows.size(), topics::all().size());
}

TEST(Grants, OnlyThePlantWritesSensorsAndTheTickOnlyThePlannerCommandsTheAgents) {
  using S = std::set<std::string>;
  for (auto t :
       {topics::kEncoder.name, topics::kGps.name, topics::kIns.name, topics::kTick.name, topics::kGroundTruth.name}) {
    EXPECT_EQ(writers_of(t), S{"plant"}) << t;
  }
  EXPECT_EQ(writers_of(topics::kAgentCommand.name), (S{"operator", "planner"}));
  EXPECT_EQ(writers_of(topics::kSystemConfig.name), S{"planner"});
  EXPECT_EQ(writers_of(topics::kActiveController.name), S{"planner"});
  EXPECT_EQ(writers_of(topics::kWheelCommand.name), (S{"control", "fbl"}));
  EXPECT_EQ(writers_of(topics::kFaultInjection.name), S{"operator"});
  EXPECT_EQ(writers_of(topics::kGoal.name), (S{"launch", "navigator", "operator"}));
  EXPECT_EQ(writers_of(topics::kEstimate.name), S{"estimator"});
}

TEST(Grants, TheObserverReadsEveryTopicAndWritesNoneAndAnUnknownRoleHasNoGrant) {
  const auto obs = sec::grant_of(sec::kObserverRole);
  EXPECT_TRUE(obs.publish.empty());
  EXPECT_EQ(obs.subscribe.size(), topics::all().size());
  const auto op = sec::grant_of(sec::kOperatorRole);
  EXPECT_EQ(op.subscribe.size(), topics::all().size());
  EXPECT_EQ(op.publish.size(), 3U);
  // A control agent reads its inputs and its orders, and not the sensors.
  const auto c = sec::grant_of("control");
  EXPECT_TRUE(has(c.subscribe, topics::kEstimate.name));
  EXPECT_TRUE(has(c.subscribe, topics::kAgentCommand.name));
  EXPECT_FALSE(has(c.subscribe, topics::kGps.name));
  EXPECT_FALSE(has(c.publish, topics::kAgentCommand.name));
  try {
    (void)sec::grant_of("rogue");
    FAIL() << "an unknown role got a grant";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("roles are plant"), std::string::npos) << e.what();
  }
}
