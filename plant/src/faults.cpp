#include "marc/plant/faults.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <stdexcept>

namespace marc::plant {

// SensorModule and the sensor FaultTargets share their numbering (0..5) and names.
std::string_view to_string(SensorModule m) { return to_string(static_cast<FaultTarget>(m)); }

std::string_view to_string(FaultKind k) {
  switch (k) {
    case FaultKind::kSensorOff:
      return "sensor_off";
    case FaultKind::kSensorStuck:
      return "sensor_stuck";
    case FaultKind::kSensorBias:
      return "sensor_bias";
    case FaultKind::kSensorNoise:
      return "sensor_noise";
    case FaultKind::kSensorDropout:
      return "sensor_dropout";
    case FaultKind::kMotorOff:
      return "motor_off";
    case FaultKind::kMotorStuck:
      return "motor_stuck";
    case FaultKind::kMotorLoss:
      return "motor_gain";  // the wire's and the CLI's name (FAULT_MOTOR_GAIN, `marc inject`)
    case FaultKind::kActuatorDelay:
      return "actuator_delay";
  }
  return "?";
}

bool is_sensor_fault(FaultKind k) {
  return k == FaultKind::kSensorOff || k == FaultKind::kSensorStuck ||
         k == FaultKind::kSensorBias || k == FaultKind::kSensorNoise ||
         k == FaultKind::kSensorDropout;
}

std::string_view to_string(FaultTarget t) {
  switch (t) {
    case FaultTarget::kEnc1:
      return "enc1";
    case FaultTarget::kEnc2:
      return "enc2";
    case FaultTarget::kEnc3:
      return "enc3";
    case FaultTarget::kEnc4:
      return "enc4";
    case FaultTarget::kGps:
      return "gps";
    case FaultTarget::kIns:
      return "ins";
    case FaultTarget::kMotor1:
      return "motor1";
    case FaultTarget::kMotor2:
      return "motor2";
    case FaultTarget::kMotor3:
      return "motor3";
    case FaultTarget::kMotor4:
      return "motor4";
    case FaultTarget::kAllMotors:
      return "all_motors";
  }
  return "?";
}

bool is_sensor_target(FaultTarget t) { return static_cast<int>(t) < kSensorModules; }

FaultStatus validate(const FaultSpec& s) {
  const std::string who = "fault '" + std::string(to_string(s.kind)) + "' on '" +
                          std::string(to_string(s.target)) + "': ";
  if (static_cast<int>(s.target) > static_cast<int>(FaultTarget::kAllMotors) ||
      static_cast<int>(s.kind) > static_cast<int>(FaultKind::kActuatorDelay)) {
    return {false, "fault: unknown kind or target enum value"};
  }
  if (is_sensor_fault(s.kind) != is_sensor_target(s.target)) {
    return {false, who + (is_sensor_fault(s.kind)
                              ? "a sensor fault needs a sensor target (enc1..enc4, gps, ins)"
                              : "an actuator fault needs a motor target (motor1..motor4, "
                                "all_motors)")};
  }
  if (s.start_step < 0) {
    return {false, who + "start_step must be >= 0, got " + std::to_string(s.start_step)};
  }
  if (s.duration_steps < 0) {
    return {false, who + "duration_steps must be >= 0 (0 = permanent), got " +
                       std::to_string(s.duration_steps)};
  }
  if (!std::isfinite(s.magnitude)) {
    return {false, who + "magnitude must be finite"};
  }
  switch (s.kind) {
    case FaultKind::kSensorNoise:
      if (s.magnitude < 0.0) {
        return {false,
                who + "magnitude (noise std) must be >= 0, got " + std::to_string(s.magnitude)};
      }
      break;
    case FaultKind::kMotorLoss:
      if (s.magnitude < 0.0 || s.magnitude > 1.0) {
        return {false, who + "magnitude (effectiveness gain) must be in [0, 1], got " +
                           std::to_string(s.magnitude)};
      }
      break;
    case FaultKind::kActuatorDelay:
      if (s.delay_steps < 0 || s.delay_steps > kMaxDelaySteps) {
        return {false, who + "delay_steps must be in [0, " + std::to_string(kMaxDelaySteps) +
                           "], got " + std::to_string(s.delay_steps)};
      }
      break;
    default:
      break;
  }
  return {};
}

bool ActiveFaults::any() const {
  for (const auto& s : sensor) {
    if (s.off || s.stuck || s.dropout || s.bias != 0.0 || s.noise_std != 0.0) {
      return true;
    }
  }
  for (const auto& m : motor) {
    if (m.stuck || m.gain != 1.0 || m.delay_steps != 0) {
      return true;
    }
  }
  return false;
}

std::int64_t first_step_at(double t) {
  if (!std::isfinite(t) || t < 0.0 || t > kMaxStartTime) {
    return -1;
  }
  // ceil(t / T_s) can be one off either way in floating point (0.1 / 0.01 = 10.000000000000002):
  // settle it against the stamps' own sim time, step * T_s. Two corrections at most.
  auto k = static_cast<std::int64_t>(std::ceil(t / kTs));
  for (int i = 0; i < 2 && k > 0 && static_cast<double>(k - 1) * kTs >= t; ++i) {
    --k;
  }
  for (int i = 0; i < 2 && static_cast<double>(k) * kTs < t; ++i) {
    ++k;
  }
  return k;
}

int FaultSchedule::drop_finished(std::int64_t now) {
  int kept = 0;
  for (int i = 0; i < count_; ++i) {
    const FaultSpec& f = specs_[static_cast<std::size_t>(i)];
    if (!f.finished_by(now)) {
      specs_[static_cast<std::size_t>(kept++)] = f;
    }
  }
  const int removed = count_ - kept;
  count_ = kept;
  return removed;
}

FaultStatus FaultSchedule::try_add(const FaultSpec& spec, std::int64_t now) {
  FaultStatus st = validate(spec);
  if (!st.ok) {
    return st;
  }
  (void)drop_finished(now);
  if (count_ >= kMaxFaults) {
    return {false, "fault schedule full: " + std::to_string(kMaxFaults) +
                       " faults pending or active (the capacity); clear a target or wait for a "
                       "fault to end"};
  }
  specs_[static_cast<std::size_t>(count_++)] = spec;
  return {};
}

int FaultSchedule::clear_target(FaultTarget target) {
  int kept = 0;
  for (int i = 0; i < count_; ++i) {
    const FaultSpec& f = specs_[static_cast<std::size_t>(i)];
    const bool drop =
        f.target == target || (target == FaultTarget::kAllMotors && !is_sensor_target(f.target));
    if (!drop) {
      specs_[static_cast<std::size_t>(kept++)] = f;
    }
  }
  const int removed = count_ - kept;
  count_ = kept;
  return removed;
}

void FaultSchedule::add(const FaultSpec& spec) {
  FaultStatus st = try_add(spec);
  if (!st.ok) {
    throw std::invalid_argument(st.message);
  }
}

ActiveFaults FaultSchedule::active(std::int64_t step) const {
  ActiveFaults a;
  std::array<double, kSensorModules> noise_var{};
  for (int i = 0; i < count_; ++i) {
    const FaultSpec& s = specs_[static_cast<std::size_t>(i)];
    if (!s.active_at(step)) {
      continue;
    }
    if (is_sensor_target(s.target)) {
      const auto m = static_cast<std::size_t>(s.target);
      SensorFaultState& f = a.sensor[m];
      switch (s.kind) {
        case FaultKind::kSensorOff:
          f.off = true;
          break;
        case FaultKind::kSensorStuck:
          f.stuck = true;
          break;
        case FaultKind::kSensorBias:
          f.bias += s.magnitude;
          break;
        case FaultKind::kSensorNoise:
          noise_var[m] += s.magnitude * s.magnitude;
          break;
        case FaultKind::kSensorDropout:
          f.dropout = true;
          break;
        default:
          break;
      }
      continue;
    }
    for (int k = 0; k < kWheels; ++k) {
      const bool hit = s.target == FaultTarget::kAllMotors ||
                       static_cast<int>(s.target) - static_cast<int>(FaultTarget::kMotor1) == k;
      if (!hit) {
        continue;
      }
      MotorFaultState& f = a.motor[static_cast<std::size_t>(k)];
      switch (s.kind) {
        case FaultKind::kMotorOff:
          f.gain = 0.0;
          break;
        case FaultKind::kMotorStuck:
          f.stuck = true;
          break;
        case FaultKind::kMotorLoss:
          f.gain *= s.magnitude;
          break;
        case FaultKind::kActuatorDelay:
          f.delay_steps = std::max(f.delay_steps, s.delay_steps);
          break;
        default:
          break;
      }
    }
  }
  for (std::size_t m = 0; m < a.sensor.size(); ++m) {
    a.sensor[m].noise_std = std::sqrt(noise_var[m]);
  }
  return a;
}

namespace {
FaultSpec actuator(FaultKind kind, FaultTarget target, std::int64_t start, double magnitude = 0.0,
                   int delay = 0) {
  FaultSpec f;
  f.kind = kind;
  f.target = target;
  f.magnitude = magnitude;
  f.start_step = start;
  f.delay_steps = delay;
  return f;
}
}  // namespace

std::vector<NamedFault> named_faults(std::int64_t start) {
  using K = FaultKind;
  using T = FaultTarget;
  // Wheel numbering of the thesis: 1 = RL, 2 = FL, 3 = FR, 4 = RR; the left side is 1 + 2.
  std::vector<NamedFault> v;
  v.push_back({"nominal", "no fault", {}});
  v.push_back({"fl-gain-40",
               "front-left motor at 40 % of its torque",
               {actuator(K::kMotorLoss, T::kMotor2, start, 0.4)}});
  v.push_back({"left-gain-60",
               "left side (RL + FL) at 60 % of its torque",
               {actuator(K::kMotorLoss, T::kMotor1, start, 0.6),
                actuator(K::kMotorLoss, T::kMotor2, start, 0.6)}});
  v.push_back({"left-gain-40",
               "left side (RL + FL) at 40 % of its torque",
               {actuator(K::kMotorLoss, T::kMotor1, start, 0.4),
                actuator(K::kMotorLoss, T::kMotor2, start, 0.4)}});
  v.push_back({"left-gain-20",
               "left side (RL + FL) at 20 % of its torque",
               {actuator(K::kMotorLoss, T::kMotor1, start, 0.2),
                actuator(K::kMotorLoss, T::kMotor2, start, 0.2)}});
  v.push_back({"all-gain-50",
               "every motor at 50 % of its torque",
               {actuator(K::kMotorLoss, T::kAllMotors, start, 0.5)}});
  v.push_back(
      {"fl-off", "front-left motor off (case 3a)", {actuator(K::kMotorOff, T::kMotor2, start)}});
  v.push_back({"fl-stuck",
               "front-left motor stuck at its last command",
               {actuator(K::kMotorStuck, T::kMotor2, start)}});
  v.push_back(
      {"front-off",
       "both front motors off (case 3b-flfr)",
       {actuator(K::kMotorOff, T::kMotor2, start), actuator(K::kMotorOff, T::kMotor3, start)}});
  v.push_back({"delay-40",
               "every motor delayed by 40 T_s",
               {actuator(K::kActuatorDelay, T::kAllMotors, start, 0.0, 40)}});
  v.push_back({"delay-63",
               "every motor delayed by 63 T_s (the plant's longest)",
               {actuator(K::kActuatorDelay, T::kAllMotors, start, 0.0, kMaxDelaySteps)}});
  return v;
}

NamedFault named_fault(std::string_view name, std::int64_t start_step) {
  std::string known;
  for (NamedFault& f : named_faults(start_step)) {
    if (f.name == name) return f;
    known += (known.empty() ? "" : ", ") + f.name;
  }
  throw std::invalid_argument("fault '" + std::string(name) +
                              "' is not a named fault; known: " + known);
}

bool is_named_fault(std::string_view name) {
  const auto all = named_faults();
  return std::any_of(all.begin(), all.end(), [&](const NamedFault& f) { return f.name == name; });
}

ThesisCase parse_thesis_case(std::string_view name) {
  std::string n;
  for (char ch : name) {
    n.push_back(static_cast<char>(std::tolower(static_cast<unsigned char>(ch))));
  }
  if (n.rfind("case", 0) == 0) {
    n.erase(0, 4);
  }
  if (!n.empty() && (n[0] == '_' || n[0] == '-' || n[0] == ' ')) {
    n.erase(0, 1);
  }
  if (n == "1") return ThesisCase::kCase1;
  if (n == "2") return ThesisCase::kCase2;
  if (n == "3a") return ThesisCase::kCase3a;
  if (n == "3b" || n == "3b-flfr" || n == "3b_flfr") return ThesisCase::kCase3bFlFr;
  if (n == "3b-flrr" || n == "3b_flrr") return ThesisCase::kCase3bFlRr;
  if (n == "3c") return ThesisCase::kCase3c;
  if (n == "4") return ThesisCase::kCase4;
  throw std::invalid_argument("unknown thesis case '" + std::string(name) +
                              "'; accepted: 1, 2, 3a, 3b-flfr, 3b-flrr, 3c, 4");
}

std::string_view to_string(ThesisCase c) {
  switch (c) {
    case ThesisCase::kCase1:
      return "1";
    case ThesisCase::kCase2:
      return "2";
    case ThesisCase::kCase3a:
      return "3a";
    case ThesisCase::kCase3bFlFr:
      return "3b-flfr";
    case ThesisCase::kCase3bFlRr:
      return "3b-flrr";
    case ThesisCase::kCase3c:
      return "3c";
    case ThesisCase::kCase4:
      return "4";
  }
  return "?";
}

std::vector<FaultSpec> thesis_case_faults(ThesisCase c, int delay_steps, std::int64_t start_step) {
  auto motor_off = [&](FaultTarget t) {
    return FaultSpec{FaultKind::kMotorOff, t, 0.0, start_step, 0, 0};
  };
  std::vector<FaultSpec> out;
  switch (c) {
    case ThesisCase::kCase1:
      break;
    case ThesisCase::kCase2:
      out.push_back({FaultKind::kSensorOff, FaultTarget::kEnc1, 0.0, 500, 0, 0});
      break;
    case ThesisCase::kCase3a:
      out.push_back(motor_off(FaultTarget::kMotor2));
      break;
    case ThesisCase::kCase3bFlFr:
      out.push_back(motor_off(FaultTarget::kMotor2));
      out.push_back(motor_off(FaultTarget::kMotor3));
      break;
    case ThesisCase::kCase3bFlRr:
      out.push_back(motor_off(FaultTarget::kMotor2));
      out.push_back(motor_off(FaultTarget::kMotor4));
      break;
    case ThesisCase::kCase3c:
      out.push_back(motor_off(FaultTarget::kMotor3));
      out.push_back(motor_off(FaultTarget::kMotor4));
      break;
    case ThesisCase::kCase4:
      out.push_back(
          {FaultKind::kActuatorDelay, FaultTarget::kAllMotors, 0.0, start_step, 0, delay_steps});
      break;
  }
  for (const FaultSpec& s : out) {
    FaultStatus st = validate(s);
    if (!st.ok) {
      throw std::invalid_argument(st.message);
    }
  }
  return out;
}

void ActuatorChain::reset() {
  for (auto& r : ring_) {
    r.fill(0.0);
  }
  head_ = 0;
  held_.fill(0.0);
}

Motor4 ActuatorChain::apply(const Motor4& u, const ActiveFaults& faults, Motor4& gain) {
  constexpr int kSize = kMaxDelaySteps + 1;
  head_ = (head_ + 1) % kSize;
  ring_[static_cast<std::size_t>(head_)] = u;
  Motor4 out{};
  for (int k = 0; k < kWheels; ++k) {
    const auto ks = static_cast<std::size_t>(k);
    const MotorFaultState& f = faults.motor[ks];
    const int idx = (head_ - f.delay_steps + kSize) % kSize;
    double cmd = ring_[static_cast<std::size_t>(idx)][ks];
    if (f.stuck) {
      cmd = held_[ks];
    } else {
      held_[ks] = cmd;
    }
    out[ks] = cmd;
    gain[ks] = f.gain;
  }
  return out;
}

}  // namespace marc::plant
