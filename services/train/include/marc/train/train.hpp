// `marc train`: learn the first controller in-process and in lockstep (no DDS): the real plant
// (PlantEnvironment: rover, sensors, EKF, action filter) and the 4 control agents
// (brains::AgentTeam) driven by brains::Trainer (§6.4.1). Deterministic: the same options (seed)
// give a bit-identical controller and learning curve.
//
// Files written into out_dir (when set):
//   controller.json      brains::Controller JSON (provenance: seed, notes with episodes, test
//                        MSEs, wall time and the parameters; metrics: episodes, MSEs, converged)
//   learning_curve.csv   episode,test,steps,mse_v,mse_omega,v_ref,omega_ref — one row per
//                        learning episode and one per controller test (mean of its test
//                        episodes; v_ref, omega_ref empty: the kinematic loop makes them)
//   learning_curve.png   MSE of v and omega per episode (thesis figs 6.7 / 6.8), drawn by
//                        running gnuplot (Debian package gnuplot-nox) on learning_curve.gp
// A missing gnuplot fails only the PNG (TrainReport::png_error names the package).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "marc/base/status.hpp"
#include "marc/brains/controller.hpp"
#include "marc/brains/trainer.hpp"
#include "marc/train/goal_task.hpp"
#include "marc/train/plant_environment.hpp"

namespace marc::train {

/// The defaults `marc train` uses on the plant (chosen and measured in docs/brains.md,
/// "marc train").
[[nodiscard]] brains::TrainerParams default_trainer_params();
[[nodiscard]] brains::LearnerParams default_learner_params();

struct TrainOptions {
  std::uint64_t seed = 1;
  int max_episodes = 0;           ///< learning episodes before giving up (0: trainer default)
  double xi_v = 0.0;              ///< test MSE(v) threshold [(m/s)^2] (0: trainer default)
  double xi_omega = 0.0;          ///< test MSE(omega) threshold [(rad/s)^2] (0: trainer default)
  std::filesystem::path out_dir;  ///< empty: write no files
  std::string controller_file = "controller.json";
  std::string curve_csv = "learning_curve.csv";
  std::string curve_png = "learning_curve.png";
  bool write_png = true;
  std::string gnuplot = "gnuplot";  ///< program name (searched on PATH) or path
  /// After training, run case 1 (goal 35 m, 35 m, seed = `seed`, 60 s) with the learned
  /// controller (running on after the goal, and stopping at the goal flag) and with Fbl.
  bool evaluate_case1 = true;
  brains::TrainerParams trainer = default_trainer_params();  ///< seed/xi/max set from above
  brains::LearnerParams learner = default_learner_params();
  PlantEnvironmentConfig env{};
  /// Faults present while learning (e.g. actuator gain loss for relearning).
  std::vector<plant::FaultSpec> faults;
  /// Learn on from these weights instead of the learner's random ones (relearning from the
  /// controller that runs; the fault sweep's --relearn-from-default).
  std::optional<brains::Controller> initial;
};

struct TrainProgress {
  const brains::EpisodeRecord& record;  ///< the episode just finished (learning or test mean)
  int learning_episodes = 0;            ///< learning episodes run so far
  int max_episodes = 0;
  double elapsed_s = 0.0;  ///< wall time since training started
};
using ProgressCallback = std::function<void(const TrainProgress&)>;

struct TrainReport {
  bool converged = false;
  int learning_episodes = 0;
  int tests = 0;                ///< controller tests run
  double test_mse_v = 0.0;      ///< last test [(m/s)^2]
  double test_mse_omega = 0.0;  ///< [(rad/s)^2]
  double xi_v = 0.0, xi_omega = 0.0;
  double wall_s = 0.0;  ///< training only (no files, no evaluation)
  brains::Controller controller;
  std::vector<brains::EpisodeRecord> curve;
  std::filesystem::path controller_file, curve_csv, curve_png;  ///< empty: not written
  std::string png_error;                                        ///< why curve_png is empty although requested
  std::optional<GoalTaskResult> case1;                          ///< learned controller on case 1, 60 s
  std::optional<GoalTaskResult> case1_stop;                     ///< same, the agents stop at the goal flag
  std::optional<GoalTaskResult> case1_fbl;                      ///< Fbl on the same run, 60 s
};

/// Runs the training. Throws std::invalid_argument for bad options and std::runtime_error when a
/// file cannot be written (message names the file).
TrainReport train(const TrainOptions& options, const ProgressCallback& progress = {});

/// The CSV of the learning curve (header + one row per record).
void write_curve_csv(std::span<const brains::EpisodeRecord> curve, const std::filesystem::path& file);

using PlotStatus = marc::Status;  // marc/base/status.hpp
/// Writes `png` from `csv` by running gnuplot on a script written beside the PNG (.gp); the
/// thresholds are drawn as dashed lines when > 0.
PlotStatus plot_curve(const std::filesystem::path& csv, const std::filesystem::path& png,
                      const std::string& gnuplot = "gnuplot", double xi_v = 0.0, double xi_omega = 0.0);

/// Program found on PATH (or the path itself if it contains '/' and is executable); empty if
/// not found.
[[nodiscard]] std::filesystem::path find_program(const std::string& name);
// Runs `exe script` (gnuplot), output to `log`; ok when it exits 0.
PlotStatus run_gnuplot(const std::filesystem::path& exe, const std::filesystem::path& script,
                       const std::filesystem::path& log);

}  // namespace marc::train
