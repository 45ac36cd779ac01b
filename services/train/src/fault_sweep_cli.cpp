#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>
#include <string>

#include "marc/train/delay_sweep_cli.hpp"
#include "marc/train/fault_sweep.hpp"

namespace marc::train {

namespace {

struct Values {
  std::string faults;
  int seeds = 20;
  std::uint64_t first_seed = 500;
  std::string controller;
  std::string json;
  bool list = false;
  bool relearn = false;
  bool from_default = false;
  std::string method = "thesis";
  bool each_seed = false;
  int candidates = 300;
  int batch = 4;
  int relearn_max_episodes = 4000;
};

std::string cell(double x, const char* fmt) {
  if (!std::isfinite(x)) return "inf";
  char b[32];
  std::snprintf(b, sizeof b, fmt, x);
  return b;
}

void print_row(const FaultSweepRow& r) {
  std::printf("%-13s %3d/%-3d %3d/%-3d %8s %8s %7s %7s  %7s %7s  %6s %6s  %s\n", r.fault.c_str(), r.rl_reached, r.seeds,
              r.fbl_reached, r.seeds, cell(r.rl_t_goal, "%.2f s").c_str(), cell(r.fbl_t_goal, "%.2f s").c_str(),
              cell(r.rl_final_error, "%.2f m").c_str(), cell(r.fbl_final_error, "%.2f m").c_str(),
              cell(r.test_mse_v, "%.4f").c_str(), cell(r.test_mse_omega, "%.4f").c_str(),
              cell(r.test_ratio_v, "%.2f").c_str(), cell(r.test_ratio_omega, "%.2f").c_str(),
              r.needs_new_controller ? "needs a new controller" : "");
  if (r.relearn_episodes > 0) {
    std::printf(
        "  relearned on it: %d episodes (%s, %.1f s), reached %d/%d at %s, v + omega halved in %d/%d, test %s %s = "
        "%s %s x the default's\n",
        r.relearn_episodes, r.relearn_converged ? "converged" : "not converged", r.relearn_s, r.relearned_reached,
        r.seeds, cell(r.relearned_t_goal, "%.2f s").c_str(), r.relearned_halved, r.seeds,
        cell(r.relearned_test_mse_v, "%.4f").c_str(), cell(r.relearned_test_mse_omega, "%.4f").c_str(),
        cell(r.relearned_ratio_v, "%.2f").c_str(), cell(r.relearned_ratio_omega, "%.2f").c_str());
  }
  std::fflush(stdout);
}

void run(const Values& v) {
  if (v.list) {
    for (const NamedFault& f : plant::named_faults()) std::printf("%-13s %s\n", f.name.c_str(), f.what.c_str());
    return;
  }
  FaultSweepOptions o;
  o.seeds = v.seeds;
  o.first_seed = v.first_seed;
  // The reference row first: nominal, then the faults asked for (all candidates by default).
  if (!v.faults.empty()) {
    o.faults.push_back(plant::named_fault("nominal"));
    std::stringstream in(v.faults);
    for (std::string name; std::getline(in, name, ',');) {
      if (name != "nominal") o.faults.push_back(plant::named_fault(name));
    }
  }
  o.relearn = v.relearn;
  o.relearn_max_episodes = v.relearn_max_episodes;
  o.relearn_from_default = v.from_default;
  o.relearn_method = v.method == "episodic" ? RelearnMethod::kEpisodic : RelearnMethod::kThesis;
  o.relearn_each_seed = v.each_seed;
  o.episodic.candidates = v.candidates;
  o.episodic.batch = v.batch;
  o.rl = controller_or_trained(v.controller);
  std::printf(
      "fault sweep: case 1's goal (%.0f m, %.0f m), the fault from step %d, seeds %llu..%llu; reached = goal flag "
      "by %.0f s; test = marc train's controller test on the faulted rover (%d random goals, mean over seeds); "
      "needs a new controller = Rl reaches in >= %.0f %% of seeds and a test MSE >= %.1f x nominal\n",
      o.goal.sim.goal_x, o.goal.sim.goal_y, 500, static_cast<unsigned long long>(o.first_seed),
      static_cast<unsigned long long>(o.first_seed + static_cast<std::uint64_t>(o.seeds) - 1), o.goal_time_limit,
      o.check.episodes, 100.0 * o.controllable, o.degraded_ratio);
  std::printf("%-13s %7s %7s %8s %8s %7s %7s  %7s %7s  %6s %6s\n", "fault", "Rl", "Fbl", "Rl t", "Fbl t", "Rl err",
              "Fbl err", "test v", "test w", "x v", "x w");
  const FaultSweepResult r = run_fault_sweep(o, print_row);
  std::printf("%d runs in %.1f s wall\n", r.runs, r.wall_s);
  if (!v.json.empty()) {
    write_json(r, o, v.json);
    std::printf("wrote %s\n", v.json.c_str());
  }
}

}  // namespace

void configure_fault_sweep(CLI::App& cmd) {
  auto v = std::make_shared<Values>();
  cmd.add_option("--faults", v->faults, "candidate faults, NAME,NAME,... (default: every one; --list names them)");
  cmd.add_option("--seeds", v->seeds, "seeds per fault")->check(CLI::PositiveNumber)->capture_default_str();
  cmd.add_option("--first-seed", v->first_seed, "first seed (sensor noise, the test's goals)")->capture_default_str();
  cmd.add_option("--controller", v->controller, "learned controller JSON (default: train one, marc train --seed 3)")
      ->check(CLI::ExistingFile);
  cmd.add_option("--json", v->json, "write the rows as JSON to FILE");
  cmd.add_flag("--relearn", v->relearn,
               "also learn a controller offline on each faulted rover (marc train, seed 3) and test it the same way");
  cmd.add_flag("--from-default", v->from_default,
               "relearn from the default controller's weights (as the agents do online) instead of random ones");
  cmd.add_option(
         "--method", v->method,
         "relearning: thesis (marc train's schedule, eq. 4.6) or episodic (direct policy search on whole tests, "
         "from the default)")
      ->check(CLI::IsMember({"thesis", "episodic"}))
      ->capture_default_str();
  cmd.add_flag("--each-seed", v->each_seed, "relearn once per seed (its learning seed), judged on that seed's test");
  cmd.add_option("--candidates", v->candidates, "episodic: candidates per relearning")
      ->check(CLI::NonNegativeNumber)
      ->capture_default_str();
  cmd.add_option("--batch", v->batch, "episodic: controller tests per candidate's score")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_option("--relearn-max-episodes", v->relearn_max_episodes, "learning episodes per fault before giving up")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  cmd.add_flag("--list", v->list, "list the candidate faults and exit");
  cmd.callback([v] { run(*v); });
}

}  // namespace marc::train
