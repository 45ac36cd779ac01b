// What a controller process (marc-fbl, marc-control) acts on: the estimate and the reference of
// the same step n. The latest of each is kept; step n is due once both are there, and a re-sent
// reference of the step just done (the plant's lockstep recovery) asks for its commands again.
// Realtime: after this process did not run (a stall), the backlog's stale inputs are skipped.
#pragma once

#include <optional>

#include "marc/service/backlog_guard.hpp"
#include "marc/service/runtime.hpp"
#include "marc/service/step_guard.hpp"

namespace marc::service {

class ControllerInputs {
 public:
  // hooks: both readers drive the controller's pass (Drive::hooks()); idle: the longest the
  // controller waits between passes without a sample (serve()'s), what a stall exceeds.
  ControllerInputs(bus::Participant& p, ClockMode clock, const bus::ReaderHooks& hooks, std::chrono::milliseconds idle);

  enum class Due { kNothing, kNewStep, kResend };
  // Takes what arrived and says what to do: compute step() (then done()), write the commands of
  // step() again, or nothing.
  Due poll();
  void done();  // the commands of step() were written

  std::uint64_t step() const { return est_->stamp().step(); }
  const estimation::StateEstimate& estimate() const { return *est_; }
  const estimation::Reference& reference() const { return *ref_; }
  // Refused at the edge, and stamped too far ahead of the last taken (StepGuard).
  std::uint64_t rejected() const { return rejected_of(est_r_, ref_r_) + est_guard_.refused() + ref_guard_.refused(); }
  std::optional<std::uint64_t> last_done() const { return done_; }
  // Realtime: inputs of a backlog left unanswered after this process did not run (BacklogGuard).
  std::uint64_t skipped_stale() const { return backlog_.skipped(); }
  // Once per stall that ended: its length and the inputs skipped, logged as a warning.
  void log_resumed(spdlog::logger& log);

 private:
  bus::Reader<estimation::StateEstimate> est_r_;
  bus::Reader<estimation::Reference> ref_r_;
  std::optional<estimation::StateEstimate> est_;
  std::optional<estimation::Reference> ref_;
  std::optional<std::uint64_t> done_;
  bool resend_ = false;
  StepGuard est_guard_, ref_guard_;
  const bool realtime_;
  std::int64_t est_source_ns_ = 0;  // the writer's timestamp of est_
  BacklogGuard backlog_;
};

}  // namespace marc::service
