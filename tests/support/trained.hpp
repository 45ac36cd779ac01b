// The controller of `marc train --seed 3` (in-process, ~10 s) that the system-level tests and
// benchmarks give their planners (the first controller, SPEC §6.4).
#pragma once

#include <filesystem>
#include <stdexcept>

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

}  // namespace marc::test
