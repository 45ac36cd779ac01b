// `marc train [--seed N] [--out DIR] [--max-episodes N] [--xi-v X] [--xi-omega X] [--quiet]`
// Learns a controller on the plant (marc::train::train), shows a progress bar with ETA on stderr
// (only when stderr is a terminal; otherwise one line per controller test), prints a summary on
// stdout (episodes, test MSEs, case-1 run vs Fbl, wall time, files) and exits with status 1 when
// the thresholds were not met (CLI::RuntimeError(1), which CLI::App::exit turns into the status).
#pragma once

#include <CLI/CLI.hpp>

namespace marc::train {

void add_train_command(CLI::App& app);

}  // namespace marc::train
