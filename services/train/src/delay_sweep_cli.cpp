#include "marc/train/delay_sweep_cli.hpp"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>

#include "marc/train/delay_sweep.hpp"
#include "marc/train/train.hpp"

namespace marc::train {

namespace {

struct Values {
  std::string task = "both";
  std::string delays = "0..63";
  int seeds = 20;
  std::uint64_t first_seed = 500;
  std::string trajectory = "figure-eight";
  std::string controller;
  bool until_all_fail = false;
  std::string json;
  std::string save_controller;
  bool quiet = false;
};

std::string cell(double x, const char* fmt) {
  if (!std::isfinite(x)) return "inf";
  char b[32];
  std::snprintf(b, sizeof b, fmt, x);
  return b;
}

void print_row(const DelaySweepRow& r) {
  const bool tracking = r.task == SweepTask::kTracking;
  std::printf("%-8s %-14s %5d %5d/%-3d %5.2f  %10s %10s %10s  %6.3f\n", std::string(to_string(r.task)).c_str(),
              std::string(to_string(r.controller)).c_str(), r.delay_steps, r.passed, r.seeds, r.pass_fraction,
              cell(r.median, tracking ? "%.3f m" : "%.2f s").c_str(), cell(r.median_max_error, "%.3f m").c_str(),
              cell(r.median_final_error, "%.3f m").c_str(), r.wall_s / r.seeds);
  std::fflush(stdout);
}

void run(const Values& v) {
  DelaySweepOptions o;
  o.delays = parse_delay_list(v.delays);
  o.seeds = v.seeds;
  o.first_seed = v.first_seed;
  o.stop_when_all_failed = v.until_all_fail;
  if (v.task == "tracking") o.tasks = {SweepTask::kTracking};
  if (v.task == "goal") o.tasks = {SweepTask::kGoal};
  if (v.trajectory == "circle") {
    // Centred at (0, R): it starts at the SPEC initial state (origin, heading east).
    o.tracking.trajectory.shape = plant::TrajectoryShape::kCircle;
    o.tracking.trajectory.center_y = o.tracking.trajectory.size;
  }
  o.rl = controller_or_trained(v.controller);
  if (!v.save_controller.empty()) {
    brains::save_controller(o.rl, v.save_controller);
    std::printf("wrote the learned controller to %s\n", v.save_controller.c_str());
  }
  const TrackingCriterion& c = o.tracking.criterion;
  std::printf(
      "delay sweep: all motors delayed by k T_s from step %lld (case 4), seeds %llu..%llu\n"
      "  tracking (%s): fail if RMS COM error for t >= %.0f s > %.2f m, or any error after "
      "settling > %.2f m, or state not finite\n"
      "  goal (%.0f m, %.0f m): fail if no goal flag by %.0f s (2 x nominal 20 s)\n",
      static_cast<long long>(o.delay_start_step), static_cast<unsigned long long>(o.first_seed),
      static_cast<unsigned long long>(o.first_seed + static_cast<std::uint64_t>(o.seeds) - 1), v.trajectory.c_str(),
      c.settle_time, c.max_rms, c.max_error, o.goal.sim.goal_x, o.goal.sim.goal_y, o.goal_time_limit);
  std::printf("%-8s %-14s %5s %9s %5s  %10s %10s %10s  %6s\n", "task", "controller", "delay", "passed", "frac",
              "median", "med max", "med final", "s/seed");
  const DelaySweepResult r = run_delay_sweep(o, [&v](const DelaySweepRow& row) {
    if (!v.quiet) print_row(row);
  });
  std::printf(
      "thresholds (first delay [T_s] with < half / no seed within bounds; thesis: fails "
      "from):\n");
  for (const DelayThreshold& t : r.thresholds) {
    const auto k = [&t](int d) { return d >= 0 ? std::to_string(d) : "> " + std::to_string(t.last_delay); };
    std::printf("  %-8s %-14s  < half: %-6s  none: %-6s  thesis: %d\n", std::string(to_string(t.task)).c_str(),
                std::string(to_string(t.controller)).c_str(), k(t.first_below_half).c_str(), k(t.first_none).c_str(),
                t.thesis_fails_from);
  }
  std::printf("%d runs in %.1f s wall: %.3f s per run (one seed, one controller, one delay)\n", r.runs, r.wall_s,
              r.wall_per_run_s());
  if (!v.json.empty()) {
    write_json(r, o, v.json);
    std::printf("wrote %s\n", v.json.c_str());
  }
  std::fflush(stdout);
}

}  // namespace

brains::Controller controller_or_trained(const std::string& file) {
  if (!file.empty()) return brains::load_controller_file(file);
  std::printf("no --controller: training one in-process (marc train --seed 3)\n");
  std::fflush(stdout);
  TrainOptions t;
  t.seed = 3;
  t.evaluate_case1 = false;
  t.write_png = false;
  const TrainReport r = train(t);
  if (!r.converged) throw std::runtime_error("training did not converge; pass --controller FILE");
  std::printf("trained in %.1f s (%d episodes)\n", r.wall_s, r.learning_episodes);
  return r.controller;
}

void configure_delay_sweep(CLI::App& cmd) {
  auto v = std::make_shared<Values>();
  cmd.add_option("--task", v->task, "tracking, goal or both")
      ->check(CLI::IsMember({"tracking", "goal", "both"}))
      ->capture_default_str();
  cmd.add_option("--delays", v->delays, "delays in periods T_s: A..B or A,B,C (0..63)")->capture_default_str();
  cmd.add_option("--seeds", v->seeds, "seeds per delay")->check(CLI::PositiveNumber)->capture_default_str();
  cmd.add_option("--first-seed", v->first_seed, "first seed (sensor noise)")->capture_default_str();
  cmd.add_option("--trajectory", v->trajectory, "tracking reference: figure-eight or circle")
      ->check(CLI::IsMember({"figure-eight", "circle"}))
      ->capture_default_str();
  cmd.add_option("--controller", v->controller, "learned controller JSON (default: train one, marc train --seed 3)")
      ->check(CLI::ExistingFile);
  cmd.add_flag("--until-all-fail", v->until_all_fail,
               "stop after the delay at which every controller has had no seed passing");
  cmd.add_option("--json", v->json, "write the rows as JSON to FILE");
  cmd.add_option("--save-controller", v->save_controller,
                 "write the learned controller used (trained or loaded) to FILE");
  cmd.add_flag("--quiet", v->quiet, "no row lines while running (summary only)");
  cmd.callback([v] { run(*v); });
}

}  // namespace marc::train
