#include "marc/service/controller_inputs.hpp"

namespace marc::service {

ControllerInputs::ControllerInputs(bus::Participant& p, ClockMode clock, const bus::ReaderHooks& hooks)
    : est_r_(p, std::string(topics::kEstimate.name), reader_qos(p.qos(), topics::kEstimate.name, clock), hooks),
      ref_r_(p, std::string(topics::kReference.name), reader_qos(p.qos(), topics::kReference.name, clock), hooks) {}

ControllerInputs::Due ControllerInputs::poll() {
  estimation::StateEstimate e;
  auto step_of = [](const auto& s) { return s ? std::optional<std::uint64_t>(s->stamp().step()) : std::nullopt; };
  while (est_r_.take(e)) {
    if (!est_guard_.admit(step_of(est_), e.stamp().step())) continue;  // far in the future
    if (!est_ || e.stamp().step() >= est_->stamp().step()) est_ = e;
  }
  estimation::Reference r;
  while (ref_r_.take(r)) {
    if (!ref_guard_.admit(step_of(ref_), r.stamp().step())) continue;
    if (!ref_ || r.stamp().step() >= ref_->stamp().step()) ref_ = r;
    if (done_ && r.stamp().step() == *done_) resend_ = true;
  }
  if (!est_ || !ref_ || est_->stamp().step() != ref_->stamp().step()) return Due::kNothing;
  const auto n = est_->stamp().step();
  if (!done_ || n > *done_) return Due::kNewStep;
  const bool again = n == *done_ && resend_;
  resend_ = false;
  return again ? Due::kResend : Due::kNothing;
}

void ControllerInputs::done() {
  done_ = step();
  resend_ = false;
}

}  // namespace marc::service
