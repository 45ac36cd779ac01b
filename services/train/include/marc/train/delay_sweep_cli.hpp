// The delay sweep's command line (in-process, no DDS): options, a table per row on stdout, the
// thresholds beside the thesis's, and the JSON rows (--json FILE). configure_delay_sweep() puts
// the options and the callback on `cmd` — the `marc_delay_sweep` executable's App, or a
// sub-command of `marc scenario` later:
//   marc_delay_sweep [--task tracking|goal|both] [--delays 0..63] [--seeds 20] [--first-seed 500]
//                    [--trajectory figure-eight|circle] [--controller FILE] [--until-all-fail]
//                    [--json FILE] [--save-controller FILE] [--quiet]
// Without --controller the learned controller is trained first, as `marc scenario` does
// (`marc train --seed 3`, in-process, ~10 s).
#pragma once

#include <CLI/CLI.hpp>
#include <string>

#include "marc/brains/controller.hpp"

namespace marc::train {

void configure_delay_sweep(CLI::App& cmd);
/// The fault sweep's command line (fault_sweep.hpp), the same way:
///   marc_fault_sweep [--faults NAME,...] [--seeds 20] [--first-seed 500] [--controller FILE]
///                    [--json FILE] [--list]
void configure_fault_sweep(CLI::App& cmd);

/// The controller of `file`, or (empty) the one `marc train --seed 3` learns in-process (~10 s,
/// said on stdout); throws std::runtime_error when that training does not converge.
[[nodiscard]] brains::Controller controller_or_trained(const std::string& file);

}  // namespace marc::train
