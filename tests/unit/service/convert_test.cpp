// Wire <-> plant conversions: enum orders agree, fault injections are checked like the plant does.
#include <gtest/gtest.h>

#include <cmath>

#include "marc/service/convert.hpp"
#include "marc/service/runtime.hpp"

using namespace marc;

namespace {

TEST(Convert, IdlAndPlantEnumsAgreeByName) {
  for (std::size_t i = 0; i < types::EnumInfo<mission::FaultTarget>::kNames.size(); ++i) {
    const auto t = static_cast<mission::FaultTarget>(i);
    EXPECT_EQ(service::short_name(t), plant::to_string(service::to_plant(t)));
  }
  for (std::size_t i = 0; i < types::EnumInfo<common::SensorModule>::kNames.size(); ++i) {
    const auto m = static_cast<common::SensorModule>(i);
    EXPECT_EQ(service::short_name(m), plant::to_string(service::to_plant(m)));
  }
  EXPECT_EQ(service::short_name(mission::FaultKind::FAULT_SENSOR_OFF), "sensor_off");
  EXPECT_EQ(service::parse_short_name<mission::FaultKind>("actuator_delay"), mission::FaultKind::FAULT_ACTUATOR_DELAY);
  EXPECT_FALSE(service::parse_short_name<mission::FaultKind>("FAULT_SENSOR_OFF"));
}

mission::FaultInjection inj(mission::FaultKind k, mission::FaultTarget t, double mag, double dur,
                            std::uint64_t at = 0) {
  mission::FaultInjection f;
  f.kind(k);
  f.target(t);
  f.magnitude(mag);
  f.duration(dur);
  f.start_step(at);
  return f;
}

// The plant's messages name a kind as `marc inject` does (sensor_off .. motor_gain ..).
TEST(Convert, PlantFaultKindNamesAreTheCliNames) {
  using K = mission::FaultKind;
  for (std::size_t i = 1; i < types::EnumInfo<K>::kNames.size(); ++i) {  // all but FAULT_CLEAR
    const auto k = static_cast<K>(i);
    const bool sensor = k <= K::FAULT_SENSOR_DROPOUT;
    const auto c = service::to_fault_request(
        inj(k, sensor ? mission::FaultTarget::TARGET_ENC1 : mission::FaultTarget::TARGET_MOTOR1, 0, 0), 0);
    ASSERT_TRUE(c.request) << service::short_name(k) << ": " << c.error;
    EXPECT_EQ(plant::to_string(c.request->spec.kind), service::short_name(k));
  }
  const auto bad = service::to_fault_request(inj(K::FAULT_MOTOR_GAIN, mission::FaultTarget::TARGET_MOTOR2, 1.5, 0), 0);
  ASSERT_FALSE(bad.request);
  EXPECT_NE(bad.error.find("fault 'motor_gain' on 'motor2'"), std::string::npos) << bad.error;
}

TEST(Convert, FaultInjectionsBecomePlantFaultsOrAreRefused) {
  using K = mission::FaultKind;
  using T = mission::FaultTarget;
  auto ok = service::to_fault_request(inj(K::FAULT_MOTOR_GAIN, T::TARGET_MOTOR2, 0.4, 1.5), 700);
  ASSERT_TRUE(ok.request) << ok.error;
  EXPECT_EQ(ok.request->spec.kind, plant::FaultKind::kMotorLoss);
  EXPECT_EQ(ok.request->spec.target, plant::FaultTarget::kMotor2);
  EXPECT_EQ(ok.request->spec.start_step, 700);  // 0 = now
  EXPECT_EQ(ok.request->spec.duration_steps, 150);
  EXPECT_EQ(ok.request->spec.magnitude, 0.4);
  auto at = service::to_fault_request(inj(K::FAULT_SENSOR_OFF, T::TARGET_ENC1, 0, 0, 500), 3);
  ASSERT_TRUE(at.request);
  EXPECT_EQ(at.request->spec.start_step, 500);
  EXPECT_EQ(at.request->spec.duration_steps, 0);
  auto d = service::to_fault_request(inj(K::FAULT_ACTUATOR_DELAY, T::TARGET_ALL_MOTORS, 4, 0), 0);
  ASSERT_TRUE(d.request);
  EXPECT_EQ(d.request->spec.delay_steps, 4);
  auto clear = service::to_fault_request(inj(K::FAULT_CLEAR, T::TARGET_GPS, 0, 0), 0);
  ASSERT_TRUE(clear.request);
  EXPECT_TRUE(clear.request->clear);

  EXPECT_FALSE(service::to_fault_request(inj(K::FAULT_MOTOR_GAIN, T::TARGET_MOTOR1, 1.5, 0), 0).request);
  EXPECT_FALSE(service::to_fault_request(inj(K::FAULT_SENSOR_OFF, T::TARGET_MOTOR1, 0, 0), 0).request);
  EXPECT_FALSE(service::to_fault_request(inj(K::FAULT_MOTOR_OFF, T::TARGET_GPS, 0, 0), 0).request);
  const auto frac = service::to_fault_request(inj(K::FAULT_ACTUATOR_DELAY, T::TARGET_MOTOR1, 2.5, 0), 0);
  EXPECT_FALSE(frac.request);
  EXPECT_NE(frac.error.find("integer 0..63"), std::string::npos) << frac.error;
  mission::FaultInjection unknown = inj(K::FAULT_SENSOR_OFF, T::TARGET_ENC1, 0, 0);
  unknown.kind(static_cast<K>(42));
  const auto u = service::to_fault_request(unknown, 0);
  EXPECT_FALSE(u.request);
  EXPECT_NE(u.error.find("valid: clear | sensor_off"), std::string::npos) << u.error;
}

TEST(Convert, AStartTimeBecomesTheFirstStepAtThatSimTime) {
  using K = mission::FaultKind;
  using T = mission::FaultTarget;
  auto f = inj(K::FAULT_SENSOR_BIAS, T::TARGET_GPS, 1.0, 0.5);
  f.start_time(12.345);  // 12.34 < 12.345 <= 12.35
  auto c = service::to_fault_request(f, 40);
  ASSERT_TRUE(c.request) << c.error;
  EXPECT_EQ(c.request->spec.start_step, 1235);
  EXPECT_EQ(c.request->spec.duration_steps, 50);
  f.start_time(3.0);
  EXPECT_EQ(service::to_fault_request(f, 40).request->spec.start_step, 300);
  f.start_time(0.0);  // not given: now
  EXPECT_EQ(service::to_fault_request(f, 40).request->spec.start_step, 40);
  f.start_time(2.0);
  f.start_step(7);
  const auto both = service::to_fault_request(f, 40);
  EXPECT_FALSE(both.request);
  EXPECT_NE(both.error.find("both given"), std::string::npos) << both.error;
  f.start_step(0);
  for (double bad : {-1.0, static_cast<double>(NAN), static_cast<double>(INFINITY), 2.0e6}) {
    f.start_time(bad);
    const auto b = service::to_fault_request(f, 40);
    EXPECT_FALSE(b.request) << bad;
    EXPECT_NE(b.error.find("start_time"), std::string::npos) << b.error;
  }
  // The edge check refuses them too (the IDL range, finite).
  f.start_time(static_cast<double>(NAN));
  EXPECT_FALSE(types::validate(f));
  f.start_time(-0.5);
  EXPECT_FALSE(types::validate(f));
  f.start_time(10.0);
  EXPECT_TRUE(types::validate(f));
}

TEST(Convert, LockstepMakesStreamsReliableAndKeepsStateProfiles) {
  const auto qos = bus::QosFile::load(bus::QosFile::default_path());
  // A plain reader of a stream: best effort in real time, reliable and deep in lockstep.
  const auto rt = service::reader_qos(qos, topics::kTick.name, service::ClockMode::kRealtime);
  const auto ls = service::reader_qos(qos, topics::kTick.name, service::ClockMode::kLockstep);
  EXPECT_EQ(rt.reliability, bus::Reliability::kBestEffort);
  EXPECT_EQ(ls.reliability, bus::Reliability::kReliable);
  EXPECT_EQ(ls.deadline, bus::kInfinite);
  EXPECT_GE(ls.depth, 64);
  // Its writers (stream_kept): reliable with a durable history in both; in lockstep as deep as
  // the readers and without deadline, and every plain reader matches them.
  for (const auto clock : {service::ClockMode::kRealtime, service::ClockMode::kLockstep}) {
    const auto w = service::topic_qos(qos, topics::kTick.name, clock);
    EXPECT_EQ(w.reliability, bus::Reliability::kReliable);
    EXPECT_EQ(w.durability, bus::Durability::kTransientLocal);
    EXPECT_EQ(w.durability_service_depth, 256);
    EXPECT_EQ(bus::unmet_request(w, service::reader_qos(qos, topics::kTick.name, clock)), nullptr);
  }
  EXPECT_EQ(service::topic_qos(qos, topics::kTick.name, service::ClockMode::kLockstep).deadline, bus::kInfinite);
  EXPECT_GE(service::topic_qos(qos, topics::kTick.name, service::ClockMode::kLockstep).depth, 1024);
  const auto cmd = service::topic_qos(qos, topics::kWheelCommand.name, service::ClockMode::kLockstep);
  EXPECT_EQ(cmd.ownership, bus::Ownership::kExclusive);  // hot standby still works in lockstep
  const auto goal = service::topic_qos(qos, topics::kGoal.name, service::ClockMode::kLockstep);
  EXPECT_EQ(goal, qos.profile_for_topic(std::string(topics::kGoal.name)));
  EXPECT_THROW(service::parse_clock("fast"), bus::ConfigError);
}

// The sensor frame of a tick: exactly the modules its samples_mask names carry its readings, the
// others are invalid (docs/services.md, "The sensor frame").
TEST(Convert, ATickGivesTheReadingsItsMaskNamesAndNoOthers) {
  sensors::PlantTick t;
  t.stamp().step(12);
  t.samples_mask(0x15);  // encoders 1 and 3, GPS; not encoders 2 and 4, not the INS
  t.enc_omega({1.5, 2.5, 3.5, 4.5});
  t.gps_position({10.0, 20.0, 0.5});
  t.ins_position({7.0, 8.0, 9.0});
  t.ins_heading(0.25);
  const plant::SensorFrame fr = service::sensor_frame(t);
  EXPECT_EQ(fr.step, 12);
  EXPECT_TRUE(fr.enc[0].valid);
  EXPECT_EQ(fr.enc[0].omega, 1.5);
  EXPECT_FALSE(fr.enc[1].valid);
  EXPECT_TRUE(fr.enc[2].valid);
  EXPECT_EQ(fr.enc[2].omega, 3.5);
  EXPECT_FALSE(fr.enc[3].valid);
  EXPECT_TRUE(fr.gps.valid);
  EXPECT_EQ(fr.gps.enu, plant::Vector3(10.0, 20.0, 0.5));
  EXPECT_FALSE(fr.ins.valid);
  t.samples_mask(0x20);  // the INS alone
  const plant::SensorFrame ins = service::sensor_frame(t);
  EXPECT_TRUE(ins.ins.valid);
  EXPECT_EQ(ins.ins.enu, plant::Vector3(7.0, 8.0, 9.0));
  EXPECT_EQ(ins.ins.heading, 0.25);
  for (const auto& e : ins.enc) EXPECT_FALSE(e.valid);
  EXPECT_FALSE(ins.gps.valid);
}

}  // namespace
