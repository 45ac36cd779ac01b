// Faults that need a new controller (issue 19 item 1), in-process: for each candidate fault of
// the plant's actuator kinds (motor gain loss, motors off, a stuck motor, actuator delay) and each
// seed of [first_seed, first_seed + seeds), the default learned controller (Rl) and the Fbl
// baseline drive case 1's goal task (goal_task.hpp: 35 m, 35 m, 60 s, the fault from
// `start_step`), and Rl runs marc train's controller test (controller_check.hpp: 3 random goals
// of 10-50 m, no exploration) on the faulted rover, the fault active from each episode's first
// step. What a row says:
//   reached      the navigator's goal flag by goal_time_limit (40 s = 2 x nominal) with a finite
//                final state — the rover can still be controlled;
//   t_goal, final error, tracking MSE of v / omega up to the goal flag (medians over seeds);
//   test MSE v / omega on the faulted rover (Rl; mean over seeds): the figure issue 19's
//                acceptance compares a relearned controller against (<= 0.5 x this).
// With `relearn`, each fault's row also learns a controller offline on the faulted rover
// (marc train's schedule, from scratch or from the default's weights, the fault from each
// episode's first step) and runs the
// same test and goal task with it: whether the learning rule can find a controller at most
// 0.5 x the default's test MSE on that fault at all (issue 19 item 2's bar, offline).
// A fault "needs a new controller" when Rl still reaches (>= 80 % of seeds) but its test MSE of
// v or omega is at least `degraded_ratio` times the nominal row's: measurably degraded, still
// controllable. Deterministic: the same options give the same numbers (wall times aside).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "marc/brains/controller.hpp"
#include "marc/brains/episodic_search.hpp"
#include "marc/plant/faults.hpp"
#include "marc/train/controller_check.hpp"
#include "marc/train/goal_task.hpp"

namespace marc::train {

using plant::NamedFault;

// The candidates are plant::named_faults ("nominal" first).

// Relearning by episodic direct policy search (brains::EpisodicSearch, one per agent over its
// block, told the same score): from `start`, `candidates` candidates, each scored by the mean of
// `batch` controller tests on the faulted rover (MSE v + MSE omega; seeds of their own, apart from
// the sweep's held-out ones); the best is kept.
struct EpisodicRelearnOptions {
  int candidates = 300;
  int batch = 4;
  brains::EpisodicSearchParams search{};  ///< search.seed: the learning's seed
  ControllerCheckOptions check{};         ///< faults and seed are set here
  std::vector<plant::FaultSpec> faults;   ///< from each episode's first step
};
struct EpisodicRelearn {
  brains::Controller controller;  ///< the best found (start's id; provenance: parent = start)
  double start_score = 0.0;
  double best_score = 0.0;
  double sigma = 0.0;  ///< at the end
  int candidates = 0;
  int kept = 0;
  int episodes = 0;  ///< test episodes driven (start and candidates)
};
/// Throws std::invalid_argument on bad options or a controller that is not 4 x 25 weights.
[[nodiscard]] EpisodicRelearn relearn_episodic(const brains::Controller& start, const EpisodicRelearnOptions& o);

enum class RelearnMethod : std::uint8_t {
  kThesis,    ///< marc train's schedule and eq. 4.6's reward gate (TrainOptions)
  kEpisodic,  ///< relearn_episodic from the default
};

struct FaultSweepOptions {
  std::vector<NamedFault> faults;  ///< empty: plant::named_faults(); the first row is the reference
  std::uint64_t first_seed = 500;
  int seeds = 20;
  brains::Controller rl;              ///< the learned controller (required)
  GoalTaskOptions goal{};             ///< faults and sim.seed are set per run
  double goal_time_limit = 40.0;      ///< [s]
  ControllerCheckOptions check{};     ///< faults and seed are set per run
  double degraded_ratio = 2.0;        ///< test MSE (v or omega) against the reference row's
  double controllable = 0.8;          ///< fraction of seeds Rl must still reach the goal in
  bool relearn = false;               ///< learn a controller on each faulted rover (not the first row)
  std::uint64_t relearn_seed = 3;     ///< marc train's seed
  bool relearn_from_default = false;  ///< learn on from `rl`'s weights instead of random ones
  RelearnMethod relearn_method = RelearnMethod::kThesis;
  EpisodicRelearnOptions episodic{};  ///< for kEpisodic (check, faults and seed set per run)
  /// A relearning per seed (its learning seed = the sweep's seed), judged on that seed's test;
  /// else one per fault (relearn_seed), judged on every seed's.
  bool relearn_each_seed = false;
  int relearn_max_episodes = 4000;
};

struct FaultSweepRow {
  std::string fault;
  std::string what;
  int seeds = 0;
  int rl_reached = 0;
  int fbl_reached = 0;
  double rl_t_goal = 0.0;  ///< lower median [s] (inf: fewer than half reached)
  double fbl_t_goal = 0.0;
  double rl_final_error = 0.0;  ///< lower median [m]
  double fbl_final_error = 0.0;
  double rl_mse_v = 0.0;  ///< goal task, lower median, (m/s)^2
  double rl_mse_omega = 0.0;
  double fbl_mse_v = 0.0;
  double fbl_mse_omega = 0.0;
  double test_mse_v = 0.0;  ///< Rl's controller test on the faulted rover, mean over seeds
  double test_mse_omega = 0.0;
  double test_ratio_v = 0.0;  ///< against the reference row (the first)
  double test_ratio_omega = 0.0;
  bool needs_new_controller = false;  ///< degraded (ratio >= degraded_ratio) and still controllable
  // With FaultSweepOptions::relearn (else relearn_episodes 0):
  bool relearn_converged = false;  ///< thesis: marc train's thresholds met; episodic: a candidate kept
  int relearn_episodes = 0;        ///< learning (thesis) or test (episodic) episodes, all relearnings
  double relearn_s = 0.0;          ///< wall time of the relearnings
  int relearned_reached = 0;       ///< goal task with the relearned controller
  int relearned_halved = 0;        ///< seeds whose test MSE v + omega is <= 0.5 x the default's
  double relearned_t_goal = 0.0;   ///< lower median [s]
  double relearned_test_mse_v = 0.0;
  double relearned_test_mse_omega = 0.0;
  double relearned_ratio_v = 0.0;  ///< against this row's default test MSE (the 0.5 x bar)
  double relearned_ratio_omega = 0.0;
  /// Per seed (with relearn): the default's and the relearned controller's test MSE v + omega on
  /// that seed's test episodes.
  std::vector<double> default_test_per_seed;
  std::vector<double> relearned_test_per_seed;
  double wall_s = 0.0;
};

struct FaultSweepResult {
  std::vector<FaultSweepRow> rows;  ///< in the order of the options' faults
  double wall_s = 0.0;
  int runs = 0;  ///< goal-task runs and controller tests
};

using FaultSweepProgress = std::function<void(const FaultSweepRow&)>;

/// Throws std::invalid_argument for seeds < 1, a controller without weights, or a fault the
/// plant refuses (named).
FaultSweepResult run_fault_sweep(const FaultSweepOptions& opt, const FaultSweepProgress& progress = {});

/// JSON {"options": {...}, "rows": [...], "wall_s", "runs"}; inf / NaN as null.
[[nodiscard]] std::string to_json(const FaultSweepResult& r, const FaultSweepOptions& opt);
/// Writes to_json(); throws std::runtime_error naming the file when it cannot be written.
void write_json(const FaultSweepResult& r, const FaultSweepOptions& opt, const std::filesystem::path& file);

}  // namespace marc::train
