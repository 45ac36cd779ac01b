// The controller of `marc train --seed 3` (in-process, ~10 s) that the system-level tests and
// benchmarks give their planners (the first controller, SPEC §6.4).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

#include <stdlib.h>

#include "marc/train/train.hpp"

namespace marc::test {

inline marc::train::TrainReport train_seed3(const std::filesystem::path& out_dir = {}) {
  marc::train::TrainOptions t;
  t.seed = 3;
  t.out_dir = out_dir;
  t.evaluate_case1 = false;
  t.write_png = false;
  auto r = marc::train::train(t);
  if (!r.converged) throw std::runtime_error("marc train --seed 3 did not converge (" + out_dir.string() + ")");
  return r;
}

// Its file, in dir/train.
inline std::filesystem::path train_controller(const std::filesystem::path& dir) {
  return train_seed3(dir / "train").controller_file;
}

// The controller itself (unit tests: no file).
inline marc::brains::Controller trained_controller() { return train_seed3().controller; }

// Where any fixed weights do (a sweep's structure, determinism): a 10-episode training of the
// same seed (~0.1 s, deterministic), made once per process.
inline const marc::brains::Controller& quick_controller() {
  static const marc::brains::Controller c = [] {
    marc::train::TrainOptions t;
    t.seed = 3;
    t.max_episodes = 10;
    t.evaluate_case1 = false;
    t.write_png = false;
    return marc::train::train(t).controller;
  }();
  return c;
}

// The variables the shipped agents* systems expand (${MARC_CASE} ...): one thesis case run of
// `marc launch` / `marc chaos` in directory `run` with `controller`.
inline void set_scenario_env(const std::string& thesis_case, int seed, const std::filesystem::path& run,
                             const std::filesystem::path& controller, int delay = 3) {
  ::setenv("MARC_CASE", thesis_case.c_str(), 1);
  ::setenv("MARC_SEED", std::to_string(seed).c_str(), 1);
  ::setenv("MARC_DELAY", std::to_string(delay).c_str(), 1);
  ::setenv("MARC_RUN_DIR", run.c_str(), 1);
  ::setenv("MARC_CONTROLLER", controller.c_str(), 1);
}

}  // namespace marc::test
