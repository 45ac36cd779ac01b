// marc::apps::Fbl — the model-based baseline controller as a service.
// The process (services/apps/fbl/fbl_main.cpp) is options -> Fbl -> run(); a test runs
// one in-process on any bus (the memory backend too) and calls pass() itself.
#pragma once

#include <memory>
#include <optional>

#include "marc/plant/tracking.hpp"

#include "marc/service/runtime.hpp"

namespace marc::apps {

class Fbl {
 public:
  // `kp_track`: Kozlowski & Pazderski's cascade (plant::KpTrackingController on the estimate,
  // plant::kp_config_on_estimate) fed this trajectory itself — "Fbl-KP" of the tracking task
  // (docs/thesis-results.md) — instead of feedback linearisation of the navigator's (v_ref,
  // omega_ref). The step's reference still paces it (ControllerInputs), and at the track's
  // duration it commands 0, as the navigator ends the task.
  explicit Fbl(service::Context& ctx, std::optional<plant::TrackTask> kp_track = std::nullopt);
  ~Fbl();
  Fbl(const Fbl&) = delete;
  Fbl& operator=(const Fbl&) = delete;
  // Until ctx.stopping(); 0 on a normal stop.
  int run();
  // One pass: what came on every reader, then the step due. The caller holds a
  // service::Drive::Pass of ctx.drive (run() does).
  void pass();

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::apps
