#include "marc/train/delay_sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <stdexcept>

#include "marc/base/text_file.hpp"
#include "marc/plant/faults.hpp"

namespace marc::train {

std::string_view to_string(SweepTask t) { return t == SweepTask::kTracking ? "tracking" : "goal"; }

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// The goal task runs the navigator's law with Fbl-simple or Rl: the "/nav" variants are the
// same runs there, and K&P needs a trajectory.
bool applies(SweepTask task, TrackingController c) {
  return task == SweepTask::kTracking || c == TrackingController::kFblSimple || c == TrackingController::kRl;
}

int thesis_fails_from(TrackingController c) {
  return c == TrackingController::kRl || c == TrackingController::kRlNav ? 10 : 4;
}

struct SeedOutcome {
  bool pass = false;
  double metric = kInf;
  double max_error = kInf;
  double final_error = kInf;
};

SeedOutcome run_one(const DelaySweepOptions& opt, SweepTask task, TrackingController c, int k, std::uint64_t seed) {
  const std::vector<plant::FaultSpec> faults =
      k > 0 ? plant::thesis_case_faults(plant::ThesisCase::kCase4, k, opt.delay_start_step)
            : std::vector<plant::FaultSpec>{};
  SeedOutcome s;
  if (task == SweepTask::kTracking) {
    TrackingTaskOptions t = opt.tracking;
    t.sim.seed = seed;
    t.faults.insert(t.faults.end(), faults.begin(), faults.end());
    const TrackingTaskResult r = run_tracking_task(c, t, opt.rl);
    s.pass = r.passed;
    s.metric = r.rms_error;
    s.max_error = r.max_error;
    s.final_error = r.final_error;
    return s;
  }
  GoalTaskOptions g = opt.goal;
  g.sim.seed = seed;
  g.faults.insert(g.faults.end(), faults.begin(), faults.end());
  const GoalTaskResult r = c == TrackingController::kRl ? run_goal_task(opt.rl, g) : run_goal_task_fbl(g);
  s.metric = r.goal_reached ? r.t_goal : kInf;
  s.final_error = std::isfinite(r.final_error) ? r.final_error : kInf;
  s.max_error = s.final_error;
  s.pass = r.goal_reached && r.t_goal <= opt.goal_time_limit && std::isfinite(r.final_error);
  return s;
}

nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

}  // namespace

double lower_median(std::vector<double> v) {
  if (v.empty()) return kInf;
  std::sort(v.begin(), v.end());
  return v[(v.size() - 1) / 2];
}

std::vector<DelayThreshold> delay_thresholds(const std::vector<DelaySweepRow>& rows) {
  std::vector<DelayThreshold> out;
  for (const DelaySweepRow& row : rows) {
    auto it = std::find_if(out.begin(), out.end(), [&](const DelayThreshold& t) {
      return t.task == row.task && t.controller == row.controller;
    });
    if (it == out.end()) {
      DelayThreshold t;
      t.task = row.task;
      t.controller = row.controller;
      t.thesis_fails_from = thesis_fails_from(row.controller);
      out.push_back(t);
      it = out.end() - 1;
    }
    it->last_delay = std::max(it->last_delay, row.delay_steps);
    if (it->first_below_half < 0 && 2 * row.passed < row.seeds) {
      it->first_below_half = row.delay_steps;
    }
    if (it->first_none < 0 && row.passed == 0) it->first_none = row.delay_steps;
  }
  return out;
}

DelaySweepResult run_delay_sweep(const DelaySweepOptions& opt, const SweepProgress& progress) {
  if (opt.seeds < 1) throw std::invalid_argument("delay sweep: seeds must be >= 1");
  if (opt.delays.empty()) throw std::invalid_argument("delay sweep: no delays given");
  for (int k : opt.delays) {
    if (k < 0 || k > plant::kMaxDelaySteps) {
      throw std::invalid_argument("delay sweep: delay " + std::to_string(k) + " T_s outside [0, " +
                                  std::to_string(plant::kMaxDelaySteps) + "]");
    }
  }
  const bool rl = std::any_of(opt.controllers.begin(), opt.controllers.end(),
                              [](auto c) { return c == TrackingController::kRl || c == TrackingController::kRlNav; });
  if (rl && opt.rl.weights.empty()) {
    throw std::invalid_argument(
        "delay sweep: Rl-default needs a controller (DelaySweepOptions::rl; e.g. marc train "
        "--seed 3)");
  }
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  DelaySweepResult res;
  for (int k : opt.delays) {
    for (SweepTask task : opt.tasks) {
      for (TrackingController c : opt.controllers) {
        if (!applies(task, c)) continue;
        const auto r0 = Clock::now();
        DelaySweepRow row;
        row.task = task;
        row.controller = c;
        row.delay_steps = k;
        row.seeds = opt.seeds;
        std::vector<double> max_err, final_err;
        for (int i = 0; i < opt.seeds; ++i) {
          const std::uint64_t seed = opt.first_seed + static_cast<std::uint64_t>(i);
          const SeedOutcome s = run_one(opt, task, c, k, seed);
          row.seed_list.push_back(seed);
          row.metric.push_back(s.metric);
          row.pass.push_back(s.pass);
          row.passed += s.pass ? 1 : 0;
          max_err.push_back(s.max_error);
          final_err.push_back(s.final_error);
          ++res.runs;
        }
        row.pass_fraction = static_cast<double>(row.passed) / row.seeds;
        row.median = lower_median(row.metric);
        row.median_max_error = lower_median(max_err);
        row.median_final_error = lower_median(final_err);
        row.wall_s = std::chrono::duration<double>(Clock::now() - r0).count();
        res.rows.push_back(std::move(row));
        if (progress) progress(res.rows.back());
      }
    }
    if (opt.stop_when_all_failed) {
      const std::vector<DelayThreshold> th = delay_thresholds(res.rows);
      if (!th.empty() && std::all_of(th.begin(), th.end(), [](const DelayThreshold& t) { return t.first_none >= 0; })) {
        break;
      }
    }
  }
  res.thresholds = delay_thresholds(res.rows);
  res.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

std::string to_json(const DelaySweepResult& r, const DelaySweepOptions& opt) {
  using nlohmann::json;
  json j;
  const TrackingCriterion& c = opt.tracking.criterion;
  j["criterion"] = {{"tracking",
                     {{"metric", "RMS of the COM error to the COM reference for t >= settle_time [m]"},
                      {"settle_time_s", c.settle_time},
                      {"fail_if_rms_above_m", c.max_rms},
                      {"fail_if_any_error_after_settling_above_m", c.max_error},
                      {"fail_if_state_not_finite", true}}},
                    {"goal",
                     {{"metric", "time of the navigator's goal flag [s]"},
                      {"fail_if_no_goal_flag_by_s", opt.goal_time_limit},
                      {"fail_if_state_not_finite", true}}}};
  const plant::TrajectoryConfig& tc = opt.tracking.trajectory;
  j["options"] = {{"first_seed", opt.first_seed},
                  {"seeds", opt.seeds},
                  {"delay_start_step", opt.delay_start_step},
                  {"delays", opt.delays},
                  {"fault", "actuator_delay on all_motors (thesis case 4)"},
                  {"tracking",
                   {{"trajectory", tc.shape == plant::TrajectoryShape::kCircle ? "circle" : "figure_eight"},
                    {"size_m", tc.size},
                    {"period_s", tc.period},
                    {"steps", opt.tracking.steps},
                    {"action_filter", opt.tracking.action_filter},
                    {"kp_epsilon1", opt.tracking.kp.epsilon1}}},
                  {"goal",
                   {{"goal_x_m", opt.goal.sim.goal_x},
                    {"goal_y_m", opt.goal.sim.goal_y},
                    {"steps", opt.goal.steps},
                    {"action_filter", opt.goal.action_filter}}},
                  {"rl_controller_id", opt.rl.id},
                  {"rl_controller_seed", opt.rl.provenance.seed}};
  json rows = json::array();
  for (const DelaySweepRow& row : r.rows) {
    json m = json::array();
    for (double x : row.metric) m.push_back(num(x));
    rows.push_back({{"task", std::string(to_string(row.task))},
                    {"controller", std::string(to_string(row.controller))},
                    {"delay_steps", row.delay_steps},
                    {"seeds", row.seeds},
                    {"passed", row.passed},
                    {"pass_fraction", row.pass_fraction},
                    {"median", num(row.median)},
                    {"median_max_error_m", num(row.median_max_error)},
                    {"median_final_error_m", num(row.median_final_error)},
                    {"seed_list", row.seed_list},
                    {"metric", m},
                    {"pass", row.pass},
                    {"wall_s", row.wall_s},
                    {"wall_per_seed_s", row.seeds > 0 ? row.wall_s / row.seeds : 0.0}});
  }
  j["rows"] = rows;
  json th = json::array();
  for (const DelayThreshold& t : r.thresholds) {
    auto opt_int = [](int v) { return v >= 0 ? json(v) : json(); };
    th.push_back({{"task", std::string(to_string(t.task))},
                  {"controller", std::string(to_string(t.controller))},
                  {"first_delay_below_half", opt_int(t.first_below_half)},
                  {"first_delay_none_pass", opt_int(t.first_none)},
                  {"last_delay_swept", t.last_delay},
                  {"thesis_fails_from", t.thesis_fails_from}});
  }
  j["thresholds"] = th;
  j["wall_s"] = r.wall_s;
  j["runs"] = r.runs;
  j["wall_per_run_s"] = r.wall_per_run_s();
  return j.dump(2);
}

void write_json(const DelaySweepResult& r, const DelaySweepOptions& opt, const std::filesystem::path& file) {
  write_text(file.string(), to_json(r, opt), "delay sweep");
}

std::vector<int> parse_delay_list(const std::string& s) {
  std::vector<int> out;
  std::smatch m;
  const auto bad = [&s]() {
    return std::invalid_argument("delays '" + s + "': use A..B or A,B,C with delays in 0.." +
                                 std::to_string(plant::kMaxDelaySteps) + " periods");
  };
  if (std::regex_match(s, m, std::regex(R"((\d{1,3})\.\.(\d{1,3}))"))) {
    const int a = std::stoi(m[1].str());
    const int b = std::stoi(m[2].str());
    for (int k = a; k <= b; ++k) out.push_back(k);
  } else {
    std::stringstream in(s);
    for (std::string t; std::getline(in, t, ',');) {
      if (!std::regex_match(t, std::regex(R"(\d{1,3})"))) throw bad();
      out.push_back(std::stoi(t));
    }
  }
  if (out.empty() || std::any_of(out.begin(), out.end(), [](int k) { return k < 0 || k > plant::kMaxDelaySteps; })) {
    throw bad();
  }
  return out;
}

}  // namespace marc::train
