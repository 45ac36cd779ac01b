// The plant services over DDS (marc-plant, marc-estimator, marc-navigator, marc-fbl: four
// processes) close the loop: lockstep runs equal the in-process Simulation bit for bit on every
// vendor mix; the realtime watchdog zeroes a lost controller's wheels and releases them when it
// is back; lockstep steps on after its timeout and recovers; `marc inject` reaches the plant and
// reports the plant's answer (applied or refused) to its own injection.
// Domain ids 140..142, 145 and 210..219 (this file only; 143..144 are capture_test's, 146..149
// launch_test's).
#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/bus/roles.hpp"
#include "marc/bus/topics.hpp"
#include "marc/plant/simulation.hpp"
#include "marc/service/runtime.hpp"
#include "support/process.hpp"

using namespace marc;
using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;
using bus::Vendor;

namespace {

std::string bin(const std::string& name) { return test::bin_dir() + "/" + name; }
std::string vname(Vendor v) { return std::string(bus::to_string(v)); }
std::string tmp(const std::string& name) {  // per test process (see launch_test.cpp)
  return (std::filesystem::temp_directory_path() / (std::to_string(::getpid()) + "_" + name)).string();
}
std::string slurp(const std::filesystem::path& p) { return marc::test::slurp(p.string()); }

struct Mix {
  const char* name;
  Vendor plant, estimator, navigator, fbl;
  int domain;
};

// The four pipeline stages of one system; the plant is started by the test itself.
struct Stages {
  std::unique_ptr<test::Child> estimator, navigator, fbl;
  Stages(const Mix& m, const std::string& clock, const std::vector<std::string>& nav_extra, const std::string& tag) {
    const std::string d = std::to_string(m.domain);
    estimator = std::make_unique<test::Child>(
        std::vector<std::string>{bin("marc-estimator"), "--dds", vname(m.estimator), "--domain", d, "--clock", clock},
        "", tmp(tag + ".estimator.log"));
    std::vector<std::string> nav{bin("marc-navigator"), "--dds", vname(m.navigator), "--domain", d, "--clock", clock};
    nav.insert(nav.end(), nav_extra.begin(), nav_extra.end());
    navigator = std::make_unique<test::Child>(nav, "", tmp(tag + ".navigator.log"));
    start_fbl(m, clock, tag);
  }
  void start_fbl(const Mix& m, const std::string& clock, const std::string& tag) {
    fbl = std::make_unique<test::Child>(std::vector<std::string>{bin("marc-fbl"), "--dds", vname(m.fbl), "--domain",
                                                                 std::to_string(m.domain), "--clock", clock},
                                        "", tmp(tag + ".fbl.log"));
  }
  void stop() {
    for (auto* c : {estimator.get(), navigator.get(), fbl.get()}) {
      if (c) c->signal(SIGTERM);
    }
    for (auto* c : {estimator.get(), navigator.get(), fbl.get()}) {
      if (c) {
        EXPECT_EQ(c->wait(10s), 0);
      }
    }
  }
};

std::array<double, 5> final_state_of(const std::string& plant_stdout) {
  std::array<double, 5> x{};
  long long step = 0;
  const auto pos = plant_stdout.find("plant: final step");
  if (pos == std::string::npos) return {NAN, NAN, NAN, NAN, NAN};
  std::sscanf(plant_stdout.c_str() + pos, "plant: final step %lld x %lf y %lf theta %lf vx %lf omega %lf", &step, &x[0],
              &x[1], &x[2], &x[3], &x[4]);
  return x;
}

void PrintTo(const Mix& m, std::ostream* os) { *os << m.name; }

class LockstepMix : public testing::TestWithParam<Mix> {};

TEST_P(LockstepMix, EqualsTheInProcessSimulationBitForBit) {
  const Mix m = GetParam();
  constexpr int kSteps = 600;
  const std::string tag = std::string("lockstep_") + m.name;
  Stages stages(m, "lockstep", {"--goal", "35", "35"}, tag);
  test::Child plant({bin("marc-plant"), "--dds", vname(m.plant), "--domain", std::to_string(m.domain), "--clock",
                     "lockstep", "--max-steps", std::to_string(kSteps), "--seed", "7"},
                    tmp(tag + ".plant.out"), tmp(tag + ".plant.log"));
  ASSERT_EQ(plant.wait(120s), 0) << slurp(tmp(tag + ".plant.log"));
  stages.stop();
  const auto got = final_state_of(slurp(tmp(tag + ".plant.out")));

  plant::SimulationConfig cfg;
  cfg.seed = 7;
  plant::Simulation sim(cfg);
  for (int k = 0; k < kSteps; ++k) sim.step(sim.filter_action(sim.fbl_action()));
  const auto& t = sim.output().truth;
  for (int i = 0; i < 5; ++i) {
    EXPECT_EQ(got[static_cast<std::size_t>(i)], t[i]) << "state " << i << " differs; plant log:\n"
                                                      << slurp(tmp(tag + ".plant.log"));
  }
  if (HasFailure()) {  // what the stages said (a refused writer, a stale input), once
    for (const char* stage : {"estimator", "navigator", "fbl"}) {
      std::cerr << "---- " << stage << " log:\n" << slurp(tmp(tag + "." + stage + ".log"));
    }
  }
  EXPECT_GT(t[plant::kX], 1.0);  // the rover did move toward the goal
  const std::string log = slurp(tmp(tag + ".plant.log"));
  EXPECT_NE(log.find("lockstep timeouts 0"), std::string::npos) << log;
}

INSTANTIATE_TEST_SUITE_P(
    Vendors, LockstepMix,
    testing::Values(Mix{"cyclone", Vendor::kCycloneDds, Vendor::kCycloneDds, Vendor::kCycloneDds, Vendor::kCycloneDds,
                        140},
                    Mix{"fastdds", Vendor::kFastDds, Vendor::kFastDds, Vendor::kFastDds, Vendor::kFastDds, 141},
                    Mix{"mixed", Vendor::kFastDds, Vendor::kCycloneDds, Vendor::kFastDds, Vendor::kCycloneDds, 142}),
    [](const testing::TestParamInfo<Mix>& i) { return std::string(i.param.name); });

// Reads the plant's tick stream (what each step's motor drivers took) from the test process.
struct TickWatch {
  std::unique_ptr<bus::Participant> part;
  bus::Waker waker;
  std::unique_ptr<bus::Reader<sensors::PlantTick>> r;
  // Reads with the QoS of the system's clock, as every stage does.
  TickWatch(Vendor v, int domain, service::ClockMode clock) {
    auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
    part = bus::make_participant({v, domain, "test"}, qos);
    r = std::make_unique<bus::Reader<sensors::PlantTick>>(*part, std::string(topics::kTick.name),
                                                          service::topic_qos(*qos, topics::kTick.name, clock),
                                                          bus::ReaderHooks{&waker, {}});
  }
  // Waits until a tick satisfies `pred`; returns it (or nullopt at the timeout).
  template <class P>
  std::optional<sensors::PlantTick> until(P pred, std::chrono::milliseconds timeout) {
    const auto end = Clock::now() + timeout;
    sensors::PlantTick t;
    while (Clock::now() < end) {
      while (r->take(t)) {
        if (pred(t)) return t;
      }
      waker.wait_for(50ms);
    }
    return std::nullopt;
  }
};

// The tick is the step's sensor frame (docs/services.md, "The sensor frame"): for every step, its
// readings are those of the step's samples on marc/sensors/*, its mask names the samples
// written, and a module not sampled (a GPS dropout, injected) reads 0. A Fast DDS plant read by
// Cyclone, so the new fields cross vendors too.
TEST(PlantTick, CarriesTheReadingsOfItsStepsSensorSamples) {
  const int domain = 213;
  const std::string d = std::to_string(domain);
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  auto part = bus::make_participant({Vendor::kCycloneDds, domain, "test"}, qos);
  const auto clock = service::ClockMode::kRealtime;  // no controller needed: the watchdog zeroes
  // The profile's readers keep the newest 4 samples; this test, starved under load, polls late
  // (a 20 ms poll missed 162 of 2994 samples in CI): it keeps them all, so what is lost is what
  // the best-effort streams lost on the way.
  auto q = [&](std::string_view t) {
    auto x = service::topic_qos(*qos, t, clock);
    x.depth = std::max(x.depth, 1000);
    return x;
  };
  bus::Waker w;
  bus::Reader<sensors::PlantTick> tick_r(*part, std::string(topics::kTick.name), q(topics::kTick.name), {&w, {}});
  bus::Reader<sensors::EncoderSample> enc_r(*part, std::string(topics::kEncoder.name), q(topics::kEncoder.name),
                                            {&w, {}});
  bus::Reader<sensors::GpsSample> gps_r(*part, std::string(topics::kGps.name), q(topics::kGps.name), {&w, {}});
  bus::Reader<sensors::InsSample> ins_r(*part, std::string(topics::kIns.name), q(topics::kIns.name), {&w, {}});
  test::Child plant({bin("marc-plant"), "--dds", "fastdds", "--domain", d, "--clock", "realtime", "--max-steps", "500"},
                    tmp("tick.plant.out"), tmp("tick.plant.log"));
  // From step 250 on, 30 steps without a GPS fix: the samples of steps 251..280 (a fault from
  // step s acts on the step s -> s + 1). The injection is taken well before (2.5 s).
  test::Child inj({bin("marc"), "inject", "sensor_dropout", "gps", "--at", "250", "--duration", "0.3", "--dds",
                   "fastdds", "--domain", d},
                  tmp("tick.inj.out"), tmp("tick.inj.err"));
  ASSERT_EQ(inj.wait(30s), 0) << slurp(tmp("tick.inj.err"));
  std::map<std::uint64_t, sensors::PlantTick> ticks;
  std::map<std::uint64_t, std::array<std::optional<double>, 6>> samples;  // enc 1-4, gps x, ins heading
  const auto end = Clock::now() + 30s;
  while (Clock::now() < end && !ticks.count(499)) {
    sensors::PlantTick t;
    while (tick_r.take(t)) ticks[t.stamp().step()] = t;
    sensors::EncoderSample e;
    while (enc_r.take(e)) samples[e.stamp().step()][e.wheel() - 1u] = e.omega();
    sensors::GpsSample g;
    while (gps_r.take(g)) samples[g.stamp().step()][4] = g.position()[0];
    sensors::InsSample i;
    while (ins_r.take(i)) samples[i.stamp().step()][5] = i.heading();
    w.wait_for(20ms);
  }
  EXPECT_EQ(plant.wait(20s), 0) << slurp(tmp("tick.plant.log"));
  int compared = 0, lost = 0, readings = 0, gps_off = 0;
  for (const auto& [n, t] : ticks) {
    if (n < 1 || n >= 500) continue;
    ++compared;
    const auto& s = samples[n];
    for (std::size_t k = 0; k < 6; ++k) {
      const bool bit = (t.samples_mask() >> k) & 1u;
      const double reading = k < 4 ? t.enc_omega()[k] : k == 4 ? t.gps_position()[0] : t.ins_heading();
      if (s[k]) {  // a sample was written: the tick names it and carries its value
        EXPECT_TRUE(bit) << "step " << n << " module " << k;
        EXPECT_EQ(reading, *s[k]) << "step " << n << " module " << k;
        ++readings;
      } else if (bit) {
        ++lost;  // best effort (the realtime streams): the sample was lost on the way
      } else {
        EXPECT_EQ(reading, 0.0) << "step " << n << " module " << k << ": not sampled, and not 0";
      }
    }
    const bool dropped = n > 250 && n <= 280;
    EXPECT_EQ(((t.samples_mask() >> 4) & 1u) == 0, dropped) << "step " << n << " mask " << int(t.samples_mask());
    if (!((t.samples_mask() >> 4) & 1u)) ++gps_off;
  }
  std::printf("[tick] %d steps compared: %d readings equal to their samples, %d samples lost, GPS off at %d\n",
              compared, readings, lost, gps_off);
  EXPECT_GE(compared, 400);  // from the match on (the plant steps at once), best effort
  EXPECT_LE(lost, compared * 6 / 20);
  EXPECT_GE(gps_off, 25);
}

TEST(PlantRealtime, WatchdogZeroesALostControllerAndReleasesItWhenBack) {
  const Mix m{"rt", Vendor::kCycloneDds, Vendor::kCycloneDds, Vendor::kCycloneDds, Vendor::kCycloneDds, 211};
  TickWatch watch(Vendor::kCycloneDds, m.domain, service::ClockMode::kRealtime);
  test::Child plant({bin("marc-plant"), "--domain", std::to_string(m.domain), "--clock", "realtime"},
                    tmp("rt.plant.out"), tmp("rt.plant.log"));
  // No controller yet: every wheel is zeroed by the watchdog.
  auto t = watch.until([](const sensors::PlantTick& k) { return k.stamp().step() > 5; }, 10s);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->watchdog_mask(), 0xf);
  EXPECT_EQ(t->clock(), 0);
  Stages stages(m, "realtime", {"--goal", "10", "0"}, "rt");
  t = watch.until([](const sensors::PlantTick& k) { return k.watchdog_mask() == 0; }, 15s);
  ASSERT_TRUE(t) << "the commands never reached the plant";
  // The rover is driven: commands are not zero.
  t = watch.until([](const sensors::PlantTick& k) { return std::abs(k.command()[0]) > 0.01; }, 5s);
  ASSERT_TRUE(t);
  // kill -9 the controller: within the watchdog (30 ms) + a period or two every wheel is zeroed.
  const auto killed_at = Clock::now();
  stages.fbl->signal(SIGKILL);
  EXPECT_EQ(stages.fbl->wait(5s), 128 + SIGKILL);
  t = watch.until([](const sensors::PlantTick& k) { return k.watchdog_mask() == 0xf; }, 5s);
  ASSERT_TRUE(t);
  const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - killed_at).count();
  EXPECT_LT(ms, 200) << "watchdog took " << ms << " ms";
  std::printf("watchdog zeroed all wheels %lld ms after kill -9 of the controller\n", static_cast<long long>(ms));
  EXPECT_EQ(t->command()[0], 0.0);
  // Restarted, it takes over again.
  stages.start_fbl(m, "realtime", "rt2");
  t = watch.until([](const sensors::PlantTick& k) { return k.watchdog_mask() == 0; }, 15s);
  EXPECT_TRUE(t) << "the restarted controller's commands never reached the plant";
  stages.stop();
  plant.signal(SIGTERM);
  EXPECT_EQ(plant.wait(10s), 0);
}

TEST(PlantLockstep, StepsOnAfterTheTimeoutAndRecoversWhenTheControllerIsBack) {
  const Mix m{"ls", Vendor::kFastDds, Vendor::kCycloneDds, Vendor::kCycloneDds, Vendor::kFastDds, 212};
  TickWatch watch(Vendor::kCycloneDds, m.domain, service::ClockMode::kLockstep);
  Stages stages(m, "lockstep", {"--goal", "35", "35"}, "ls");
  test::Child plant({bin("marc-plant"), "--dds", "fastdds", "--domain", std::to_string(m.domain), "--clock", "lockstep",
                     "--lockstep-timeout-ms", "100", "--max-steps", "100000"},
                    tmp("ls.plant.out"), tmp("ls.plant.log"));
  auto t = watch.until([](const sensors::PlantTick& k) { return k.stamp().step() >= 200; }, 60s);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->watchdog_mask(), 0);
  stages.fbl->signal(SIGKILL);
  EXPECT_EQ(stages.fbl->wait(5s), 128 + SIGKILL);
  // Without the controller each step waits the timeout (100 ms), then goes on with zero commands.
  t = watch.until([](const sensors::PlantTick& k) { return k.watchdog_mask() == 0xf; }, 10s);
  ASSERT_TRUE(t);
  const auto zero_step = t->stamp().step();
  const auto t0 = Clock::now();
  t = watch.until([&](const sensors::PlantTick& k) { return k.stamp().step() >= zero_step + 5; }, 10s);
  ASSERT_TRUE(t);
  const double per_step_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / 5.0;
  EXPECT_GT(per_step_ms, 60.0);
  EXPECT_EQ(t->watchdog_mask(), 0xf);
  EXPECT_EQ(t->command()[1], 0.0);
  stages.start_fbl(m, "lockstep", "ls2");
  t = watch.until([](const sensors::PlantTick& k) { return k.watchdog_mask() == 0; }, 20s);
  ASSERT_TRUE(t) << "the restarted controller's commands never reached the plant";
  const auto back = t->stamp().step();
  t = watch.until([&](const sensors::PlantTick& k) { return k.stamp().step() >= back + 200; }, 20s);
  ASSERT_TRUE(t);
  EXPECT_EQ(t->watchdog_mask(), 0) << "lockstep did not settle back to full speed";
  plant.signal(SIGTERM);
  EXPECT_EQ(plant.wait(10s), 0);
  stages.stop();
}

TEST(MarcInject, AFaultReachesThePlantAndABadOneIsRefusedWithTheValidNames) {
  const int domain = 145;
  const std::string d = std::to_string(domain);
  // Refused before anything is sent: unknown kind, unknown target, gain out of [0, 1].
  {
    test::Child c({bin("marc"), "inject", "sensor_of", "enc1", "--domain", d}, "", tmp("inj.bad1.err"));
    EXPECT_EQ(c.wait(10s), 2);
    const auto err = slurp(tmp("inj.bad1.err"));
    EXPECT_NE(err.find("unknown fault kind 'sensor_of'"), std::string::npos) << err;
    EXPECT_NE(err.find("sensor_off | sensor_stuck"), std::string::npos) << err;
  }
  {
    test::Child c({bin("marc"), "inject", "motor_off", "wheel9", "--domain", d}, "", tmp("inj.bad2.err"));
    EXPECT_EQ(c.wait(10s), 2);
    EXPECT_NE(slurp(tmp("inj.bad2.err")).find("motor1 | motor2"), std::string::npos);
  }
  {
    test::Child c({bin("marc"), "inject", "motor_gain", "motor2", "--magnitude", "1.5", "--domain", d}, "",
                  tmp("inj.bad3.err"));
    EXPECT_EQ(c.wait(10s), 2);
    EXPECT_NE(slurp(tmp("inj.bad3.err")).find("[0, 1]"), std::string::npos) << slurp(tmp("inj.bad3.err"));
    // named as the CLI names it
    EXPECT_NE(slurp(tmp("inj.bad3.err")).find("fault 'motor_gain' on 'motor2'"), std::string::npos)
        << slurp(tmp("inj.bad3.err"));
  }
  {  // a negative duration: a message that says what is expected (not CLI11's range up to DBL_MAX)
    test::Child c({bin("marc"), "inject", "sensor_off", "enc1", "--duration", "-1", "--domain", d}, "",
                  tmp("inj.bad7.err"));
    EXPECT_EQ(c.wait(10s), 2);
    const auto err = slurp(tmp("inj.bad7.err"));
    EXPECT_NE(err.find("--duration: seconds, > 0 (0: permanent), at most 1e+06; got -1"), std::string::npos) << err;
    EXPECT_EQ(err.find("308"), std::string::npos) << err;
  }
  {
    test::Child c({bin("marc"), "inject", "sensor_off", "motor1", "--domain", d}, "", tmp("inj.bad4.err"));
    EXPECT_EQ(c.wait(10s), 2);
  }
  // A start by step and by time together; a negative or NaN time.
  {
    test::Child c({bin("marc"), "inject", "sensor_off", "enc1", "--at", "500", "--at-time", "5", "--domain", d}, "",
                  tmp("inj.bad5.err"));
    EXPECT_EQ(c.wait(10s), 2);
    const auto err = slurp(tmp("inj.bad5.err"));
    EXPECT_NE(err.find("--at STEP and --at-time S are exclusive"), std::string::npos) << err;
  }
  for (const char* t : {"-1", "nan"}) {
    test::Child c({bin("marc"), "inject", "sensor_off", "enc1", "--at-time", t, "--domain", d}, "",
                  tmp("inj.bad6.err"));
    EXPECT_EQ(c.wait(10s), 2) << t;
    const auto err = slurp(tmp("inj.bad6.err"));
    EXPECT_NE(err.find("--at-time: seconds of sim time, finite, >= 0 and <= 1e+06; got " + std::string(t)),
              std::string::npos)
        << err;
  }
  // A good one: encoder 1 off from now: the ground truth marks it, the encoder then reads 0.
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  auto part = bus::make_participant({Vendor::kCycloneDds, domain, "test"}, qos);
  bus::Waker w;
  bus::Reader<sensors::GroundTruth> truth(*part, std::string(topics::kGroundTruth.name), {&w, {}});
  bus::Reader<sensors::EncoderSample> enc(*part, std::string(topics::kEncoder.name), {&w, {}});
  test::Child plant({bin("marc-plant"), "--dds", "fastdds", "--domain", d}, tmp("inj.plant.out"), tmp("inj.plant.log"));
  test::Child inj({bin("marc"), "inject", "sensor_off", "enc1", "--domain", d}, tmp("inj.out"), tmp("inj.err"));
  ASSERT_EQ(inj.wait(30s), 0) << slurp(tmp("inj.err"));
  const auto end = Clock::now() + 10s;
  bool marked = false;
  int zero_reads_after = 0;
  while (Clock::now() < end && zero_reads_after < 5) {
    sensors::GroundTruth t;
    while (truth.take(t)) marked = marked || (t.active_faults() & (1u << 1));  // FAULT_SENSOR_OFF
    sensors::EncoderSample e;
    while (enc.take(e)) {
      if (marked && e.wheel() == 1 && e.omega() == 0.0) ++zero_reads_after;
    }
    w.wait_for(50ms);
  }
  EXPECT_TRUE(marked);
  EXPECT_GE(zero_reads_after, 5);

  // By time: a GPS bias (0: harmless) at t = (whole seconds now + 3.005) s starts at the first
  // step whose sim time is >= t: 100 (whole seconds + 3) + 1. The ground truth marks it
  // (FAULT_SENSOR_BIAS bit) from that step on and not before.
  double now_s = -1;
  for (int i = 0; i < 100 && now_s < 0; ++i) {
    sensors::GroundTruth t;
    while (truth.take(t)) now_s = t.stamp().sim_time();
    w.wait_for(50ms);
  }
  ASSERT_GE(now_s, 0.0);
  const double whole = std::floor(now_s);
  const double at_time = whole + 3.005;
  const auto expect_step = static_cast<std::uint64_t>(std::llround(whole * 100)) + 301;
  char at_arg[32];
  std::snprintf(at_arg, sizeof at_arg, "%.3f", at_time);
  test::Child by_time({bin("marc"), "inject", "sensor_bias", "gps", "--at-time", at_arg, "--domain", d},
                      tmp("inj.time.out"), tmp("inj.time.err"));
  ASSERT_EQ(by_time.wait(30s), 0) << slurp(tmp("inj.time.err"));
  const auto out = slurp(tmp("inj.time.out"));
  EXPECT_NE(
      out.find("sensor_bias on gps at t = " + std::string(at_arg) + " s (step " + std::to_string(expect_step) + ")"),
      std::string::npos)
      << out;
  EXPECT_NE(out.find("applied by the plant at step"), std::string::npos) << out;
  EXPECT_NE(out.find("sensor_bias on gps from step " + std::to_string(expect_step) + " (t >= " + at_arg),
            std::string::npos)
      << out;
  std::uint64_t last_unmarked = 0, first_marked = 0;
  const auto end_time = Clock::now() + 15s;
  while (Clock::now() < end_time && first_marked == 0) {
    sensors::GroundTruth t;
    while (truth.take(t)) {
      const bool bias = (t.active_faults() & (1u << 3)) != 0;  // plant kSensorBias (2) + 1
      if (!bias) last_unmarked = std::max<std::uint64_t>(last_unmarked, t.stamp().step());
      if (bias && first_marked == 0) first_marked = t.stamp().step();
    }
    w.wait_for(20ms);
  }
  EXPECT_LT(last_unmarked, expect_step);
  EXPECT_GE(first_marked, expect_step);
  EXPECT_LT(first_marked, expect_step + 10) << "the first marked ground truth is far after the fault's step";
  EXPECT_GT(last_unmarked + 50, expect_step) << "too few samples before the fault to show it started late";
  plant.signal(SIGTERM);
  EXPECT_EQ(plant.wait(10s), 0);
  EXPECT_NE(slurp(tmp("inj.plant.log")).find("fault sensor_off on enc1"), std::string::npos)
      << slurp(tmp("inj.plant.log"));
}

// The plant answers each injection by id; a refused one makes `marc inject` exit 3 with the
// plant's reason, and the next good one exits 0 (the refusal does not stick). The schedule holds
// 32 pending or active faults: here 32 injections with a 15 s window fill it, the CLI's 33rd is
// refused, and once the window has passed (the faults ended) the CLI's next one is applied.
TEST(MarcInject, ARefusalByThePlantExitsNonZeroWithItsReasonAndTheNextGoodOneSucceeds) {
  const int domain = 210;
  const std::string d = std::to_string(domain);
  auto qos = std::make_shared<bus::QosFile>(bus::QosFile::load(bus::QosFile::default_path()));
  // The operator's role: the plant takes injections from it only (docs/bus.md, "Who may write").
  bus::ParticipantConfig pc{Vendor::kCycloneDds, domain, "test"};
  pc.role = std::string(bus::kOperatorRole);
  auto part = bus::make_participant(pc, qos);
  bus::Waker w;
  bus::Reader<mission::FaultResult> results(*part, std::string(topics::kFaultResult.name), {&w, {}});
  bus::Writer<mission::FaultInjection> inj(*part, std::string(topics::kFaultInjection.name));
  TickWatch watch(Vendor::kCycloneDds, domain, service::ClockMode::kRealtime);
  test::Child plant({bin("marc-plant"), "--dds", "fastdds", "--domain", d}, tmp("full.plant.out"),
                    tmp("full.plant.log"));
  ASSERT_TRUE(watch.until([](const sensors::PlantTick& k) { return k.stamp().step() > 5; }, 15s));
  const auto end_match = Clock::now() + 10s;
  while (inj.matched_count() < 1 && Clock::now() < end_match) w.wait_for(50ms);
  ASSERT_GE(inj.matched_count(), 1);
  // 32 faults in a burst (GPS bias 0: harmless), active for 30 s from the plant's step now. (From
  // step 1 they once ran out under ctest -j2 before the 33rd injection below arrived, and then
  // accepting it was right.)
  const auto now = watch.until([](const sensors::PlantTick&) { return true; }, 5s);
  ASSERT_TRUE(now);
  const std::uint64_t first = now->stamp().step() + 10;
  constexpr int kWindowSteps = 3000;
  for (std::uint32_t i = 0; i < 32; ++i) {
    mission::FaultInjection f;
    f.id(1000 + i);
    f.kind(mission::FaultKind::FAULT_SENSOR_BIAS);
    f.target(mission::FaultTarget::TARGET_GPS);
    f.start_step(first);
    f.duration(kWindowSteps * plant::kTs);
    ASSERT_TRUE(inj.write(f));
  }
  // Every one is answered by its own id, applied.
  std::vector<int> answered(32, 0);
  int applied = 0, seen = 0;
  const auto end = Clock::now() + 20s;
  while (seen < 32 && Clock::now() < end) {
    mission::FaultResult r;
    while (results.take(r)) {
      if (r.id() < 1000 || r.id() >= 1032) continue;
      ++seen;
      ++answered[r.id() - 1000];
      if (r.outcome() == mission::FaultOutcome::OUTCOME_APPLIED) ++applied;
      EXPECT_EQ(r.start_step(), first);
    }
    w.wait_for(50ms);
  }
  ASSERT_EQ(seen, 32) << slurp(tmp("full.plant.log"));
  EXPECT_EQ(applied, 32);
  for (int i = 0; i < 32; ++i) EXPECT_EQ(answered[static_cast<std::size_t>(i)], 1) << "injection " << 1000 + i;

  // The 33rd, from the CLI, while the 32 are active: refused, exit 3, the plant's reason on stderr.
  {
    test::Child c({bin("marc"), "inject", "sensor_off", "enc1", "--domain", d, "--wait", "20"}, tmp("full.33.out"),
                  tmp("full.33.err"));
    EXPECT_EQ(c.wait(30s), 3) << slurp(tmp("full.33.err"));
    const auto err = slurp(tmp("full.33.err"));
    EXPECT_NE(err.find("refused by the plant"), std::string::npos) << err;
    EXPECT_NE(err.find("fault schedule full: 32 faults pending or active"), std::string::npos) << err;
    EXPECT_EQ(slurp(tmp("full.33.out")).find("applied"), std::string::npos);
  }
  // After the window the 32 have ended; the next injection is applied (exit 0).
  ASSERT_TRUE(watch.until([&](const sensors::PlantTick& k) { return k.stamp().step() > first + kWindowSteps; }, 60s));
  {
    test::Child c({bin("marc"), "inject", "sensor_off", "enc1", "--domain", d, "--wait", "20"}, tmp("full.34.out"),
                  tmp("full.34.err"));
    EXPECT_EQ(c.wait(30s), 0) << slurp(tmp("full.34.err"));
    const auto out = slurp(tmp("full.34.out"));
    EXPECT_NE(out.find("inject: applied by the plant"), std::string::npos) << out;
    EXPECT_NE(out.find("sensor_off on enc1"), std::string::npos) << out;
  }
  plant.signal(SIGTERM);
  EXPECT_EQ(plant.wait(10s), 0);
  const auto log = slurp(tmp("full.plant.log"));
  EXPECT_NE(log.find("faults injected 33 refused 1"), std::string::npos) << log;
}

}  // namespace
