#include "marc/brains/monitor.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>

#include "marc/brains/synthetic.hpp"
#include "support/alloc_counter.hpp"

namespace marc::brains {
namespace {

// Runs `windows` fault-free windows; returns the number of windows with any alarm.
int count_alarms(Monitor& m, SyntheticSensors& s, int windows) {
  int alarms = 0;
  for (int w = 0; w < windows; ++w) {
    for (std::size_t i = 0; i < kMonitorWindow; ++i) {
      if (m.push(s.next()) && !m.last().all_default()) ++alarms;
    }
  }
  return alarms;
}

TEST(Monitor, FaultFreeRunsRaiseNoAlarm) {
  int total = 0;
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Monitor m;
    SyntheticSensors s(seed);
    const int alarms = count_alarms(m, s, 100);  // 64 s of driving
    EXPECT_EQ(alarms, 0) << "seed " << seed;
    total += alarms;
    EXPECT_EQ(m.windows_analysed(), 100u);
    for (std::size_t n = 0; n < kNumMonitorNetworks; ++n) {
      EXPECT_EQ(m.network(static_cast<MonitorNetwork>(n)).num_categories(), 1u) << seed;
    }
  }
  EXPECT_EQ(total, 0);
}

// A sensor that switches off (reads 0) is flagged in the window that contains the switch
// or the next one; the other networks stay at 1.
struct DeadSensorCase {
  const char* name;
  int encoder;  // -1: none
  bool gps;
  bool ins;
  MonitorNetwork expected;
};

class DeadSensor : public ::testing::TestWithParam<DeadSensorCase> {};

TEST_P(DeadSensor, FlaggedWithinOneWindow) {
  const auto& c = GetParam();
  for (std::uint64_t seed = 1; seed <= 8; ++seed) {
    Monitor m;
    SyntheticSensors s(100 + seed);
    ASSERT_EQ(count_alarms(m, s, 8), 0);
    const std::size_t offset = 5 + 7 * seed;  // switch-off inside the window
    for (std::size_t i = 0; i < offset; ++i) ASSERT_FALSE(m.push(s.next()));
    s.dead_encoder = c.encoder;
    s.dead_gps = c.gps;
    s.dead_ins = c.ins;
    bool flagged = false;
    for (int w = 0; w < 2 && !flagged; ++w) {
      for (std::size_t i = 0; i < kMonitorWindow; ++i) {
        if (m.push(s.next())) {
          const FaultVector& f = m.last();
          flagged = f[c.expected] != 1;
          for (std::size_t n = 0; n < 6; ++n) {
            if (static_cast<MonitorNetwork>(n) != c.expected) {
              EXPECT_EQ(f.f[n], 1) << n;
            }
          }
          break;
        }
      }
    }
    EXPECT_TRUE(flagged) << c.name << " seed " << seed;
    // stays flagged while the sensor reads a constant (the liveliness feature is 0)
    for (std::size_t i = 0; i < 2 * kMonitorWindow; ++i) {
      if (m.push(s.next())) {
        EXPECT_NE(m.last()[c.expected], 1) << c.name;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Sensors, DeadSensor,
                         ::testing::Values(DeadSensorCase{"enc1", 0, false, false, MonitorNetwork::kEnc1},
                                           DeadSensorCase{"enc2", 1, false, false, MonitorNetwork::kEnc2},
                                           DeadSensorCase{"enc3", 2, false, false, MonitorNetwork::kEnc3},
                                           DeadSensorCase{"enc4", 3, false, false, MonitorNetwork::kEnc4},
                                           DeadSensorCase{"gps", -1, true, false, MonitorNetwork::kGps},
                                           DeadSensorCase{"ins", -1, false, true, MonitorNetwork::kIns}),
                         [](const auto& param_info) { return std::string(param_info.param.name); });

TEST(Monitor, UnmodelledFaultFlagged) {
  Monitor m;
  SyntheticSensors s(42);
  ASSERT_EQ(count_alarms(m, s, 10), 0);
  // tracking errors 0.05 -> 2 m/s rms (MSE 4): the plant-tuned mse_ref_v = 0.5 accepts the
  // 0.6 m/s rms of a fault-free start transient, a no-torque side gives MSE 1.7 .. 35.
  s.tracking_gain = 40.0;
  bool flagged = false;
  for (std::size_t i = 0; i < 2 * kMonitorWindow; ++i) {
    if (m.push(s.next()) && m.last()[MonitorNetwork::kUnc] != 1) flagged = true;
  }
  EXPECT_TRUE(flagged);
}

// Pushes one window; returns the fault vector.
FaultVector push_window(Monitor& m, SyntheticSensors& s) {
  for (std::size_t i = 0; i < kMonitorWindow; ++i) {
    if (m.push(s.next())) return m.last();
  }
  ADD_FAILURE() << "window not analysed";
  return {};
}

// A dead encoder corrupts the estimate, so the tracking errors grow with it (here: x40 in the
// same window). Until the estimator excludes the encoder the unmodelled network is isolated: it
// neither reports (f_unc = 1) nor learns (its weights stay as they were). After
// on_reconfigured() the window containing the change is still isolated, the next one is
// evaluated: the tracking errors, still x40, are flagged.
TEST(Monitor, SensorFaultIsolatesTheUnmodelledNetworkUntilReconfigured) {
  for (std::uint64_t seed = 1; seed <= 4; ++seed) {
    Monitor m;
    SyntheticSensors s(20 + seed);
    ASSERT_EQ(count_alarms(m, s, 8), 0);
    const FuzzyArtSnapshot before = m.network(MonitorNetwork::kUnc).snapshot();
    s.dead_encoder = 1;
    s.tracking_gain = 40.0;
    int flagged = 0;
    for (int w = 0; w < 4; ++w) {
      const FaultVector f = push_window(m, s);
      if (f[MonitorNetwork::kEnc2] == 1) {
        EXPECT_EQ(w, 0) << "dead encoder not flagged by the second window, seed " << seed;
        continue;
      }
      ++flagged;
      EXPECT_TRUE(m.last_isolated()) << seed;
      EXPECT_EQ(f[MonitorNetwork::kUnc], 1) << "seed " << seed << " window " << w;
    }
    EXPECT_GE(flagged, 3);
    const FuzzyArtSnapshot during = m.network(MonitorNetwork::kUnc).snapshot();
    EXPECT_EQ(during.num_categories, before.num_categories);
    EXPECT_EQ(during.weights, before.weights) << "the unmodelled network learned a sensor fault";

    // The estimator drops encoder 2 mid-window: that window is still isolated, the next not.
    for (int i = 0; i < 10; ++i) ASSERT_FALSE(m.push(s.next()));
    m.on_reconfigured(0b10);
    EXPECT_EQ(m.excluded_mask(), 0b10);
    FaultVector f = push_window(m, s);
    EXPECT_TRUE(m.last_isolated());
    EXPECT_EQ(f[MonitorNetwork::kUnc], 1);
    f = push_window(m, s);
    EXPECT_FALSE(m.last_isolated()) << seed;
    EXPECT_NE(f[MonitorNetwork::kEnc2], 1) << "dead encoder back to 1";
    EXPECT_NE(f[MonitorNetwork::kUnc], 1) << "x40 tracking errors not flagged, seed " << seed;
  }
}

TEST(Monitor, ReconfigurationNoticeIsIdempotent) {
  Monitor m;
  SyntheticSensors s(7);
  m.on_reconfigured(0);     // the configuration it already has
  m.on_reconfigured(0xC0);  // bits above the 6 sensor modules are ignored
  EXPECT_EQ(m.excluded_mask(), 0);
  (void)push_window(m, s);
  EXPECT_FALSE(m.last_isolated());
  m.on_reconfigured(0b100000);  // INS excluded at a window boundary: the next window
  EXPECT_EQ(m.excluded_mask(), 0b100000);
  (void)push_window(m, s);
  EXPECT_TRUE(m.last_isolated());
  EXPECT_EQ(m.last()[MonitorNetwork::kUnc], 1);
  m.on_reconfigured(0b100000);  // re-sent (e.g. a republished SystemConfig): no change
  EXPECT_EQ(count_alarms(m, s, 3), 0);
  EXPECT_FALSE(m.last_isolated());
}

TEST(Monitor, DisabledDropsSamples) {
  Monitor m;
  SyntheticSensors s(5);
  m.set_enabled(false);
  for (int i = 0; i < 200; ++i) EXPECT_FALSE(m.push(s.next()));
  EXPECT_EQ(m.windows_analysed(), 0u);
  m.set_enabled(true);
  EXPECT_EQ(count_alarms(m, s, 3), 0);
  EXPECT_EQ(m.windows_analysed(), 3u);
}

TEST(Monitor, SnapshotRestoreReproducesClassification) {
  Monitor a;
  SyntheticSensors s(9);
  (void)count_alarms(a, s, 5);
  Monitor b;
  b.restore(a.snapshot());
  s.dead_encoder = 2;
  for (std::size_t i = 0; i < 2 * kMonitorWindow; ++i) {
    const MonitorSample x = s.next();
    const bool da = a.push(x);
    const bool db = b.push(x);
    ASSERT_EQ(da, db);
    if (da) {
      EXPECT_EQ(a.last().f, b.last().f);
    }
  }
}

void expect_same_snapshot(const Monitor::Snapshot& x, const Monitor::Snapshot& y) {
  EXPECT_EQ(x.calibrated, y.calibrated);
  EXPECT_EQ(x.sigma_ref, y.sigma_ref);
  for (std::size_t i = 0; i < kNumMonitorNetworks; ++i) {
    SCOPED_TRACE("network " + std::to_string(i));
    const FuzzyArtSnapshot& a = x.nets[i];
    const FuzzyArtSnapshot& b = y.nets[i];
    EXPECT_EQ(a.params.num_features, b.params.num_features);
    EXPECT_EQ(a.params.alpha, b.params.alpha);
    EXPECT_EQ(a.params.rho, b.params.rho);
    EXPECT_EQ(a.params.beta, b.params.beta);
    EXPECT_EQ(a.params.max_categories, b.params.max_categories);
    EXPECT_EQ(a.num_categories, b.num_categories);
    EXPECT_EQ(a.weights, b.weights);  // exact: the file writes doubles round-trip
  }
}

// Feeds one window to both monitors; expects the same fault vector and inputs. Returns it.
FaultVector same_window(Monitor& a, Monitor& b, SyntheticSensors& s) {
  for (std::size_t i = 0; i < kMonitorWindow; ++i) {
    const MonitorSample x = s.next();
    const bool da = a.push(x);
    const bool db = b.push(x);
    EXPECT_EQ(da, db) << "sample " << i;
    EXPECT_EQ(da, i + 1 == kMonitorWindow) << "sample " << i;
  }
  EXPECT_EQ(a.last().f, b.last().f);
  for (std::size_t n = 0; n < kNumMonitorNetworks; ++n) {
    const auto ia = a.last_input(static_cast<MonitorNetwork>(n));
    const auto ib = b.last_input(static_cast<MonitorNetwork>(n));
    EXPECT_TRUE(std::equal(ia.begin(), ia.end(), ib.begin(), ib.end())) << "network " << n;
  }
  return a.last();
}

std::string snapshot_file(const std::string& name) {
  return (std::filesystem::temp_directory_path() /
          ("marc_monitor_" + name + "_" + std::to_string(::getpid()) + ".json"))
      .string();
}

TEST(Monitor, SaveLoadFileReproducesClassification) {
  Monitor a;
  SyntheticSensors s(21);
  ASSERT_EQ(count_alarms(a, s, 6), 0);
  const std::string file = snapshot_file("saveload");
  std::string why;
  ASSERT_TRUE(Monitor::save(a.snapshot(), file, &why)) << why;
  EXPECT_FALSE(std::filesystem::exists(file + ".tmp"));
  Monitor b;  // fresh: uncalibrated, no categories
  ASSERT_EQ(b.network(MonitorNetwork::kEnc1).num_categories(), 0u);
  b.restore(Monitor::load(file));
  expect_same_snapshot(b.snapshot(), a.snapshot());
  // The next windows: fault-free, then encoder 3 dead (it must be flagged, so the comparison
  // covers a fault vector other than all 1).
  for (int w = 0; w < 3; ++w) EXPECT_TRUE(same_window(a, b, s).all_default()) << "window " << w;
  s.dead_encoder = 2;
  bool flagged = false;
  for (int w = 0; w < 3; ++w) flagged = same_window(a, b, s)[MonitorNetwork::kEnc3] != 1 || flagged;
  EXPECT_TRUE(flagged);
  expect_same_snapshot(b.snapshot(), a.snapshot());
  std::filesystem::remove(file);
}

// The service's record of the last published fault vector rides in the file (a restarted
// monitor re-publishes it); the networks' snapshot has none of its own.
TEST(Monitor, TheLastPublishedFaultVectorRoundTripsThroughTheFile) {
  Monitor a;
  SyntheticSensors s(24);
  (void)count_alarms(a, s, 3);
  Monitor::Snapshot snap = a.snapshot();
  EXPECT_FALSE(snap.last_published.has_value());
  const std::string file = snapshot_file("last");
  ASSERT_TRUE(Monitor::save(snap, file));
  EXPECT_FALSE(Monitor::load(file).last_published.has_value());  // a file without one
  FaultVector v;
  v.window_index = 4242;
  v.f = {2, 1, 1, 1, 1, kNoCategory, 3};
  snap.last_published = v;
  ASSERT_TRUE(Monitor::save(snap, file));
  const Monitor::Snapshot back = Monitor::load(file);
  ASSERT_TRUE(back.last_published.has_value());
  EXPECT_EQ(back.last_published->window_index, 4242u);
  EXPECT_EQ(back.last_published->f, v.f);
  expect_same_snapshot(back, snap);
  std::filesystem::remove(file);
}

// The false f_unc of the Fast DDS 20 % loss soak (docs/fault-tolerance.md, 2026-12-18), pinned
// in the three readings of the unmodelled network, with exact inputs. Every window it learned had
// large speed errors (e_v = +-2 m/s: MSE 4, a_v = 4/4.5 = 0.889; mse_ref_v 0.5); then a calm one
// (+-0.05 m/s: a_v = 0.005):
//   thesis (calmer_is_default off): the calm window is a new category;
//   default (calmer_is_default): it is default, and the default box is not changed by it;
//   unmodelled_from_zero: the calm window is default, the large errors of the start are new.
// A turn-rate error on top (e_omega +-5 rad/s: a_omega = 25/30 = 0.833), beyond what the default
// box can take, is new in all three.
TEST(Monitor, ACalmWindowAfterLargeErrorsIsDefaultUnlessReadAsInTheThesis) {
  const MonitorConfig shipped;
  EXPECT_TRUE(shipped.calmer_is_default);
  EXPECT_FALSE(shipped.unmodelled_from_zero);
  MonitorConfig thesis_cfg, zero_cfg;
  thesis_cfg.calmer_is_default = false;
  zero_cfg.unmodelled_from_zero = true;
  Monitor thesis(thesis_cfg), calmer, zero(zero_cfg);
  Monitor* const all[3] = {&thesis, &calmer, &zero};
  SyntheticSensors src[3] = {SyntheticSensors(31), SyntheticSensors(31), SyntheticSensors(31)};
  // One window of the given errors into each monitor: its f_unc per reading.
  const auto window = [&](double ev, double ew) {
    std::array<int, 3> f_unc{0, 0, 0};
    for (std::size_t i = 0; i < kMonitorWindow; ++i) {
      for (int k = 0; k < 3; ++k) {
        MonitorSample x = src[k].next();
        x.e_v = i % 2 == 0 ? ev : -ev;
        x.e_omega = i % 2 == 0 ? ew : -ew;
        if (all[k]->push(x)) f_unc[k] = all[k]->last()[MonitorNetwork::kUnc];
      }
    }
    return f_unc;
  };
  for (int w = 0; w < 2; ++w) {
    const auto large = window(2.0, 0.0);
    EXPECT_EQ(large[0], 1) << "thesis: the first windows make the default mode";
    EXPECT_EQ(large[1], 1) << "calmer is default: the first windows make the default mode";
    EXPECT_NE(large[2], 1) << "from zero: a_v 0.889 is beyond the bound 0.8";
  }
  EXPECT_NEAR(calmer.last_input(MonitorNetwork::kUnc)[0], 4.0 / 4.5, 1e-9);
  const auto box_before = calmer.snapshot().nets[6].weights;
  const auto calm = window(0.05, 0.0);
  EXPECT_NE(calm[0], 1) << "thesis: less error than learned is new";
  EXPECT_EQ(calm[1], 1) << "calmer is default";
  EXPECT_EQ(calm[2], 1) << "from zero: a calm window is default";
  EXPECT_NEAR(calmer.last_input(MonitorNetwork::kUnc)[0], 0.0025 / 0.5025, 1e-9);
  EXPECT_EQ(calmer.snapshot().nets[6].weights, box_before) << "the calm window was learned";
  const auto turning = window(2.0, 5.0);
  EXPECT_NE(turning[0], 1) << "thesis";
  EXPECT_NE(turning[1], 1) << "calmer is default: an error beyond the default box is still new";
  EXPECT_NE(turning[2], 1) << "from zero";
  EXPECT_NEAR(calmer.last_input(MonitorNetwork::kUnc)[1], 25.0 / 30.0, 1e-9);
}

// The false f_unc at the goal of the Fast DDS 20 % loss soak (seed 2, session 10; the build of
// session 9 too), with its measured inputs: a default box of a_v 0.22 (the start) to 0.91 (the
// catch-up after the outage) at a_omega about 0.004-0.015, then the goal approach at a_v 0.0235,
// a_omega 0.0243. Being calmer in speed no longer counts against the window: the approach is
// default. A turn-rate error the box cannot take (a_omega 0.5) is still new.
TEST(Monitor, AGoalApproachCalmerInSpeedAndALittleAboveTheBoxInTurnRateIsDefault) {
  const MonitorConfig cfg;
  // The errors whose window gives (a_v, a_omega): a = mse / (mse + mse_ref), mse = e^2.
  const auto e_of = [](double a, double ref) { return std::sqrt(a * ref / (1.0 - a)); };
  const auto run = [&](double approach_omega) {
    Monitor m;
    SyntheticSensors src(7);
    int f_unc = 0;
    const auto window = [&](double a_v, double a_w) {
      const double ev = e_of(a_v, cfg.mse_ref_v), ew = e_of(a_w, cfg.mse_ref_omega);
      for (std::size_t i = 0; i < kMonitorWindow; ++i) {
        MonitorSample x = src.next();
        x.e_v = i % 2 == 0 ? ev : -ev;
        x.e_omega = i % 2 == 0 ? ew : -ew;
        if (m.push(x)) f_unc = m.last()[MonitorNetwork::kUnc];
      }
      return f_unc;
    };
    EXPECT_EQ(window(0.22, 0.0145), 1) << "the first window makes the default mode";
    EXPECT_EQ(window(0.91, 0.0042), 1) << "the catch-up after the outage: within the vigilance";
    EXPECT_NEAR(m.last_input(MonitorNetwork::kUnc)[0], 0.91, 1e-9);
    EXPECT_EQ(window(0.06, 0.0038), 1) << "calmer in both: default";
    return window(0.0235, approach_omega);
  };
  EXPECT_EQ(run(0.0243), 1) << "the goal approach: calmer in speed, a little above the box in turn rate";
  EXPECT_NE(run(0.5), 1) << "a turn-rate error beyond what the default box can take";
}

// Windows of a rover told to stand still and standing are no task: the unmodelled network does
// not make its default mode of them, nor of a window the goal arrived in (a few moving steps:
// the box they made was so small that the start after them was new). So the first window wholly
// in the task (errors of a start) is the default, as for a mission given at step 0. The same
// start was an alarm before (the monitor without the rule: `standstill_asked` false). A rover
// that moves while told to stand (a runaway motor) is not at rest and is still judged.
TEST(Monitor, WindowsAtRestBeforeTheGoalAreNoTaskAndDoNotMakeTheDefaultMode) {
  Monitor rule, without;
  SyntheticSensors src[2] = {SyntheticSensors(41), SyntheticSensors(41)};
  // One window: its first `standstill` steps ask standstill with the noise of rest, the others
  // have the errors (ev, ew).
  const auto window = [&](double ev, double ew, std::size_t standstill) {
    std::array<int, 2> f_unc{0, 0};
    for (std::size_t i = 0; i < kMonitorWindow; ++i) {
      const bool still = i < standstill;
      for (int k = 0; k < 2; ++k) {
        MonitorSample x = src[k].next();
        const double v = still ? 0.06 : ev, w = still ? 0.01 : ew;  // the estimate's noise at rest: vx rms 0.057 m/s
        x.e_v = i % 2 == 0 ? v : -v;
        x.e_omega = i % 2 == 0 ? w : -w;
        x.standstill_asked = k == 0 && still;
        Monitor& m = k == 0 ? rule : without;
        if (m.push(x)) f_unc[k] = m.last()[MonitorNetwork::kUnc];
      }
    }
    return f_unc;
  };
  for (int w = 0; w < 3; ++w) {
    const auto rest = window(0.0, 0.0, kMonitorWindow);
    EXPECT_EQ(rest[0], 1);
    EXPECT_TRUE(rule.last_without_task());
    EXPECT_EQ(rule.network(MonitorNetwork::kUnc).num_categories(), 0u) << "a window at rest was learned";
    EXPECT_EQ(rest[1], 1);
  }
  const auto arrival = window(0.1, 0.5, 48);  // the goal at step 49 of the window: turning on the spot
  EXPECT_EQ(arrival[0], 1);
  EXPECT_TRUE(rule.last_without_task());
  EXPECT_EQ(rule.network(MonitorNetwork::kUnc).num_categories(), 0u) << "the arrival window was learned";
  const auto start = window(1.2, 1.5, 0);  // the start transient, a = (0.742, 0.310)
  EXPECT_EQ(start[0], 1) << "the first window wholly in the task is the default mode";
  EXPECT_FALSE(rule.last_without_task());
  EXPECT_EQ(rule.network(MonitorNetwork::kUnc).num_categories(), 1u);
  EXPECT_NE(start[1], 1) << "without the rule the default mode was at rest and the start is new";
  // Once the default mode exists, a window the goal is reached in is judged (calmer: default).
  EXPECT_EQ(window(0.3, 0.1, 32)[0], 1);
  EXPECT_FALSE(rule.last_without_task());
  // A runaway: told to stand at every step, moving at 0.3 m/s (rms above kRestSpeedRms).
  std::array<int, 2> runaway{};
  {
    for (std::size_t i = 0; i < kMonitorWindow; ++i) {
      for (int k = 0; k < 2; ++k) {
        MonitorSample x = src[k].next();
        x.e_v = i % 2 == 0 ? 0.3 : -0.3;
        x.standstill_asked = k == 0;
        Monitor& m = k == 0 ? rule : without;
        if (m.push(x)) runaway[k] = m.last()[MonitorNetwork::kUnc];
      }
    }
  }
  EXPECT_FALSE(rule.last_without_task()) << "judged (f_unc " << runaway[0] << ")";
  EXPECT_NEAR(rule.last_input(MonitorNetwork::kUnc)[0], 0.09 / 0.59, 1e-12);
  // Told to stand with the noise of rest again: no task.
  (void)window(0.0, 0.0, kMonitorWindow);
  EXPECT_TRUE(rule.last_without_task());
}

TEST(Monitor, ABadSnapshotFileIsRefusedAndLeavesTheMonitorUnchanged) {
  Monitor trained;
  SyntheticSensors src(22);
  ASSERT_EQ(count_alarms(trained, src, 4), 0);
  const Monitor::Snapshot good = trained.snapshot();
  const std::string file = snapshot_file("bad");
  ASSERT_TRUE(Monitor::save(good, file));
  std::string text;
  {
    std::ifstream f(file);
    text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }
  ASSERT_GT(text.size(), 100u);

  // The monitor under test and a twin that sees the same samples and never loads anything.
  Monitor m, twin;
  SyntheticSensors s(23);
  (void)count_alarms(m, s, 2);
  SyntheticSensors s_twin(23);
  (void)count_alarms(twin, s_twin, 2);
  const Monitor::Snapshot before = m.snapshot();

  const auto write = [&](const std::string& content) {
    std::ofstream f(file, std::ios::trunc);
    f << content;
  };
  const auto refused = [&](const std::string& what_has) {
    try {
      m.restore(Monitor::load(file));
      ADD_FAILURE() << "accepted; expected an error with '" << what_has << "'";
    } catch (const std::exception& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(what_has), std::string::npos) << what;
    }
    expect_same_snapshot(m.snapshot(), before);
  };

  write(text.substr(0, text.size() / 2));  // truncated (a copy cut short)
  refused("monitor snapshot " + file + ": ");
  write(text.substr(0, text.size() - 1));  // only the closing brace missing
  refused("monitor snapshot " + file + ": ");
  write("");
  refused("monitor snapshot " + file + ": ");
  write("{\"format\": \"something-else\"}");
  refused("unknown format");
  std::string no_key = text;
  no_key.replace(no_key.find("\"sigma_ref\""), 11, "\"sigma_rex\"");
  write(no_key);
  refused("monitor snapshot " + file + ": ");

  Monitor::Snapshot bad = good;  // one weight short in the last network
  bad.nets[6].weights.pop_back();
  ASSERT_TRUE(Monitor::save(bad, file));
  refused("network 6: FuzzyArt::restore: snapshot sizes do not match the network");
  bad = good;  // a weight a FuzzyART network cannot hold
  bad.nets[3].weights[0] = 1.5;
  ASSERT_TRUE(Monitor::save(bad, file));
  refused("network 3: a weight is outside [0, 1]");
  bad = good;  // bad parameters
  bad.nets[2].params.rho = 1.5;
  ASSERT_TRUE(Monitor::save(bad, file));
  refused("network 2: FuzzyArt: vigilance rho");
  // Consistent in itself but not this monitor's networks (3 features): load accepts it, the
  // restore refuses it, and the networks before the bad one are not replaced either.
  bad = good;
  bad.nets[6].params.num_features = 3;
  bad.nets[6].weights.assign(static_cast<std::size_t>(bad.nets[6].num_categories) * 6, 0.5);
  ASSERT_TRUE(Monitor::save(bad, file));
  refused("FuzzyArt::restore: snapshot sizes do not match the network");
  bad = good;  // a last published vector naming a category the network cannot have
  bad.last_published = FaultVector{};
  bad.last_published->f[4] = static_cast<int>(good.nets[4].params.max_categories) + 1;
  ASSERT_TRUE(Monitor::save(bad, file));
  refused("last_published: entry 4 is ");
  std::string short_last = text;  // a last published vector of 6 entries
  short_last.back() = ',';
  write(short_last + "\"last_published\":{\"window\":3,\"f\":[1,1,1,1,1,1]}}");
  refused("last_published: 6 entries instead of 7");
  std::filesystem::remove(file);
  refused("monitor snapshot " + file + ": cannot open");

  // Still the monitor it was: it classifies the next windows as its twin does.
  s.dead_encoder = 0;
  s_twin.dead_encoder = 0;
  bool flagged = false;
  for (int w = 0; w < 3; ++w) {
    for (std::size_t i = 0; i < kMonitorWindow; ++i) {
      const bool dm = m.push(s.next());
      const bool dt = twin.push(s_twin.next());
      ASSERT_EQ(dm, dt);
    }
    EXPECT_EQ(m.last().f, twin.last().f) << "window " << w;
    flagged = flagged || m.last()[MonitorNetwork::kEnc1] != 1;
  }
  EXPECT_TRUE(flagged);
}

TEST(Monitor, OneWindowDoesNotAllocate) {
  Monitor m;
  SyntheticSensors s(3);
  (void)count_alarms(m, s, 2);
  std::vector<MonitorSample> window;
  for (std::size_t i = 0; i < kMonitorWindow; ++i) window.push_back(s.next());
  marc::test::AllocationScope scope;
  m.on_reconfigured(0b1);
  bool done = false;
  for (const auto& x : window) done = m.push(x) || done;
  EXPECT_TRUE(done);
  EXPECT_EQ(scope.allocations(), 0u);
}

// Prints the fault-free input distribution and the dead-sensor inputs (tuning record,
// see docs/brains.md) and checks the documented margin: the box spanning all fault-free
// inputs of a network matches them with at least rho + 0.09.
TEST(Monitor, TuningReport) {
  std::array<double, 7> lo_s{}, hi_s{}, lo_l{}, hi_l{};
  lo_s.fill(1);
  lo_l.fill(1);
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    Monitor m;
    SyntheticSensors s(seed);
    for (int i = 0; i < 100 * 64; ++i) {
      if (!m.push(s.next())) continue;
      for (std::size_t n = 0; n < 7; ++n) {
        const auto in = m.last_input(static_cast<MonitorNetwork>(n));
        lo_s[n] = std::min(lo_s[n], in[0]);
        hi_s[n] = std::max(hi_s[n], in[0]);
        lo_l[n] = std::min(lo_l[n], in[1]);
        hi_l[n] = std::max(hi_l[n], in[1]);
      }
    }
  }
  const char* names[7] = {"enc1", "enc2", "enc3", "enc4", "gps", "ins", "unc"};
  const MonitorConfig cfg;
  for (std::size_t n = 0; n < 7; ++n) {
    const double match = 1.0 - 0.5 * ((hi_s[n] - lo_s[n]) + (hi_l[n] - lo_l[n]));
    std::printf(
        "[tuning] %-4s fault-free a1 in [%.3f, %.3f] (w %.3f)  a2 in [%.3f, %.3f] (w %.3f)"
        " -> match >= %.3f\n",
        names[n], lo_s[n], hi_s[n], hi_s[n] - lo_s[n], lo_l[n], hi_l[n], hi_l[n] - lo_l[n], match);
    const double rho = n < 6 ? cfg.sensor_art.rho : cfg.unmodelled_art.rho;
    EXPECT_GE(match, rho + 0.09) << names[n];
  }
  Monitor m;
  SyntheticSensors s(77);
  (void)count_alarms(m, s, 5);
  for (std::size_t i = 0; i < 30; ++i) (void)m.push(s.next());
  s.dead_encoder = 0;
  s.dead_gps = true;
  for (int w = 0; w < 2; ++w) {
    for (std::size_t i = 0; i < 64; ++i) {
      if (m.push(s.next())) {
        for (std::size_t n : {0u, 4u}) {
          const auto in = m.last_input(static_cast<MonitorNetwork>(n));
          std::printf("[tuning] dead %s window %d: a1 %.3f a2 %.3f -> f = %d\n", names[n], w, in[0], in[1],
                      m.last().f[n]);
          EXPECT_NE(m.last().f[n], 1) << "dead " << names[n] << " window " << w;
        }
      }
    }
  }
}

}  // namespace
}  // namespace marc::brains
