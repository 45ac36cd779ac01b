#include "marc/service/convert.hpp"

#include <cmath>

namespace marc::service {

plant::FaultTarget to_plant(mission::FaultTarget t) {
  // Same order in the IDL and the plant library (checked by a test).
  return static_cast<plant::FaultTarget>(static_cast<int>(t));
}

std::string network_name(std::size_t k) {
  if (k < types::EnumInfo<common::SensorModule>::kNames.size()) {
    return short_name(static_cast<common::SensorModule>(k));
  }
  return "unc";
}

plant::SensorFrame sensor_frame(const sensors::PlantTick& t) {
  plant::SensorFrame f;
  f.step = static_cast<std::int64_t>(t.stamp().step());
  const auto mask = t.samples_mask();
  for (std::size_t k = 0; k < plant::kWheels; ++k) {
    if ((mask >> k) & 1u) f.enc[k] = {t.enc_omega()[k], true};
  }
  if ((mask >> 4) & 1u) {
    f.gps.enu = plant::Vector3(t.gps_position()[0], t.gps_position()[1], t.gps_position()[2]);
    f.gps.valid = true;
  }
  if ((mask >> 5) & 1u) {
    f.ins.enu = plant::Vector3(t.ins_position()[0], t.ins_position()[1], t.ins_position()[2]);
    f.ins.heading = t.ins_heading();
    f.ins.valid = true;
  }
  return f;
}

plant::SensorModule to_plant(common::SensorModule m) { return static_cast<plant::SensorModule>(static_cast<int>(m)); }

FaultConversion to_fault_request(const mission::FaultInjection& f, std::int64_t current_step) {
  using K = mission::FaultKind;
  FaultRequest r;
  r.spec.target = to_plant(f.target());
  if (static_cast<std::size_t>(f.target()) >= types::EnumInfo<mission::FaultTarget>::kNames.size()) {
    return {std::nullopt, "target " + std::to_string(static_cast<int>(f.target())) +
                              " is unknown; valid: " + short_names<mission::FaultTarget>()};
  }
  switch (f.kind()) {
    case K::FAULT_CLEAR:
      r.clear = true;
      return {r, {}};
    case K::FAULT_SENSOR_OFF:
      r.spec.kind = plant::FaultKind::kSensorOff;
      break;
    case K::FAULT_SENSOR_STUCK:
      r.spec.kind = plant::FaultKind::kSensorStuck;
      break;
    case K::FAULT_SENSOR_BIAS:
      r.spec.kind = plant::FaultKind::kSensorBias;
      break;
    case K::FAULT_SENSOR_NOISE:
      r.spec.kind = plant::FaultKind::kSensorNoise;
      break;
    case K::FAULT_SENSOR_DROPOUT:
      r.spec.kind = plant::FaultKind::kSensorDropout;
      break;
    case K::FAULT_MOTOR_OFF:
      r.spec.kind = plant::FaultKind::kMotorOff;
      break;
    case K::FAULT_MOTOR_STUCK:
      r.spec.kind = plant::FaultKind::kMotorStuck;
      break;
    case K::FAULT_MOTOR_GAIN:
      r.spec.kind = plant::FaultKind::kMotorLoss;
      break;
    case K::FAULT_ACTUATOR_DELAY:
      r.spec.kind = plant::FaultKind::kActuatorDelay;
      break;
    default:
      return {std::nullopt, "kind " + std::to_string(static_cast<int>(f.kind())) +
                                " is unknown; valid: " + short_names<mission::FaultKind>()};
  }
  if (!std::isfinite(f.magnitude()) || !std::isfinite(f.duration()) || f.duration() < 0) {
    return {std::nullopt, "magnitude and duration must be finite, duration >= 0 s"};
  }
  if (r.spec.kind == plant::FaultKind::kActuatorDelay) {
    const double k = f.magnitude();
    if (k != std::floor(k) || k < 0 || k > plant::kMaxDelaySteps) {
      return {std::nullopt,
              "actuator_delay: magnitude is the delay in control periods, an integer "
              "0.." +
                  std::to_string(plant::kMaxDelaySteps) + "; got " + std::to_string(k)};
    }
    r.spec.delay_steps = static_cast<int>(k);
  } else {
    r.spec.magnitude = f.magnitude();
  }
  if (!std::isfinite(f.start_time()) || f.start_time() < 0 || f.start_time() > plant::kMaxStartTime) {
    return {std::nullopt, "start_time: seconds of sim time, finite and in [0, " +
                              std::to_string(static_cast<long long>(plant::kMaxStartTime)) + "]; got " +
                              std::to_string(f.start_time())};
  }
  if (f.start_time() > 0 && f.start_step() != 0) {
    return {std::nullopt, "start_step (" + std::to_string(f.start_step()) + ") and start_time (" +
                              std::to_string(f.start_time()) + " s) both given: give one"};
  }
  if (f.start_time() > 0) {
    r.spec.start_step = plant::first_step_at(f.start_time());  // in range: checked above
  } else {
    r.spec.start_step = f.start_step() == 0 ? current_step : static_cast<std::int64_t>(f.start_step());
  }
  r.spec.duration_steps = static_cast<std::int64_t>(std::llround(f.duration() / plant::kTs));
  if (f.duration() > 0 && r.spec.duration_steps == 0) r.spec.duration_steps = 1;
  if (const plant::FaultStatus st = plant::validate(r.spec); !st.ok) {
    return {std::nullopt, st.message};
  }
  return {r, {}};
}

}  // namespace marc::service
