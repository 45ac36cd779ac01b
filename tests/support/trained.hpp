// The controller of `marc train --seed 3` (in-process, ~10 s) that the system-level tests and
// benchmarks give their planners (the first controller, SPEC §6.4).
#pragma once

#include <filesystem>
#include <stdexcept>
#include <string>

#include <stdlib.h>

#include "marc/train/train.hpp"

namespace marc::test {

inline std::filesystem::path train_controller(const std::filesystem::path& dir) {
  marc::train::TrainOptions t;
  t.seed = 3;
  t.out_dir = dir / "train";
  t.evaluate_case1 = false;
  t.write_png = false;
  const auto r = marc::train::train(t);
  if (!r.converged) throw std::runtime_error("marc train --seed 3 did not converge (" + dir.string() + ")");
  return r.controller_file;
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
