#include "marc/service/controller_inputs.hpp"

namespace marc::service {

ControllerInputs::ControllerInputs(bus::Participant& p, ClockMode clock, const bus::ReaderHooks& hooks,
                                   std::chrono::milliseconds idle)
    : est_r_(p, std::string(topics::kEstimate.name), reader_qos(p.qos(), topics::kEstimate.name, clock), hooks),
      ref_r_(p, std::string(topics::kReference.name), reader_qos(p.qos(), topics::kReference.name, clock), hooks),
      realtime_(clock == ClockMode::kRealtime),
      backlog_(BacklogGuard::Params{idle + std::chrono::milliseconds(250), std::chrono::milliseconds(30)}) {}

ControllerInputs::Due ControllerInputs::poll() {
  if (realtime_) backlog_.on_pass(BacklogGuard::Clock::now());
  estimation::StateEstimate e;
  bus::SampleInfo info;
  auto step_of = [](const auto& s) { return s ? std::optional<std::uint64_t>(s->stamp().step()) : std::nullopt; };
  while (est_r_.take(e, &info)) {
    if (!est_guard_.admit(step_of(est_), e.stamp().step())) continue;  // far in the future
    if (!est_ || e.stamp().step() >= est_->stamp().step()) {
      est_ = e;
      est_source_ns_ = info.source_timestamp_ns;
    }
  }
  estimation::Reference r;
  while (ref_r_.take(r)) {
    if (!ref_guard_.admit(step_of(ref_), r.stamp().step())) continue;
    if (!ref_ || r.stamp().step() >= ref_->stamp().step()) ref_ = r;
    if (done_ && r.stamp().step() == *done_) resend_ = true;
  }
  if (!est_ || !ref_ || est_->stamp().step() != ref_->stamp().step()) return Due::kNothing;
  const auto n = est_->stamp().step();
  if (!done_ || n > *done_) {
    // Left unanswered (the plant refuses a command this late), as if done: not judged again.
    // Its lateness is judged now, when it would be answered, not when it was taken: an estimate
    // taken just before the process stopped, whose reference came after it resumed, is as old
    // as the backlog behind it (before, it ended the stall unskipped and the whole backlog was
    // answered: 792 late commands in CI).
    if (realtime_ && backlog_.skip(bus::now_ns() - est_source_ns_)) {
      done_ = n;
      return Due::kNothing;
    }
    return Due::kNewStep;
  }
  const bool again = n == *done_ && resend_;
  resend_ = false;
  return again ? Due::kResend : Due::kNothing;
}

void ControllerInputs::log_resumed(spdlog::logger& log) {
  if (const auto r = backlog_.take_resumed()) {
    log.warn(
        "step {}: this process did not run for {} ms (stopped, or starved of the CPU): {} stale input(s) of "
        "the backlog left unanswered ({} so far)",
        step(), r->gap.count(), r->skipped, backlog_.skipped());
  }
}

void ControllerInputs::done() {
  done_ = step();
  resend_ = false;
}

}  // namespace marc::service
