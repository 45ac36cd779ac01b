// marc_navigator: the kinematic loop (reference generator + proportional controller, SPEC §5)
// as a DDS participant. Goal + state estimate -> reference (v_ref, omega_ref, X/Y/theta_ref).
// The logic: marc::apps::Navigator (services/apps/navigator/include/marc/apps/navigator.hpp).
#include "marc/apps/navigator.hpp"

using namespace marc;

int main(int argc, char** argv) {
  service::Options opt{"navigator", common::Role::ROLE_NAVIGATOR};
  std::vector<double> goal;
  double tolerance = 0.25;
  brains::OnlineLearningParams learn;
  bool no_test_first = false;
  std::string state_path;
  std::string track;
  return service::run(
      argc, argv, "marc_navigator: reference generator + kinematic controller on DDS", opt,
      [&](CLI::App& app) {
        app.add_option("--goal", goal, "start with this goal X Y [m] (as goal id 1), before any on the topic")
            ->expected(2);
        app.add_option("--track", track,
                       "the trajectory-tracking task instead of a goal: figure-eight|circle[,size=M][,period=S]"
                       "[,duration=S] (defaults 5 m, 40 s, 60 s)")
            ->excludes(app.get_option("--goal"));
        app.add_option("--tolerance", tolerance, "goal tolerance [m] of --goal")
            ->check(CLI::Range(0.01, 100.0))
            ->capture_default_str();
        app.add_option("--learn-horizon", learn.horizon, "learning sessions: steps per learning episode")
            ->check(CLI::Range(1, 100000))
            ->capture_default_str();
        app.add_option("--learn-test-every", learn.test_every, "learning sessions: learning episodes between tests")
            ->check(CLI::Range(1, 10000))
            ->capture_default_str();
        app.add_option("--learn-test-horizon", learn.test_horizon,
                       "learning sessions: at most this many steps per test")
            ->check(CLI::Range(1, 100000))
            ->capture_default_str();
        app.add_option("--learn-budget", learn.time_budget,
                       "learning sessions: default time budget [s of sim time] (a CMD_LEARN's own budget wins)")
            ->check(CLI::Range(0.01, 1.0e5))
            ->capture_default_str();
        app.add_option(
            "--state", state_path,
            "file of the task's progress (rewritten every step): a restarted navigator resumes its goal from it");
        app.add_flag("--learn-no-test-first", no_test_first,
                     "learning sessions: explore at once instead of testing the starting controller first");
      },
      [&](service::Context& ctx) {
        learn.test_first = !no_test_first;
        learn.seed = ctx.opt.seed;
        brains::validate(learn);
        apps::Navigator nav(ctx, apps::goal_option(goal, tolerance), learn, state_path, apps::track_option(track));
        return nav.run();
      });
}
