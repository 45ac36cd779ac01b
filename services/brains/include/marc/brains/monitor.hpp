// Monitor agent A_m (thesis §4.4, §5.3, §6.3.3): 7 FuzzyART networks fed with wavelet features
// of 64-sample windows. Output: the fault vector {f_enc1..4, f_gps, f_ins, f_unc}, 1 = the
// category learned in the default (fault-free) mode, >= 2 = another pattern, -1 = network full.
//
// Per sensor channel and window (64 samples):
//   1. remove the least-squares line (detrend, optional, default on): a moving vehicle's
//      positions are ramps; without it the symmetric extension turns the slope into boundary
//      detail coefficients proportional to speed;
//   2. wavelet denoising (ddencmp/wdencmp defaults, db4, level 4) -> clean window, sigma;
//   3. decompose the clean window again; spike feature s = mean |cD4| (level-4 details)
//      (FeatureKind::kMeanDetail gives the thesis's literal signed mean);
//   4. normalise with a per-channel scale sigma_ref (fixed, or the noise level of the first
//      window, which is fault-free by assumption, floored):
//        a_spike = s / (s + k_spike sigma_ref)   (signed mean: 0.5 + 0.5 m / (|m| + k sigma_ref))
//        a_live  = q / (q + k_live sigma_ref), q = rms of the level-1 Haar details (~ noise std;
//                  a healthy channel sits at ~0.8 (k_live = 0.25), a dead (constant) one at 0)
//   5. per module: a_spike = max over its channels, a_live = min over its channels;
//      complement coding I = (a_spike, a_live, 1 - a_spike, 1 - a_live).
// Unmodelled network: MSE of e_v and e_omega over the window, a = m / (m + m_ref).
//
// Isolation (docs/brains.md §6): the tracking errors come from the estimate, which fuses every
// sensor module, so a sensor fault shows in them until the estimator stops using the sensor.
// A window is *isolated* when a sensor network reports a fault (f != 1) on a module the
// estimator still uses (not in the mask given to on_reconfigured()), or when the estimator's
// configuration changed while the window was being filled. In an isolated window the
// unmodelled network neither learns (its default category must not absorb the sensor fault's
// tracking errors) nor reports: f_unc = 1, the fault is attributed to the sensor (one fault at a
// time, the sensor networks' inputs do not depend on the estimate). Once on_reconfigured() has
// excluded every flagged module, the windows after the one containing the change are evaluated
// normally again. Without that call a flagged module keeps the unmodelled network isolated.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "marc/brains/fuzzy_art.hpp"
#include "marc/brains/wavelet.hpp"

namespace marc::brains {

inline constexpr std::size_t kMonitorWindow = 64;  // samples per analysis window (T_a)
inline constexpr std::size_t kNumMonitorNetworks = 7;
inline constexpr std::size_t kNumEncoders = 4;
inline constexpr std::size_t kNumGpsChannels = 3;  // E, N, U position [m]
inline constexpr std::size_t kNumInsChannels = 4;  // E, N, U position [m], heading [rad]
// Channel order: enc1..4, gps E/N/U, ins E/N/U/heading.
inline constexpr std::size_t kNumMonitorChannels = kNumEncoders + kNumGpsChannels + kNumInsChannels;

// Index of each network in the fault vector.
enum class MonitorNetwork : std::uint8_t { kEnc1, kEnc2, kEnc3, kEnc4, kGps, kIns, kUnc };

// One time step of monitor input.
struct MonitorSample {
  std::array<double, kNumEncoders> encoder{};  // wheel angular speeds [rad/s]
  std::array<double, kNumGpsChannels> gps{};   // GPS position [m]
  std::array<double, kNumInsChannels> ins{};   // INS position [m] and heading [rad]
  double e_v = 0.0;                            // v_ref - v_x [m/s]
  double e_omega = 0.0;                        // omega_ref - omega [rad/s]
  // The reference asks the rover to stand still at this step (v_ref = omega_ref = 0: no goal
  // yet, or at the goal).
  bool standstill_asked = false;
};
// A window is at rest when standstill is asked at every one of its steps and the rms of e_v and
// e_omega over it are below these: it has no task in it, and the unmodelled network neither
// learns nor reports it (f_unc = 1). Otherwise a rover that stood for a few windows before its
// goal made its default mode "at rest", and the first window of the task was an unmodelled
// fault (seen in `scripts/bench system`, which sends the goal 2 s after the start: f_unc in
// window 4, every run). The estimate of a rover at rest is noisy: vx rms 0.057 m/s, peaks of
// 0.185 m/s, omega rms 0.007 rad/s (realtime Cyclone, 396 estimates): the bounds are window
// rms, not per step. A rover that moves while it is told to stand (a runaway) is not at rest.
// And until the unmodelled network has its default category, a window with any step at which
// standstill was asked is not learned either (f_unc = 1): the default mode starts at the first
// window wholly in the task. Seen: the goal arrived late in window 3, whose few moving steps
// (a = 0.008, 0.068) made a default box so small that the start transient of window 4 (a_v
// 0.833) was new.
inline constexpr double kRestSpeedRms = 0.2;     // m/s
inline constexpr double kRestTurnRateRms = 0.2;  // rad/s

struct FaultVector {
  std::uint64_t window_index = 0;  // 0-based count of analysed windows
  std::array<int, kNumMonitorNetworks> f{1, 1, 1, 1, 1, 1, 1};
  bool all_default() const {
    for (int v : f) {
      if (v != 1) return false;
    }
    return true;
  }
  int operator[](MonitorNetwork n) const { return f[static_cast<std::size_t>(n)]; }
};

enum class FeatureKind { kMeanAbsDetail, kMeanDetail };

struct MonitorConfig {
  // Sensor networks (6) and the unmodelled-fault network: 2 features each.
  FuzzyArtParams sensor_art{.num_features = 2, .alpha = 0.001, .rho = 0.75, .beta = 1.0, .max_categories = 16};
  // rho 0.6 (not the sensors' 0.75): fault-free plant runs span a wide box (start transient,
  // cruising, stopping, standing still; docs/brains.md "Monitor on the plant").
  FuzzyArtParams unmodelled_art{.num_features = 2, .alpha = 0.001, .rho = 0.60, .beta = 1.0, .max_categories = 16};
  FeatureKind feature = FeatureKind::kMeanAbsDetail;
  bool detrend = true;
  NoiseEstimator noise_estimator = NoiseEstimator::kHaarLevel1;
  // k_spike: spike feature scale in units of sigma_ref (6: the plant's GPS Gauss-Markov error
  // gives level-4 details up to ~2.4 sigma_ref in fault-free windows; 3 left a 0.04 margin)
  double spike_scale = 6.0;
  double live_scale = 0.25;  // k_live: a healthy channel (q ~ sigma_ref) maps to 1/(1+k) = 0.8
  // Per-channel reference noise level sigma_ref (0 = calibrate on the first window).
  std::array<double, kNumMonitorChannels> sigma_ref{};
  // Floor for calibrated sigma_ref, same order (units of the channel).
  std::array<double, kNumMonitorChannels> sigma_floor{0.05, 0.05, 0.05, 0.05, 0.02, 0.02,
                                                      0.02, 0.01, 0.01, 0.01, 0.001};
  // Unmodelled network a = MSE / (MSE + mse_ref). Fault-free plant windows reach MSE(v) 0.35
  // (m/s)^2 and MSE(omega) 1.0 (rad/s)^2 (start transient), a no-torque side 1.7 .. 35.
  double mse_ref_v = 0.5;      // (m/s)^2: 0.71 m/s rms maps to 0.5
  double mse_ref_omega = 5.0;  // (rad/s)^2: 2.2 rad/s rms maps to 0.5
  // A window with less tracking error than the unmodelled network's default mode allows
  // (a_v and a_omega each at most the default box's upper edge) is answered 1 (default) and not
  // learned, whatever its distance from the box (a deviation from the thesis, on by default,
  // docs/brains.md). In the thesis's reading it is a new category when the default box was
  // learned from large errors only (the start transient, the recovery after an outage): the
  // false f_unc of the Fast DDS 20 % loss soak (docs/fault-tolerance.md). The largest error the
  // default mode accepts is the same in both readings: the rule never grows the box.
  bool calmer_is_default = true;
  // An option, off by default: the default category starts at zero tracking error (committed at
  // a = (0, 0) when the monitor is made), so the vigilance bounds the error itself
  // (a_v + a_omega <= 2 (1 - rho) = 0.8). Measured 2026-12-18 and rejected as the default: a
  // real-time start transient reaches a_v 0.78-0.80 with a_omega 0.18-0.32, beyond that bound, so
  // f_unc was raised in window 2 of 3 of 20 Fast DDS runs (docs/fault-tolerance.md). A restored
  // snapshot brings its own categories.
  bool unmodelled_from_zero = false;
};

// Per-channel wavelet feature extractor (one window, preallocated).
class ChannelFeatures {
 public:
  ChannelFeatures(std::size_t n, bool detrend, NoiseEstimator estimator, FeatureKind kind);
  struct Result {
    double spike = 0.0;  // mean |cD4| (or signed mean) of the clean signal
    double sigma = 0.0;  // noise estimate median|d1| / 0.6745 (drives the threshold)
    double rms = 0.0;    // rms of the level-1 Haar details (liveliness)
  };
  Result analyse(std::span<const double> window);

 private:
  bool detrend_;
  FeatureKind kind_;
  WaveletDenoiser denoiser_;
  MultilevelDwt dwt_;
  std::vector<double> x_;
  std::vector<double> clean_;
};

class Monitor {
 public:
  explicit Monitor(const MonitorConfig& config = {});

  // Buffer one sample; when the 64th sample of a window arrives the window is analysed and
  // true is returned (the result is in last()). Disabled: samples are dropped, returns false.
  // Does not allocate and does not throw.
  bool push(const MonitorSample& sample);

  // Disable during learning (SPEC §1 mode 4). Re-enabling starts a fresh window.
  void set_enabled(bool enabled);
  bool enabled() const { return enabled_; }

  // The planner reconfigured the estimator: bit k of excluded_mask set = sensor module k
  // (enc1..4, gps, ins; plant::SensorModule order, as mission::SystemConfig::excluded_mask) is
  // excluded (R very large). Call it when the estimator applies the change, with the whole mask
  // (idempotent: the same mask again changes nothing). A change isolates the window being
  // filled (at a window boundary: the next one), since it mixes both configurations; after
  // that window a flagged but excluded module no longer isolates the unmodelled network.
  // Bits above 5 are ignored. Does not allocate or throw.
  void on_reconfigured(std::uint8_t excluded_mask);
  std::uint8_t excluded_mask() const { return excluded_; }
  // True when the last window was isolated (f_unc forced to 1, unmodelled network not learned).
  bool last_isolated() const { return last_isolated_; }
  // True when the last window had no task to judge (at rest, or before the default mode with a
  // standstill step: kRestSpeedRms): f_unc 1, not learned.
  bool last_without_task() const { return last_without_task_; }

  const FaultVector& last() const { return last_; }
  std::uint64_t windows_analysed() const { return windows_; }
  // Complement-coded input that network n saw in the last window (size 4).
  std::span<const double> last_input(MonitorNetwork n) const;
  const FuzzyArt& network(MonitorNetwork n) const { return nets_[static_cast<std::size_t>(n)]; }
  const MonitorConfig& config() const { return config_; }

  // All 7 networks plus the calibrated scales.
  struct Snapshot {
    std::array<FuzzyArtSnapshot, kNumMonitorNetworks> nets;
    std::array<double, kNumMonitorChannels> sigma_ref{};
    bool calibrated = false;
    // The caller's record of the last fault vector it published, labelled by the caller's own
    // window number (window_index): the monitor service keeps it here so that a restarted
    // instance re-asserts it at once (its TRANSIENT_LOCAL sample died with the killed writer).
    // Not part of the networks: snapshot() leaves it empty and restore() ignores it.
    std::optional<FaultVector> last_published;
    // The caller's label of the run that window belongs to (the service: the plant's run id),
    // 0 when unknown; kept with last_published.
    std::uint32_t last_run = 0;
  };
  Snapshot snapshot() const;
  // Throws std::invalid_argument when a network's snapshot does not fit it (feature count,
  // sizes, parameters); the monitor is then unchanged (all networks or none are replaced).
  void restore(const Snapshot& s);
  // The snapshot as a file (JSON, doubles round-trip exact), written to FILE.tmp then renamed:
  // a kill at any moment leaves the old or the new file. save() returns false with `why` set on
  // an I/O error; load() throws std::runtime_error naming the file and what is wrong (cannot
  // open, not JSON / truncated, a missing key, a network whose sizes or parameters do not fit,
  // a weight outside [0, 1]); it touches no monitor, so a failed load + restore changes nothing.
  static bool save(const Snapshot& s, const std::string& path, std::string* why = nullptr);
  static Snapshot load(const std::string& path);

 private:
  void analyse_window();
  // Both errors (a_v, a_omega) at most the upper edge of the unmodelled network's category 1.
  bool calmer_than_default(const std::array<double, 2>& a) const;

  MonitorConfig config_;
  bool enabled_ = true;
  bool calibrated_ = false;
  std::uint8_t excluded_ = 0;            // sensor modules the estimator does not use
  bool reconfigured_in_window_ = false;  // the excluded mask changed during the current window
  bool last_isolated_ = false;
  bool last_without_task_ = false;
  std::size_t standstill_steps_ = 0;  // steps of the window being filled that asked standstill
  std::size_t fill_ = 0;
  std::uint64_t windows_ = 0;
  std::array<double, kNumMonitorChannels> sigma_ref_{};
  std::vector<double> buffer_;  // kNumMonitorChannels x kMonitorWindow
  std::array<double, kMonitorWindow> ev_{};
  std::array<double, kMonitorWindow> ew_{};
  ChannelFeatures features_;
  std::vector<FuzzyArt> nets_;
  std::array<std::array<double, 4>, kNumMonitorNetworks> inputs_{};
  FaultVector last_;
};

}  // namespace marc::brains
