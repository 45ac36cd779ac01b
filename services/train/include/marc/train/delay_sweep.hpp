// Delay sweeps to failure over seeds, in-process (issue 18 item 3, thesis §6.4.3, case 4): all
// four motors delayed by k T_s from step `delay_start_step` (500, as `marc scenario
// compare-delay`: plant::thesis_case_faults(kCase4, k, 500)), for each k of `delays` and each
// seed of [first_seed, first_seed + seeds) (the seed drives the sensor noise), on
//   the tracking task (tracking_task.hpp): Fbl-KP, Fbl-simple, Rl-default (and the "/nav"
//     variants: the navigator's law as the kinematic level); pass = its TrackingCriterion;
//     metric = RMS COM error after settling [m];
//   the goal task (goal_task.hpp, case 1's goal 35 m, 35 m, 60 s): Fbl-simple (the navigator's
//     law + FblController, run_goal_task_fbl) and Rl-default (run_goal_task); pass = the
//     navigator's goal flag by goal_time_limit (40 s = twice the reference's nominal arrival of
//     NavigatorConfig::increments = 2000 steps = 20 s) with a finite final state; metric = the
//     time of the goal flag [s]. (Fbl-KP is a tracking controller: the goal task has no
//     time-parameterised reference for it.)
// Per (task, controller, delay): the fraction of seeds that pass and the median metric over all
// seeds (the lower median, element (n-1)/2 of the sorted values; a seed without a value — state
// not finite, goal flag never raised — counts as +inf, so a goal median is inf when fewer than
// half reach the goal at all; a tracking seed that fails the bounds keeps its finite RMS). Per
// (task, controller): the first delay at which fewer than half the seeds pass and the first at
// which none pass, beside the thesis's (Fbl fails from 4 T_s, Rl holds to 9 T_s, fails at 10).
// Deterministic: the same options give the same numbers (wall times aside).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "marc/brains/controller.hpp"
#include "marc/train/goal_task.hpp"
#include "marc/train/tracking_task.hpp"

namespace marc::train {

enum class SweepTask : std::uint8_t { kTracking, kGoal };
/// "tracking", "goal".
[[nodiscard]] std::string_view to_string(SweepTask t);

struct DelaySweepOptions {
  std::vector<int> delays;  ///< k in T_d = k T_s, each in [0, plant::kMaxDelaySteps]
  std::uint64_t first_seed = 500;
  int seeds = 20;
  std::int64_t delay_start_step = 500;  ///< as compare-delay
  std::vector<SweepTask> tasks{SweepTask::kTracking, SweepTask::kGoal};
  /// Controllers per task (the goal task runs kFblSimple and kRl only).
  std::vector<TrackingController> controllers{TrackingController::kFblKp, TrackingController::kFblSimple,
                                              TrackingController::kRl, TrackingController::kFblSimpleNav,
                                              TrackingController::kRlNav};
  brains::Controller rl;           ///< the learned controller (required when kRl is swept)
  TrackingTaskOptions tracking{};  ///< faults and sim.seed are set per run
  GoalTaskOptions goal{};          ///< faults and sim.seed are set per run
  double goal_time_limit = 40.0;   ///< [s] 2 x the nominal 20 s
  /// Stop after the first delay at which every (task, controller) has already had a delay with
  /// no seed passing (delays are swept in the given order).
  bool stop_when_all_failed = false;
};

struct DelaySweepRow {
  SweepTask task = SweepTask::kTracking;
  TrackingController controller = TrackingController::kFblKp;
  int delay_steps = 0;
  int seeds = 0;
  int passed = 0;
  double pass_fraction = 0.0;
  /// Lower median over all seeds: RMS COM error after settling [m] (tracking; inf: not finite)
  /// or time of the goal flag [s] (goal; inf: never raised in the run).
  double median = 0.0;
  double median_max_error = 0.0;    ///< tracking: median of the max error after settling [m]
  double median_final_error = 0.0;  ///< median final error [m] (goal: to the goal)
  std::vector<std::uint64_t> seed_list;
  std::vector<double> metric;  ///< per seed (inf: never / not finite)
  std::vector<bool> pass;      ///< per seed
  double wall_s = 0.0;         ///< wall time of this row's runs
};

struct DelayThreshold {
  SweepTask task = SweepTask::kTracking;
  TrackingController controller = TrackingController::kFblKp;
  int first_below_half = -1;  ///< first delay with passed < seeds / 2 (-1: none swept)
  int first_none = -1;        ///< first delay with passed == 0 (-1: none swept)
  int last_delay = -1;        ///< largest delay swept
  int thesis_fails_from = 0;  ///< thesis §6.4.3: 4 (Fbl), 10 (Rl)
};

struct DelaySweepResult {
  std::vector<DelaySweepRow> rows;  ///< delay-major, then task, then controller
  std::vector<DelayThreshold> thresholds;
  double wall_s = 0.0;
  int runs = 0;  ///< single task runs (one seed, one controller, one delay)
  [[nodiscard]] double wall_per_run_s() const { return runs > 0 ? wall_s / runs : 0.0; }
};

/// Called after each row.
using SweepProgress = std::function<void(const DelaySweepRow&)>;

/// Throws std::invalid_argument for a delay outside [0, kMaxDelaySteps], seeds < 1, or a
/// controller without weights when kRl is swept.
DelaySweepResult run_delay_sweep(const DelaySweepOptions& opt, const SweepProgress& progress = {});

/// The thresholds of `rows` (used by run_delay_sweep; rows of one task/controller in delay order).
[[nodiscard]] std::vector<DelayThreshold> delay_thresholds(const std::vector<DelaySweepRow>& rows);

/// JSON: {"criterion": {...}, "options": {...}, "rows": [...], "thresholds": [...],
/// "wall_s", "runs", "wall_per_run_s"}; inf / NaN are written as null.
[[nodiscard]] std::string to_json(const DelaySweepResult& r, const DelaySweepOptions& opt);
/// Writes to_json(); throws std::runtime_error naming the file when it cannot be written.
void write_json(const DelaySweepResult& r, const DelaySweepOptions& opt, const std::filesystem::path& file);

/// Element (n-1)/2 of the sorted values (the lower median); +inf for none.
[[nodiscard]] double lower_median(std::vector<double> v);

/// "A..B" or "A,B,C" -> delays; throws std::invalid_argument naming the accepted forms.
[[nodiscard]] std::vector<int> parse_delay_list(const std::string& s);

}  // namespace marc::train
