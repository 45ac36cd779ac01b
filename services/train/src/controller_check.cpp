#include "marc/train/controller_check.hpp"

#include <cmath>
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "marc/brains/trainer.hpp"
#include "marc/train/plant_environment.hpp"
#include "marc/train/train.hpp"

namespace marc::train {

namespace {
std::string fixed(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}
}  // namespace

ControllerCheck check_controller(const brains::Controller& c, const ControllerCheckOptions& o) {
  ControllerCheck r;
  try {
    brains::AgentTeam team(default_learner_params(), o.seed);
    brains::load_controller(c, team);
    PlantEnvironment env;
    for (const plant::FaultSpec& f : o.faults) {
      if (const plant::FaultStatus st = env.inject(f); !st) throw std::invalid_argument(st.message);
    }
    brains::TrainerParams tp = default_trainer_params();
    tp.test_episodes = o.episodes;
    tp.test_horizon = o.horizon;
    tp.seed = o.seed;
    brains::Trainer trainer(team, env, tp);
    const brains::EpisodeRecord rec = trainer.test();
    r.mse_v = rec.mse_v;
    r.mse_omega = rec.mse_omega;
    r.steps = rec.steps;
  } catch (const std::exception& e) {
    r.message = e.what();
    return r;
  }
  r.passed =
      std::isfinite(r.mse_v) && std::isfinite(r.mse_omega) && r.mse_v <= o.max_mse_v && r.mse_omega <= o.max_mse_omega;
  if (!r.passed) {
    r.message = "controller '" + c.id + "' failed its simulated test on the " +
                std::string(o.faults.empty() ? "nominal" : "faulted") + " rover: MSE v " + fixed(r.mse_v) +
                " (m/s)^2 (at most " + fixed(o.max_mse_v) + "), MSE omega " + fixed(r.mse_omega) +
                " (rad/s)^2 (at most " + fixed(o.max_mse_omega) + ") over " + std::to_string(r.steps) +
                " steps; it does not drive: learn it again or restore the file";
  }
  return r;
}

}  // namespace marc::train
