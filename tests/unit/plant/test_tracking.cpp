// The tracking task's shared parts (plant/tracking.hpp): the text form of a track (what
// `marc_navigator --track`, `marc scenario track --track` and SYSTEM.yaml's mission take), the
// navigator's law toward a moving point, and the ground-truth score against the criterion.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "marc/plant/tracking.hpp"

namespace marc::plant {
namespace {

std::string error_of(const std::string& text) {
  try {
    (void)parse_track(text);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

TEST(Tracking, ParseTrackReadsTheShapesDefaultsAndKeysAndReadsItsOwnTextBack) {
  const TrackTask eight = parse_track("figure-eight");
  EXPECT_EQ(eight.trajectory.shape, TrajectoryShape::kFigureEight);
  EXPECT_DOUBLE_EQ(eight.trajectory.size, 5.0);
  EXPECT_DOUBLE_EQ(eight.trajectory.period, 40.0);
  EXPECT_DOUBLE_EQ(eight.duration, 60.0);
  EXPECT_DOUBLE_EQ(eight.trajectory.center_y, 0.0);
  // The circle is centred so that it starts at the origin heading east, as the rover does.
  const TrackTask c = parse_track("circle,size=3,period=30,duration=45.5");
  EXPECT_EQ(c.trajectory.shape, TrajectoryShape::kCircle);
  EXPECT_DOUBLE_EQ(c.trajectory.size, 3.0);
  EXPECT_DOUBLE_EQ(c.trajectory.period, 30.0);
  EXPECT_DOUBLE_EQ(c.duration, 45.5);
  const TrajectoryPoint p0 = Trajectory(c.trajectory).at(0.0);
  EXPECT_NEAR(p0.x, 0.0, 1e-12);
  EXPECT_NEAR(p0.y, 0.0, 1e-12);
  EXPECT_NEAR(p0.theta, 0.0, 1e-12);
  for (const TrackTask& t : {eight, c}) {
    const TrackTask back = parse_track(to_string(t));
    EXPECT_EQ(back.trajectory.shape, t.trajectory.shape);
    EXPECT_DOUBLE_EQ(back.trajectory.size, t.trajectory.size);
    EXPECT_DOUBLE_EQ(back.trajectory.period, t.trajectory.period);
    EXPECT_DOUBLE_EQ(back.trajectory.center_y, t.trajectory.center_y);
    EXPECT_DOUBLE_EQ(back.duration, t.duration);
  }
  EXPECT_EQ(to_string(eight), "figure-eight,size=5,period=40,duration=60");
}

TEST(Tracking, ParseTrackRefusesBadTextNamingThePartAndTheForm) {
  for (const auto& [text, part] :
       std::initializer_list<std::pair<std::string, std::string>>{{"", "empty"},
                                                                  {"square", "unknown shape 'square'"},
                                                                  {"circle,size", "'size' is not KEY=VALUE"},
                                                                  {"circle,radius=3", "unknown key 'radius'"},
                                                                  {"circle,size=abc", "size 'abc' is not a number"},
                                                                  {"circle,size=3m", "size '3m' is not a number"},
                                                                  {"circle,size=nan", "is not a number"},
                                                                  {"circle,size=0", "size 0 is outside"},
                                                                  {"figure-eight,period=-4", "period -4 is outside"},
                                                                  {"figure-eight,duration=1e9", "is outside"}}) {
    const std::string e = error_of(text);
    EXPECT_NE(e.find(part), std::string::npos) << text << ": " << e;
    EXPECT_NE(e.find("figure-eight|circle"), std::string::npos) << "no accepted form in: " << e;
  }
}

TEST(Tracking, TheNavigatorLawAimsAtThePointAndIsClampedToTheNavigatorsLimits) {
  const NavigatorConfig nav;
  // 2 m ahead, 1 m to the left, heading east: v = K_X * 2, w = K_th * atan2(1, 2).
  const auto vw = navigator_law(nav, 1.0, 1.0, 0.0, 3.0, 2.0);
  EXPECT_NEAR(vw[0], nav.k_x * 2.0, 1e-12);
  EXPECT_NEAR(vw[1], nav.k_theta * std::atan2(1.0, 2.0), 1e-12);
  const auto far = navigator_law(nav, 0.0, 0.0, 0.0, 10.0, -10.0);
  EXPECT_DOUBLE_EQ(far[0], nav.v_max);
  EXPECT_NEAR(far[1], nav.k_theta * -std::numbers::pi / 4.0, 1e-12);
  const auto close = navigator_law(nav, 0.0, 0.0, 0.0, 0.01, 0.02);  // inside the heading dead band
  EXPECT_DOUBLE_EQ(close[1], 0.0);
  EXPECT_NEAR(close[0], nav.k_x * 0.01, 1e-12);
}

TEST(Tracking, TheScoreCountsOnlySettledSamplesAgainstTheCriterion) {
  TrackingScore s;  // settle 20 s, RMS <= 1 m, max <= 2 m
  EXPECT_FALSE(s.passed()) << "no settled sample: nothing was tracked";
  s.add(0.0, 5.0);  // large while settling: not in the RMS or the settled max
  s.add(19.99, 4.0);
  s.add(20.0, 0.6);
  s.add(30.0, 0.8);
  EXPECT_EQ(s.samples(), 4);
  EXPECT_EQ(s.settled_samples(), 2);
  EXPECT_NEAR(s.rms(), std::sqrt((0.36 + 0.64) / 2.0), 1e-12);
  EXPECT_DOUBLE_EQ(s.max(), 0.8);
  EXPECT_DOUBLE_EQ(s.max_all(), 5.0);
  EXPECT_DOUBLE_EQ(s.final(), 0.8);
  EXPECT_TRUE(s.passed());
  s.add(40.0, 2.1);  // one step beyond the max bound fails the run although the RMS is < 1 m
  EXPECT_LT(s.rms(), 1.5);
  EXPECT_FALSE(s.passed());

  TrackingScore r;
  for (int i = 0; i < 10; ++i) r.add(20.0 + i, 1.1);  // RMS above 1 m, max within 2 m
  EXPECT_FALSE(r.passed());

  TrackingScore n;
  n.add(25.0, 0.1);
  n.add(26.0, std::numeric_limits<double>::quiet_NaN());
  EXPECT_FALSE(n.finite());
  EXPECT_TRUE(std::isinf(n.rms()));
  EXPECT_FALSE(n.passed());
}

}  // namespace
}  // namespace marc::plant
