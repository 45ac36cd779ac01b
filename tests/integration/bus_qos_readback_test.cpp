// What each vendor's writer and reader actually got equals what the QoS file says, for every
// profile of qos/marc.qos.yaml.
#include <gtest/gtest.h>

#include <memory>

#include "marc/bus/bus.hpp"

using namespace marc;

namespace {

constexpr int kDomainReadback = 120;  // + 0 Fast, + 1 Cyclone

class QosReadback : public testing::TestWithParam<bus::Vendor> {};

TEST_P(QosReadback, EveryProfileIsAppliedAsWritten) {
  const auto v = GetParam();
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  auto part = bus::make_participant({v, kDomainReadback + (v == bus::Vendor::kFastDds ? 0 : 1), "qos"}, qos);
  ASSERT_GE(qos->profiles().size(), 8u);
  for (const auto& [name, profile] : qos->profiles()) {
    SCOPED_TRACE("profile " + name);
    bus::Writer<agents::AgentStatus> w(*part, "test/qos/" + name, profile);
    bus::Reader<agents::AgentStatus> r(*part, "test/qos/" + name, profile);
    const auto wq = w.actual_qos();
    EXPECT_TRUE(wq.same_policies(profile)) << "writer got:\n" << wq.describe() << "file says:\n" << profile.describe();
    // Reader-side view: no ownership strength, the durability service is a writer policy.
    bus::QosProfile expect_r = profile;
    expect_r.ownership_strength = 0;
    expect_r.durability_service_depth = profile.depth;
    const auto rq = r.actual_qos();
    EXPECT_TRUE(rq.same_policies(expect_r)) << "reader got:\n"
                                            << rq.describe() << "file says:\n"
                                            << expect_r.describe();
  }
}

INSTANTIATE_TEST_SUITE_P(BothVendors, QosReadback, testing::Values(bus::Vendor::kFastDds, bus::Vendor::kCycloneDds),
                         [](const testing::TestParamInfo<bus::Vendor>& p) {
                           return p.param == bus::Vendor::kFastDds ? "Fast" : "Cyclone";
                         });

}  // namespace
