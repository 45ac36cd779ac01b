// marc bridge --foxglove: what the estimate and the GPS become in Foxglove's well-known schemas
// (marc::bridge::WellKnown). Bridge.* checks the same messages against @foxglove/schemas live.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "marc/bridge/well_known.hpp"

using marc::bridge::WellKnown;
using nlohmann::json;

namespace {

marc::estimation::StateEstimate estimate(double x, double y, double theta) {
  marc::estimation::StateEstimate e;
  e.x(x);
  e.y(y);
  e.theta(theta);
  return e;
}

json of(const std::vector<marc::bridge::Derived>& d, std::size_t channel) {
  for (const auto& x : d) {
    if (x.channel == channel) return json::parse(x.json);
  }
  return nullptr;
}

TEST(WellKnown, TheEstimateIsAPoseAndATransformWithTheHeadingAsAQuaternionAboutZ) {
  WellKnown wk;
  const auto d = wk.on_estimate(estimate(3.0, -2.0, M_PI / 2), 1'500'000'123ULL);
  const json pose = of(d, WellKnown::kPose), tf = of(d, WellKnown::kTf);
  ASSERT_FALSE(pose.is_null());
  ASSERT_FALSE(tf.is_null());
  EXPECT_EQ(pose["timestamp"]["sec"], 1);
  EXPECT_EQ(pose["timestamp"]["nsec"], 500000123);
  EXPECT_EQ(pose["frame_id"], "map");
  EXPECT_EQ(pose["pose"]["position"]["x"], 3.0);
  EXPECT_EQ(pose["pose"]["position"]["y"], -2.0);
  EXPECT_NEAR(pose["pose"]["orientation"]["z"].get<double>(), std::sqrt(0.5), 1e-12);
  EXPECT_NEAR(pose["pose"]["orientation"]["w"].get<double>(), std::sqrt(0.5), 1e-12);
  EXPECT_EQ(tf["parent_frame_id"], "map");
  EXPECT_EQ(tf["child_frame_id"], "base_link");
  EXPECT_EQ(tf["translation"]["x"], 3.0);
  EXPECT_EQ(tf["rotation"], pose["pose"]["orientation"]);
}

TEST(WellKnown, ThePathKeepsAPoseEveryFiveCentimetresAndIsSentEveryFiftiethEstimate) {
  WellKnown wk;
  int paths = 0;
  json last;
  constexpr double kStep = 1.0 / 64;  // exact in binary: 4 steps (6.25 cm) are the first >= 5 cm
  for (int i = 0; i < 200; ++i) {
    const auto d = wk.on_estimate(estimate(kStep * i, 0.0, 0.0), static_cast<std::uint64_t>(i) * 10'000'000ULL);
    if (const json p = of(d, WellKnown::kPath); !p.is_null()) {
      ++paths;
      last = p;
    }
  }
  EXPECT_EQ(paths, 4);                   // estimates 0, 50, 100, 150
  EXPECT_EQ(wk.path_size(), 50u);        // every 4th estimate
  ASSERT_EQ(last["poses"].size(), 38u);  // at estimate 150: 0, 4, ..., 148
  EXPECT_EQ(last["poses"].back()["position"]["x"].get<double>(), 148 * kStep);
}

TEST(WellKnown, AFullPathDropsEveryOtherPoseAndStaysBounded) {
  WellKnown wk;
  for (int i = 0; i < 5000; ++i) (void)wk.on_estimate(estimate(0.1 * i, 0.0, 0.0), 0);
  EXPECT_LE(wk.path_size(), 2000u);
  EXPECT_GT(wk.path_size(), 1000u);
}

TEST(WellKnown, GpsMetresBecomeDegreesAboutTheOrigin) {
  WellKnown at_equator(0.0, 0.0), at_sheffield(53.381, -1.486);
  marc::sensors::GpsSample g;
  g.position({111319.49, 110574.28, 12.0});  // one degree of longitude and of latitude at the equator (WGS-84)
  const json fix = of(at_equator.on_gps(g, 0), WellKnown::kGps);
  ASSERT_FALSE(fix.is_null());
  EXPECT_NEAR(fix["latitude"].get<double>(), 1.0, 1e-4);
  EXPECT_NEAR(fix["longitude"].get<double>(), 1.0, 1e-4);
  EXPECT_EQ(fix["altitude"], 12.0);
  EXPECT_EQ(fix["position_covariance"].size(), 9u);
  EXPECT_EQ(fix["position_covariance_type"], 0);
  g.position({0.0, 0.0, 0.0});
  const json home = of(at_sheffield.on_gps(g, 0), WellKnown::kGps);
  EXPECT_EQ(home["latitude"], 53.381);
  EXPECT_EQ(home["longitude"], -1.486);
  // 1 km east at 53.381° N: the prime vertical radius there (6,391.9 km) times cos 53.381°
  // makes 0.0150275° (1.67 times the 0.0089832° of the equator).
  g.position({1000.0, 0.0, 0.0});
  const double dlon = of(at_sheffield.on_gps(g, 0), WellKnown::kGps)["longitude"].get<double>() + 1.486;
  EXPECT_NEAR(dlon, 0.0150275, 1e-6);
}

TEST(WellKnown, EverySchemaIsAJsonSchemaTitledWithItsWellKnownName) {
  for (const auto& c : WellKnown::channels()) {
    const json s = json::parse(c.schema);
    EXPECT_EQ(s["title"], c.schema_name);
    EXPECT_EQ(s["type"], "object");
    EXPECT_TRUE(s["properties"].contains("timestamp")) << c.topic;
  }
}

}  // namespace
