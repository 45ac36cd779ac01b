// What the tools (marc topic, marc record, marc play) read a topic with: the weakest policies
// the discovered writers offer, and a deadline only where ownership needs one (issue 23 §6).
#include <gtest/gtest.h>

#include <chrono>

#include "marc/bus/tool_qos.hpp"

using namespace marc;
using namespace std::chrono_literals;

namespace {

bus::DiscoveredEndpoint writer(const std::string& topic, bus::Reliability r, bus::Durability d, bus::Duration dl,
                               std::uint8_t id) {
  bus::DiscoveredEndpoint e{true, topic, "T", {}, {}, {}, "cyclonedds"};
  e.guid.bytes[15] = id;
  e.reliability = r;
  e.durability = d;
  e.deadline = dl;
  return e;
}

TEST(ToolQos, TheWeakestOfferedIsWhatEveryWriterMatchesAndTheLongestDeadline) {
  const std::string t = "marc/control/wheel_command";
  using R = bus::Reliability;
  using D = bus::Durability;
  auto o = bus::weakest_offered(
      {writer(t, R::kReliable, D::kTransientLocal, 30ms, 1), writer(t, R::kReliable, D::kVolatile, 50ms, 2),
       writer("other", R::kBestEffort, D::kVolatile, 10ms, 3)},
      t);
  EXPECT_EQ(o.writers, 2);
  EXPECT_EQ(o.reliability, R::kReliable);
  EXPECT_EQ(o.durability, D::kVolatile);
  EXPECT_EQ(o.deadline, bus::Duration(50ms));
  // One writer without a deadline (a lockstep stream): none requested.
  o = bus::weakest_offered(
      {writer(t, R::kReliable, D::kVolatile, 30ms, 1), writer(t, R::kBestEffort, D::kVolatile, bus::kInfinite, 2)}, t);
  EXPECT_EQ(o.reliability, R::kBestEffort);
  EXPECT_EQ(o.deadline, bus::kInfinite);
  EXPECT_EQ(bus::weakest_offered({}, t).deadline, bus::kInfinite);  // nobody writes: nothing asked
}

TEST(ToolQos, OnlyAnExclusiveTopicKeepsTheOfferedDeadline) {
  const auto file = bus::QosFile::load(bus::QosFile::default_path());
  const auto wheel = bus::tool_qos(file, "marc/control/wheel_command", bus::Reliability::kBestEffort,
                                   bus::Durability::kVolatile, 30ms);
  EXPECT_EQ(wheel.ownership, bus::Ownership::kExclusive);
  EXPECT_EQ(wheel.deadline, bus::Duration(30ms));
  EXPECT_EQ(wheel.liveliness_lease, bus::kInfinite);
  const auto est =
      bus::tool_qos(file, "marc/estimation/state", bus::Reliability::kBestEffort, bus::Durability::kVolatile, 30ms);
  EXPECT_EQ(est.ownership, bus::Ownership::kShared);
  EXPECT_EQ(est.deadline, bus::kInfinite);  // a shared stream: a tool asks no deadline
  const auto adapted =
      bus::tool_qos(file, "someone/else", bus::Reliability::kReliable, bus::Durability::kTransientLocal, 30ms);
  EXPECT_EQ(adapted.name, "adapted");
  EXPECT_EQ(adapted.depth, 64);
  EXPECT_EQ(adapted.deadline, bus::kInfinite);
}

}  // namespace
