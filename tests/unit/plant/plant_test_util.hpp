#pragma once
// Shared helpers for the plant tests: closed-loop runs with the Fbl baseline.
#include <cstdint>

#include "marc/plant/simulation.hpp"

namespace marc::plant::test {

inline SimulationConfig case1_config(std::uint64_t seed) {
  SimulationConfig c;
  c.seed = seed;
  c.goal_x = 35.0;
  c.goal_y = 35.0;
  return c;
}

/// Runs `steps` closed-loop Fbl steps, calling per_step(sim, out) after each.
template <class F>
void run_fbl(Simulation& sim, int steps, F&& per_step) {
  for (int i = 0; i < steps; ++i) {
    const StepOutput& out = sim.step(sim.fbl_action());
    per_step(sim, out);
  }
}

}  // namespace marc::plant::test
