#include "marc/train/fault_sweep.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <span>
#include <stdexcept>
#include <utility>

#include "marc/base/text_file.hpp"
#include "marc/brains/episodic_search.hpp"
#include "marc/train/delay_sweep.hpp"
#include "marc/train/train.hpp"

namespace marc::train {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

nlohmann::json num(double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); }

struct Outcome {
  bool reached = false;
  double t_goal = kInf;
  double final_error = kInf;
  double mse_v = kInf;
  double mse_omega = kInf;
};

Outcome outcome(const GoalTaskResult& r, double limit) {
  Outcome o;
  o.reached = r.goal_reached && r.t_goal <= limit && std::isfinite(r.final_error);
  if (r.goal_reached) o.t_goal = r.t_goal;
  if (std::isfinite(r.final_error)) o.final_error = r.final_error;
  if (std::isfinite(r.mse_v)) o.mse_v = r.mse_v;
  if (std::isfinite(r.mse_omega)) o.mse_omega = r.mse_omega;
  return o;
}

nlohmann::json per_seed(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(num(x));
  return a;
}

double ratio(double x, double reference) { return reference > 0.0 ? x / reference : kInf; }

}  // namespace

EpisodicRelearn relearn_episodic(const brains::Controller& start, const EpisodicRelearnOptions& o) {
  if (o.candidates < 0 || o.batch < 1)
    throw std::invalid_argument("episodic relearning: need candidates >= 0 and batch >= 1");
  constexpr std::size_t kBlock = 25;
  if (start.weights.size() != kBlock * brains::kNumControlAgents) {
    throw std::invalid_argument("episodic relearning: the controller does not have 4 x 25 weights");
  }
  EpisodicRelearn r;
  // The score: the mean over `batch` controller tests (their own seeds, apart from the sweep's)
  // of MSE v + MSE omega on the faulted rover.
  const auto score = [&](const brains::Controller& c) {
    double s = 0.0;
    for (int b = 0; b < o.batch; ++b) {
      ControllerCheckOptions k = o.check;
      k.faults = o.faults;
      k.seed = 1000003ULL * (o.search.seed + 1) + static_cast<std::uint64_t>(b);
      const ControllerCheck chk = check_controller(c, k);
      if (chk.steps == 0) throw std::invalid_argument("episodic relearning: " + chk.message);
      r.episodes += k.episodes;
      s += chk.mse_v + chk.mse_omega;
    }
    return std::isfinite(s) ? s / o.batch : kInf;
  };
  r.controller = start;
  r.controller.provenance.parent_id = start.id;
  r.start_score = score(start);
  if (!std::isfinite(r.start_score))
    throw std::invalid_argument("episodic relearning: the start controller's score is not finite");
  // One search per agent over its own block (kBlock), all told the same score (episodic_search.hpp).
  std::vector<brains::EpisodicSearch> agents;
  for (std::size_t k = 0; k < brains::kNumControlAgents; ++k) {
    brains::EpisodicSearchParams p = o.search;
    p.seed = o.search.seed * 4 + k + 1;
    agents.emplace_back(std::span<const double>(start.weights).subspan(k * kBlock, kBlock), r.start_score, p);
  }
  brains::Controller candidate = start;
  for (int i = 0; i < o.candidates; ++i) {
    for (std::size_t k = 0; k < agents.size(); ++k) {
      const auto w = agents[k].propose();
      std::copy(w.begin(), w.end(), candidate.weights.begin() + static_cast<std::ptrdiff_t>(k * kBlock));
    }
    const double s = score(candidate);
    bool kept = false;
    for (auto& a : agents) kept = a.report(s);
    if (kept) {
      r.controller.weights = candidate.weights;
      ++r.kept;
    }
  }
  r.best_score = agents.front().best_score();
  r.sigma = agents.front().sigma();
  r.candidates = o.candidates;
  return r;
}

FaultSweepResult run_fault_sweep(const FaultSweepOptions& opt, const FaultSweepProgress& progress) {
  if (opt.seeds < 1) throw std::invalid_argument("fault sweep: seeds must be >= 1");
  if (opt.rl.weights.empty()) {
    throw std::invalid_argument(
        "fault sweep: needs the learned controller (FaultSweepOptions::rl; marc train --seed 3)");
  }
  const std::vector<NamedFault> faults = opt.faults.empty() ? plant::named_faults() : opt.faults;
  for (const NamedFault& nf : faults) {
    for (const plant::FaultSpec& f : nf.faults) {
      if (const plant::FaultStatus st = plant::validate(f); !st) {
        throw std::invalid_argument("fault sweep: fault '" + nf.name + "': " + st.message);
      }
    }
  }
  using Clock = std::chrono::steady_clock;
  const auto t0 = Clock::now();
  FaultSweepResult res;
  for (const NamedFault& nf : faults) {
    const auto r0 = Clock::now();
    FaultSweepRow row;
    row.fault = nf.name;
    row.what = nf.what;
    row.seeds = opt.seeds;
    std::vector<double> rl_t, fbl_t, rl_e, fbl_e, rl_v, rl_w, fbl_v, fbl_w, re_t;
    double test_v = 0.0;
    double test_w = 0.0;
    double re_v = 0.0;
    double re_w = 0.0;
    // The fault from each episode's first step (the controller test's and the training's).
    std::vector<plant::FaultSpec> from_start = nf.faults;
    for (plant::FaultSpec& f : from_start) f.start_step = 0;
    const auto test = [&](const brains::Controller& c, std::uint64_t seed) {
      ControllerCheckOptions o = opt.check;
      o.seed = seed;
      o.faults = from_start;
      const ControllerCheck chk = check_controller(c, o);
      if (chk.steps == 0) throw std::invalid_argument("fault sweep: fault '" + nf.name + "': " + chk.message);
      ++res.runs;
      return std::pair{std::isfinite(chk.mse_v) ? chk.mse_v : kInf,
                       std::isfinite(chk.mse_omega) ? chk.mse_omega : kInf};
    };
    // A controller learned on this faulted rover (`seed`: the learning's own).
    const auto relearn = [&](std::uint64_t seed) {
      const auto since = Clock::now();
      brains::Controller c;
      if (opt.relearn_method == RelearnMethod::kEpisodic) {
        EpisodicRelearnOptions e = opt.episodic;
        e.search.seed = seed;
        e.faults = from_start;
        const EpisodicRelearn er = relearn_episodic(opt.rl, e);
        c = er.controller;
        row.relearn_episodes += er.episodes;
        row.relearn_converged = row.relearn_converged || er.kept > 0;
      } else {
        TrainOptions t;
        t.seed = seed;
        t.max_episodes = opt.relearn_max_episodes;
        t.evaluate_case1 = false;
        t.write_png = false;
        t.faults = from_start;
        if (opt.relearn_from_default) t.initial = opt.rl;
        const TrainReport tr = train(t);
        row.relearn_converged = row.relearn_converged || tr.converged;
        row.relearn_episodes += tr.learning_episodes;
        c = tr.controller;
      }
      c.id = "relearned-" + nf.name + "-" + std::to_string(seed);
      row.relearn_s += std::chrono::duration<double>(Clock::now() - since).count();
      return c;
    };
    const bool relearning = opt.relearn && !res.rows.empty();
    std::optional<brains::Controller> relearned;
    if (relearning && !opt.relearn_each_seed) relearned = relearn(opt.relearn_seed);
    for (int i = 0; i < opt.seeds; ++i) {
      const std::uint64_t seed = opt.first_seed + static_cast<std::uint64_t>(i);
      GoalTaskOptions g = opt.goal;
      g.sim.seed = seed;
      g.faults.insert(g.faults.end(), nf.faults.begin(), nf.faults.end());
      const Outcome rl = outcome(run_goal_task(opt.rl, g), opt.goal_time_limit);
      const Outcome fbl = outcome(run_goal_task_fbl(g), opt.goal_time_limit);
      row.rl_reached += rl.reached ? 1 : 0;
      row.fbl_reached += fbl.reached ? 1 : 0;
      rl_t.push_back(rl.t_goal);
      fbl_t.push_back(fbl.t_goal);
      rl_e.push_back(rl.final_error);
      fbl_e.push_back(fbl.final_error);
      rl_v.push_back(rl.mse_v);
      rl_w.push_back(rl.mse_omega);
      fbl_v.push_back(fbl.mse_v);
      fbl_w.push_back(fbl.mse_omega);
      res.runs += 2;
      const auto [dv, dw] = test(opt.rl, seed);
      test_v += dv;
      test_w += dw;
      if (relearning) {
        if (opt.relearn_each_seed) relearned = relearn(seed);
        const Outcome re = outcome(run_goal_task(*relearned, g), opt.goal_time_limit);
        row.relearned_reached += re.reached ? 1 : 0;
        re_t.push_back(re.t_goal);
        ++res.runs;
        const auto [rv, rw] = test(*relearned, seed);
        re_v += rv;
        re_w += rw;
        // Issue 19's bar on this seed's test episodes: the shared reward's MSE (v + omega) halved.
        if (rv + rw <= 0.5 * (dv + dw)) ++row.relearned_halved;
        row.default_test_per_seed.push_back(dv + dw);
        row.relearned_test_per_seed.push_back(rv + rw);
      }
    }
    row.rl_t_goal = lower_median(rl_t);
    row.fbl_t_goal = lower_median(fbl_t);
    row.rl_final_error = lower_median(rl_e);
    row.fbl_final_error = lower_median(fbl_e);
    row.rl_mse_v = lower_median(rl_v);
    row.rl_mse_omega = lower_median(rl_w);
    row.fbl_mse_v = lower_median(fbl_v);
    row.fbl_mse_omega = lower_median(fbl_w);
    row.test_mse_v = test_v / opt.seeds;
    row.test_mse_omega = test_w / opt.seeds;
    if (relearning) {
      row.relearned_t_goal = lower_median(re_t);
      row.relearned_test_mse_v = re_v / opt.seeds;
      row.relearned_test_mse_omega = re_w / opt.seeds;
      row.relearned_ratio_v = ratio(row.relearned_test_mse_v, row.test_mse_v);
      row.relearned_ratio_omega = ratio(row.relearned_test_mse_omega, row.test_mse_omega);
    }
    const FaultSweepRow& ref = res.rows.empty() ? row : res.rows.front();
    row.test_ratio_v = ratio(row.test_mse_v, ref.test_mse_v);
    row.test_ratio_omega = ratio(row.test_mse_omega, ref.test_mse_omega);
    const bool degraded = row.test_ratio_v >= opt.degraded_ratio || row.test_ratio_omega >= opt.degraded_ratio;
    row.needs_new_controller =
        !res.rows.empty() && degraded && row.rl_reached >= opt.controllable * static_cast<double>(opt.seeds);
    row.wall_s = std::chrono::duration<double>(Clock::now() - r0).count();
    res.rows.push_back(std::move(row));
    if (progress) progress(res.rows.back());
  }
  res.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return res;
}

std::string to_json(const FaultSweepResult& r, const FaultSweepOptions& opt) {
  using nlohmann::json;
  json j;
  j["options"] = {
      {"first_seed", opt.first_seed},
      {"seeds", opt.seeds},
      {"goal", {{"goal_x_m", opt.goal.sim.goal_x}, {"goal_y_m", opt.goal.sim.goal_y}, {"steps", opt.goal.steps}}},
      {"goal_time_limit_s", opt.goal_time_limit},
      {"test", {{"episodes", opt.check.episodes}, {"horizon", opt.check.horizon}}},
      {"degraded_ratio", opt.degraded_ratio},
      {"controllable_fraction", opt.controllable},
      {"relearn", opt.relearn},
      {"relearn_seed", opt.relearn_seed},
      {"relearn_from_default", opt.relearn_from_default},
      {"relearn_max_episodes", opt.relearn_max_episodes},
      {"rl_controller_id", opt.rl.id},
      {"rl_controller_seed", opt.rl.provenance.seed}};
  json rows = json::array();
  for (const FaultSweepRow& w : r.rows) {
    rows.push_back({{"fault", w.fault},
                    {"what", w.what},
                    {"seeds", w.seeds},
                    {"rl_reached", w.rl_reached},
                    {"fbl_reached", w.fbl_reached},
                    {"rl_t_goal_s", num(w.rl_t_goal)},
                    {"fbl_t_goal_s", num(w.fbl_t_goal)},
                    {"rl_final_error_m", num(w.rl_final_error)},
                    {"fbl_final_error_m", num(w.fbl_final_error)},
                    {"rl_mse_v", num(w.rl_mse_v)},
                    {"rl_mse_omega", num(w.rl_mse_omega)},
                    {"fbl_mse_v", num(w.fbl_mse_v)},
                    {"fbl_mse_omega", num(w.fbl_mse_omega)},
                    {"test_mse_v", num(w.test_mse_v)},
                    {"test_mse_omega", num(w.test_mse_omega)},
                    {"test_ratio_v", num(w.test_ratio_v)},
                    {"test_ratio_omega", num(w.test_ratio_omega)},
                    {"needs_new_controller", w.needs_new_controller},
                    {"relearn",
                     {{"episodes", w.relearn_episodes},
                      {"converged", w.relearn_converged},
                      {"wall_s", w.relearn_s},
                      {"reached", w.relearned_reached},
                      {"halved", w.relearned_halved},
                      {"default_test_mse_per_seed", per_seed(w.default_test_per_seed)},
                      {"relearned_test_mse_per_seed", per_seed(w.relearned_test_per_seed)},
                      {"t_goal_s", num(w.relearned_t_goal)},
                      {"test_mse_v", num(w.relearned_test_mse_v)},
                      {"test_mse_omega", num(w.relearned_test_mse_omega)},
                      {"ratio_v", num(w.relearned_ratio_v)},
                      {"ratio_omega", num(w.relearned_ratio_omega)}}},
                    {"wall_s", w.wall_s}});
  }
  j["rows"] = rows;
  j["wall_s"] = r.wall_s;
  j["runs"] = r.runs;
  return j.dump(2);
}

void write_json(const FaultSweepResult& r, const FaultSweepOptions& opt, const std::filesystem::path& file) {
  write_text(file.string(), to_json(r, opt), "fault sweep");
}

}  // namespace marc::train
