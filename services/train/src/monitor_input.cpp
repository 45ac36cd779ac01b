#include "marc/train/monitor_input.hpp"

#include "marc/plant/params.hpp"

namespace marc::train {

brains::MonitorSample monitor_input(const plant::SensorFrame& f, double e_v, double e_omega, bool standstill_asked,
                                    const brains::MonitorSample& previous) noexcept {
  brains::MonitorSample s = previous;
  for (std::size_t k = 0; k < brains::kNumEncoders; ++k) {
    if (f.enc[k].valid) s.encoder[k] = f.enc[k].omega;
  }
  if (f.gps.valid) {
    for (std::size_t i = 0; i < brains::kNumGpsChannels; ++i) {
      s.gps[i] = f.gps.enu[static_cast<Eigen::Index>(i)];
    }
  }
  if (f.ins.valid) {
    for (std::size_t i = 0; i < 3; ++i) s.ins[i] = f.ins.enu[static_cast<Eigen::Index>(i)];
    s.ins[3] = previous.ins[3] + plant::wrap_angle(f.ins.heading - previous.ins[3]);
  }
  s.e_v = e_v;
  s.e_omega = e_omega;
  s.standstill_asked = standstill_asked;
  return s;
}

brains::MonitorSample monitor_input(const plant::StepOutput& out, const brains::MonitorSample& previous) noexcept {
  return monitor_input(out.sensors, out.reference.v_ref - out.estimate[plant::kVx],
                       out.reference.omega_ref - out.estimate[plant::kOmega],
                       out.reference.v_ref == 0.0 && out.reference.omega_ref == 0.0, previous);
}

bool MonitorFeed::push(brains::Monitor& monitor, const plant::StepOutput& out) noexcept {
  last_ = monitor_input(out, last_);
  return monitor.push(last_);
}

}  // namespace marc::train
