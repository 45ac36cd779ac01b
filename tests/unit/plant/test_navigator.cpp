// Navigator: the reference generator (corrected eq. 6.41-6.43) and the proportional kinematic
// law, checked directly against hand-worked values (defaults K_X = K_Y = 1, K_theta = 2,
// |v_ref| <= 3 m/s, |w_ref| <= pi rad/s).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "marc/plant/navigator.hpp"

namespace marc::plant {
namespace {

constexpr double kPi = std::numbers::pi;

// The reference walks from the start to the end point in m equal increments per axis
// (dX = |X_end - X_0| / m), in the direction of the end point, and stops exactly there.
TEST(Navigator, ReferenceWalksInEqualIncrementsAndStopsAtTheGoal) {
  NavigatorConfig cfg;
  cfg.increments = 200;
  Navigator nav(cfg);
  nav.start(2.0, 1.0, -8.0, 41.0);  // dX = 10 / 200 = 0.05 (decreasing), dY = 40 / 200 = 0.2
  for (int n = 1; n <= 100; ++n) {
    const NavigatorOutput& o = nav.update(0.0, 0.0, 0.0);  // the pose does not move the reference
    ASSERT_NEAR(o.x_ref, 2.0 - 0.05 * n, 1e-12) << n;
    ASSERT_NEAR(o.y_ref, 1.0 + 0.2 * n, 1e-12) << n;
    ASSERT_FALSE(o.reference_at_end) << n;
  }
  // Halfway: on the straight line between start and end.
  EXPECT_NEAR(nav.output().x_ref, -3.0, 1e-12);
  EXPECT_NEAR(nav.output().y_ref, 21.0, 1e-12);
  for (int n = 101; n <= 198; ++n) ASSERT_FALSE(nav.update(0.0, 0.0, 0.0).reference_at_end) << n;
  // By step m it is at the end point exactly, and stays there (no overshoot, no chatter).
  for (int n = 199; n <= 200; ++n) (void)nav.update(0.0, 0.0, 0.0);
  for (int n = 0; n < 50; ++n) {
    const NavigatorOutput& o = nav.update(0.0, 0.0, 0.0);
    ASSERT_TRUE(o.reference_at_end);
    ASSERT_EQ(o.x_ref, -8.0);
    ASSERT_EQ(o.y_ref, 41.0);
  }
  EXPECT_FALSE(nav.output().goal_reached);  // the rover is not there
  EXPECT_NEAR(nav.output().distance_to_goal, std::hypot(8.0, 41.0), 1e-12);

  // An axis with no distance to cover stays put.
  Navigator flat(cfg);
  flat.start(5.0, 3.0, 15.0, 3.0);
  for (int n = 0; n < 10; ++n) EXPECT_EQ(flat.update(5.0, 3.0, 0.0).y_ref, 3.0);
  EXPECT_NEAR(flat.output().x_ref, 5.0 + 10 * 0.05, 1e-12);
}

// One increment: the reference is at the end point after the first update, so the law acts on
// the pose error to the goal directly.
Navigator at_goal_reference(double x_end, double y_end) {
  NavigatorConfig cfg;
  cfg.increments = 1;
  Navigator nav(cfg);
  nav.start(0.0, 0.0, x_end, y_end);
  return nav;
}

TEST(Navigator, KinematicLawSignsAndMagnitudesForHandWorkedPoses) {
  {  // goal ahead and to the left: forward, turn left (CCW, w > 0)
    Navigator nav = at_goal_reference(1.0, 0.5);
    const NavigatorOutput& o = nav.update(0.0, 0.0, 0.0);
    EXPECT_NEAR(o.theta_ref, std::atan2(0.5, 1.0), 1e-15);
    EXPECT_NEAR(o.v_ref, 1.0, 1e-15);                             // K_X e_X cos 0 + K_Y e_Y sin 0
    EXPECT_NEAR(o.omega_ref, 2.0 * std::atan2(0.5, 1.0), 1e-15);  // 0.9273 rad/s
  }
  {  // goal ahead and to the right: forward, turn right (w < 0)
    Navigator nav = at_goal_reference(1.0, -0.5);
    const NavigatorOutput& o = nav.update(0.0, 0.0, 0.0);
    EXPECT_NEAR(o.v_ref, 1.0, 1e-15);
    EXPECT_NEAR(o.omega_ref, -0.927295218001612, 1e-12);
  }
  {  // heading 30 deg, goal (0.6, 0.2) from (0.1, -0.1): the error projected on the heading
    Navigator nav = at_goal_reference(0.6, 0.2);
    const double th = kPi / 6;
    const NavigatorOutput& o = nav.update(0.1, -0.1, th);
    EXPECT_NEAR(o.v_ref, 0.5 * std::cos(th) + 0.3 * std::sin(th), 1e-15);  // 0.5830 m/s
    EXPECT_NEAR(o.omega_ref, 2.0 * (std::atan2(0.3, 0.5) - th), 1e-15);    // 0.0337 rad/s
    EXPECT_GT(o.omega_ref, 0.0);
  }
  {  // goal straight behind: back up (v < 0), the heading error is pi -> w saturated at pi
    Navigator nav = at_goal_reference(-1.0, 0.0);
    const NavigatorOutput& o = nav.update(0.0, 0.0, 0.0);
    EXPECT_NEAR(o.v_ref, -1.0, 1e-15);
    EXPECT_NEAR(std::abs(o.omega_ref), kPi, 1e-12);
  }
  {  // goal abeam (90 deg left): no forward speed, turn left
    Navigator nav = at_goal_reference(0.0, 1.0);
    const NavigatorOutput& o = nav.update(0.0, 0.0, 0.0);
    EXPECT_NEAR(o.v_ref, 0.0, 1e-15);
    EXPECT_NEAR(o.omega_ref, kPi, 1e-12);  // 2 * pi/2 = pi: at the limit
  }
  {  // across the +-pi cut: heading 3.0 rad, goal at -2.9927 rad: turn the short way (w > 0)
    Navigator nav = at_goal_reference(-1.0, -0.15);
    const NavigatorOutput& o = nav.update(0.0, 0.0, 3.0);
    const double err = std::atan2(-0.15, -1.0) + 2 * kPi - 3.0;  // 0.2905 rad
    EXPECT_NEAR(o.omega_ref, 2.0 * err, 1e-12);
    EXPECT_NEAR(o.v_ref, -std::cos(3.0) - 0.15 * std::sin(3.0), 1e-15);  // ahead: 0.969 m/s
    EXPECT_GT(o.v_ref, 0.0);
  }
}

TEST(Navigator, ReferencesSaturateAtTheTableLimits) {
  {  // 5 m ahead: K_X e = 5 m/s -> 3 m/s
    Navigator nav = at_goal_reference(5.0, 0.0);
    EXPECT_EQ(nav.update(0.0, 0.0, 0.0).v_ref, 3.0);
  }
  {  // 5 m behind: -3 m/s
    Navigator nav = at_goal_reference(-5.0, 0.0);
    EXPECT_EQ(nav.update(0.0, 0.0, 0.0).v_ref, -3.0);
  }
  {  // heading error -2.214 rad (goal at 0.927 rad, heading pi): 2 x -2.214 = -4.43 -> -pi
    Navigator nav = at_goal_reference(3.0, 4.0);
    const NavigatorOutput& o = nav.update(0.0, 0.0, kPi);
    EXPECT_EQ(o.omega_ref, -kPi);
    EXPECT_NEAR(o.v_ref, -3.0, 1e-12);  // K_X 3 cos(pi) + K_Y 4 sin(pi) = -3: at the limit
  }
  {  // smaller limits are honoured too
    NavigatorConfig cfg;
    cfg.increments = 1;
    cfg.v_max = 0.5;
    cfg.omega_max = 0.25;
    Navigator nav(cfg);
    nav.start(0.0, 0.0, 2.0, 2.0);
    const NavigatorOutput& o = nav.update(0.0, 0.0, 0.0);
    EXPECT_EQ(o.v_ref, 0.5);
    EXPECT_EQ(o.omega_ref, 0.25);
  }
}

TEST(Navigator, StopsAtTheGoalAndHoldsTheHeadingInsideTheDeadband) {
  Navigator nav = at_goal_reference(10.0, 0.0);
  // Reference at the end, rover 0.3 m short (tolerance 0.25 m): still driving.
  NavigatorOutput o = nav.update(9.7, 0.0, 0.0);
  EXPECT_TRUE(o.reference_at_end);
  EXPECT_FALSE(o.goal_reached);
  EXPECT_NEAR(o.v_ref, 0.3, 1e-12);
  // Within 4 cm of the reference (deadband 5 cm): the heading is held and w_ref = 0, even for
  // an error that would otherwise call for a sharp turn.
  Navigator near = at_goal_reference(10.0, 0.0);
  (void)near.update(9.0, 0.0, 0.0);  // theta_ref 0 from far away
  o = near.update(10.0, 0.04, 0.5);  // 4 cm to the side of the reference
  EXPECT_EQ(o.theta_ref, 0.0);
  EXPECT_TRUE(o.goal_reached);  // (within tolerance too)
  // Within tolerance: goal reached, both references 0 ...
  o = nav.update(9.8, 0.1, 0.2);
  EXPECT_TRUE(o.goal_reached);
  EXPECT_EQ(o.v_ref, 0.0);
  EXPECT_EQ(o.omega_ref, 0.0);
  // ... latched: the rover drifting off again does not restart the task.
  o = nav.update(8.0, -2.0, 1.0);
  EXPECT_TRUE(o.goal_reached);
  EXPECT_EQ(o.v_ref, 0.0);
  EXPECT_EQ(o.omega_ref, 0.0);
  // Until a new task starts.
  nav.start(8.0, -2.0, 10.0, 0.0);
  EXPECT_FALSE(nav.output().goal_reached);
  EXPECT_GT(nav.update(8.0, -2.0, kPi / 4).v_ref, 0.0);

  // Deadband without the goal: reference 3 cm from the pose, not at the end: w = 0.
  NavigatorConfig cfg;
  cfg.increments = 1000;
  Navigator slow(cfg);
  slow.start(0.0, 0.0, 30.0, 0.0);  // dX = 0.03 m per step
  o = slow.update(0.0, 0.0, 1.0);
  EXPECT_FALSE(o.reference_at_end);
  EXPECT_EQ(o.omega_ref, 0.0);
  EXPECT_NEAR(o.v_ref, 0.03 * std::cos(1.0), 1e-15);
}

TEST(Navigator, RejectsInvalidConfiguration) {
  NavigatorConfig c;
  c.increments = 0;
  EXPECT_THROW(Navigator{c}, std::invalid_argument);
  c = {};
  c.k_theta = 0.0;
  EXPECT_THROW(Navigator{c}, std::invalid_argument);
  c = {};
  c.omega_max = -1.0;
  EXPECT_THROW(Navigator{c}, std::invalid_argument);
}

}  // namespace
}  // namespace marc::plant
