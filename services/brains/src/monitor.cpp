#include "marc/brains/monitor.hpp"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <stdexcept>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include "marc/base/check.hpp"

namespace marc::brains {

ChannelFeatures::ChannelFeatures(std::size_t n, bool detrend, NoiseEstimator estimator, FeatureKind kind)
    : detrend_(detrend),
      kind_(kind),
      denoiser_(n, 4, estimator, Extension::kSymmetric),
      dwt_(n, 4, Extension::kSymmetric),
      x_(n),
      clean_(n) {}

ChannelFeatures::Result ChannelFeatures::analyse(std::span<const double> window) {
  MARC_CHECK(window.size() == x_.size());
  const std::size_t n = x_.size();
  std::copy(window.begin(), window.end(), x_.begin());
  if (detrend_) {
    // least squares line over t = i - (n-1)/2 (centred, so the two normal equations decouple)
    const double tc = 0.5 * static_cast<double>(n - 1);
    double sy = 0, sty = 0, stt = 0;
    for (std::size_t i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) - tc;
      sy += x_[i];
      sty += t * x_[i];
      stt += t * t;
    }
    const double mean = sy / static_cast<double>(n);
    const double slope = sty / stt;
    for (std::size_t i = 0; i < n; ++i) x_[i] -= mean + slope * (static_cast<double>(i) - tc);
  }
  Result r;
  // liveliness: rms of the level-1 Haar details (lower variance than the median estimate;
  // a spike raises it, which is also abnormal)
  double ss = 0.0;
  for (std::size_t i = 0; i + 1 < n; i += 2) {
    const double d = x_[i] - x_[i + 1];
    ss += 0.5 * d * d;
  }
  const std::size_t pairs = n / 2;
  r.rms = std::sqrt(ss / static_cast<double>(pairs));
  r.sigma = denoiser_.denoise(x_, clean_).sigma;
  dwt_.decompose(clean_);
  const auto d4 = dwt_.detail(4);
  double s = 0.0;
  for (double c : d4) s += (kind_ == FeatureKind::kMeanAbsDetail) ? std::fabs(c) : c;
  r.spike = s / static_cast<double>(d4.size());
  return r;
}

Monitor::Monitor(const MonitorConfig& config)
    : config_(config),
      buffer_(kNumMonitorChannels * kMonitorWindow, 0.0),
      features_(kMonitorWindow, config.detrend, config.noise_estimator, config.feature) {
  nets_.reserve(kNumMonitorNetworks);
  for (std::size_t i = 0; i < kNumMonitorNetworks - 1; ++i) nets_.emplace_back(config.sensor_art);
  nets_.emplace_back(config.unmodelled_art);
  for (const auto& net : nets_) {
    if (net.params().num_features != 2) {
      throw std::invalid_argument("MonitorConfig: every network takes 2 features (num_features=2)");
    }
  }
  if (config.unmodelled_from_zero) {
    const std::array<double, 2> zero{0.0, 0.0};
    complement_code(zero, inputs_[6]);
    (void)nets_[6].learn(inputs_[6]);  // category 1: the point "no tracking error"
  }
}

void Monitor::set_enabled(bool enabled) {
  if (enabled && !enabled_) {
    fill_ = 0;
    reconfigured_in_window_ = false;
    standstill_steps_ = 0;
  }
  enabled_ = enabled;
}

void Monitor::on_reconfigured(std::uint8_t excluded_mask) {
  excluded_mask &= static_cast<std::uint8_t>((1u << (kNumMonitorNetworks - 1)) - 1u);
  if (excluded_mask == excluded_) return;
  excluded_ = excluded_mask;
  // The window being filled (or, at a window boundary, the next one: the caller may learn of
  // the change a step or two before or after the estimator applies it) mixes samples of both
  // configurations and the estimator's re-convergence.
  reconfigured_in_window_ = true;
}

bool Monitor::push(const MonitorSample& s) {
  if (!enabled_) return false;
  std::size_t c = 0;
  for (double v : s.encoder) buffer_[(c++) * kMonitorWindow + fill_] = v;
  for (double v : s.gps) buffer_[(c++) * kMonitorWindow + fill_] = v;
  for (double v : s.ins) buffer_[(c++) * kMonitorWindow + fill_] = v;
  ev_[fill_] = s.e_v;
  ew_[fill_] = s.e_omega;
  if (s.standstill_asked) ++standstill_steps_;
  if (++fill_ < kMonitorWindow) return false;
  fill_ = 0;
  analyse_window();
  return true;
}

std::span<const double> Monitor::last_input(MonitorNetwork n) const { return inputs_[static_cast<std::size_t>(n)]; }

void Monitor::analyse_window() {
  std::array<double, kNumMonitorChannels> a_spike{};
  std::array<double, kNumMonitorChannels> a_live{};
  std::array<ChannelFeatures::Result, kNumMonitorChannels> raw{};
  for (std::size_t c = 0; c < kNumMonitorChannels; ++c) {
    raw[c] = features_.analyse(std::span<const double>(buffer_).subspan(c * kMonitorWindow, kMonitorWindow));
  }
  if (!calibrated_) {
    for (std::size_t c = 0; c < kNumMonitorChannels; ++c) {
      sigma_ref_[c] = config_.sigma_ref[c] > 0.0 ? config_.sigma_ref[c] : std::max(raw[c].rms, config_.sigma_floor[c]);
    }
    calibrated_ = true;
  }
  for (std::size_t c = 0; c < kNumMonitorChannels; ++c) {
    const double ref = sigma_ref_[c];
    const double k = config_.spike_scale * ref;
    if (config_.feature == FeatureKind::kMeanAbsDetail) {
      a_spike[c] = raw[c].spike / (raw[c].spike + k);
    } else {
      a_spike[c] = 0.5 + 0.5 * raw[c].spike / (std::fabs(raw[c].spike) + k);
    }
    a_live[c] = raw[c].rms / (raw[c].rms + config_.live_scale * ref);
  }
  // module -> channel range
  constexpr std::array<std::array<std::size_t, 2>, 6> kRange{{{0, 1}, {1, 2}, {2, 3}, {3, 4}, {4, 7}, {7, 11}}};
  std::array<double, 2> a{};
  bool isolated = reconfigured_in_window_;
  reconfigured_in_window_ = false;
  for (std::size_t m = 0; m < 6; ++m) {
    double spike = 0.0;
    double live = 1.0;
    for (std::size_t c = kRange[m][0]; c < kRange[m][1]; ++c) {
      spike = std::max(spike, a_spike[c]);
      live = std::min(live, a_live[c]);
    }
    a = {spike, live};
    complement_code(a, inputs_[m]);
    last_.f[m] = nets_[m].learn(inputs_[m]);
    if (last_.f[m] != 1 && (excluded_ & (1u << m)) == 0) isolated = true;
  }
  double mv = 0.0;
  double mw = 0.0;
  for (std::size_t i = 0; i < kMonitorWindow; ++i) {
    mv += ev_[i] * ev_[i];
    mw += ew_[i] * ew_[i];
  }
  mv /= static_cast<double>(kMonitorWindow);
  mw /= static_cast<double>(kMonitorWindow);
  a = {mv / (mv + config_.mse_ref_v), mw / (mw + config_.mse_ref_omega)};
  complement_code(a, inputs_[6]);
  // Calmer is default, per dimension: an error below the default box's floor in one dimension is
  // judged as that floor, so being calmer there never makes a window new; the other dimension is
  // judged by the network's vigilance as before. (Found in the Fast DDS 20 % loss soak: a box
  // of a_v 0.22-0.91 (a catch-up after the outage) and a goal approach of a_v 0.02, a_omega
  // 0.024: the calm speed error widened the box past the vigilance and the window was new.)
  std::array<double, 4> judged = inputs_[6];
  if (config_.calmer_is_default && nets_[6].num_categories() > 0) {
    const auto w = nets_[6].weight(1);  // (u_v, u_omega, 1 - v_v, 1 - v_omega) of the box [u, v]
    const std::array<double, 2> floored{std::max(a[0], w[0]), std::max(a[1], w[1])};
    complement_code(floored, judged);
  }
  // Isolated: a sensor fault the estimator still fuses explains the tracking errors. Calmer than
  // the default mode allows: no fault, and not learned (MonitorConfig::calmer_is_default).
  // No task to judge (kRestSpeedRms): at rest (a NaN error is no rest), or a standstill step
  // before the default mode exists.
  const bool at_rest = standstill_steps_ == kMonitorWindow && mv < kRestSpeedRms * kRestSpeedRms &&
                       mw < kRestTurnRateRms * kRestTurnRateRms;
  const bool without_task = at_rest || (standstill_steps_ > 0 && nets_[6].num_categories() == 0);
  standstill_steps_ = 0;
  last_.f[6] =
      isolated || without_task || (config_.calmer_is_default && calmer_than_default(a)) ? 1 : nets_[6].learn(judged);
  last_isolated_ = isolated;
  last_without_task_ = without_task;
  last_.window_index = windows_++;
}

bool Monitor::calmer_than_default(const std::array<double, 2>& a) const {
  const FuzzyArt& net = nets_[kNumMonitorNetworks - 1];
  if (net.num_categories() == 0) return false;
  // Complement-coded weight (u_v, u_omega, 1 - v_v, 1 - v_omega) of the box [u, v].
  const auto w = net.weight(1);
  return a[0] <= 1.0 - w[2] && a[1] <= 1.0 - w[3];
}

Monitor::Snapshot Monitor::snapshot() const {
  Snapshot s;
  for (std::size_t i = 0; i < kNumMonitorNetworks; ++i) s.nets[i] = nets_[i].snapshot();
  s.sigma_ref = sigma_ref_;
  s.calibrated = calibrated_;
  return s;
}

bool Monitor::save(const Snapshot& s, const std::string& path, std::string* why) {
  nlohmann::json j;
  j["format"] = "marc-monitor-snapshot-1";
  j["calibrated"] = s.calibrated;
  j["sigma_ref"] = std::vector<double>(s.sigma_ref.begin(), s.sigma_ref.end());
  auto& nets = j["networks"];
  for (const auto& n : s.nets) {
    nets.push_back({{"num_features", n.params.num_features},
                    {"alpha", n.params.alpha},
                    {"rho", n.params.rho},
                    {"beta", n.params.beta},
                    {"max_categories", n.params.max_categories},
                    {"num_categories", n.num_categories},
                    {"weights", n.weights}});
  }
  if (s.last_published) {
    j["last_published"] = {{"window", s.last_published->window_index},
                           {"f", std::vector<int>(s.last_published->f.begin(), s.last_published->f.end())},
                           {"run", s.last_run}};
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream f(tmp, std::ios::trunc);
    f << j.dump();
    f.flush();
    if (!f) {
      if (why) *why = "cannot write " + tmp;
      return false;
    }
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) {
    if (why) *why = "cannot rename " + tmp + " to " + path + ": " + ec.message();
    return false;
  }
  return true;
}

Monitor::Snapshot Monitor::load(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw std::runtime_error("monitor snapshot " + path + ": cannot open");
  Snapshot s;
  try {
    const nlohmann::json j = nlohmann::json::parse(f);
    if (j.at("format") != "marc-monitor-snapshot-1") throw std::runtime_error("unknown format");
    s.calibrated = j.at("calibrated").get<bool>();
    const auto sig = j.at("sigma_ref").get<std::vector<double>>();
    if (sig.size() != s.sigma_ref.size())
      throw std::runtime_error("sigma_ref has " + std::to_string(sig.size()) + " entries");
    std::copy(sig.begin(), sig.end(), s.sigma_ref.begin());
    const auto& nets = j.at("networks");
    if (nets.size() != s.nets.size())
      throw std::runtime_error("networks: " + std::to_string(nets.size()) + " instead of 7");
    for (std::size_t i = 0; i < s.nets.size(); ++i) {
      auto& n = s.nets[i];
      n.params.num_features = nets[i].at("num_features").get<std::size_t>();
      n.params.alpha = nets[i].at("alpha").get<double>();
      n.params.rho = nets[i].at("rho").get<double>();
      n.params.beta = nets[i].at("beta").get<double>();
      n.params.max_categories = nets[i].at("max_categories").get<std::size_t>();
      n.num_categories = nets[i].at("num_categories").get<std::uint32_t>();
      n.weights = nets[i].at("weights").get<std::vector<double>>();
      for (double w : n.weights) {
        if (!(w >= 0.0 && w <= 1.0)) {
          throw std::runtime_error("network " + std::to_string(i) + ": a weight is outside [0, 1]");
        }
      }
      try {
        FuzzyArt(n.params).restore(n);  // sizes and parameters, before anyone restores it
      } catch (const std::exception& e) {
        throw std::runtime_error("network " + std::to_string(i) + ": " + e.what());
      }
    }
    if (const auto it = j.find("last_published"); it != j.end()) {
      FaultVector v;
      v.window_index = it->at("window").get<std::uint64_t>();
      const auto fs = it->at("f").get<std::vector<int>>();
      if (fs.size() != v.f.size()) {
        throw std::runtime_error("last_published: " + std::to_string(fs.size()) + " entries instead of 7");
      }
      for (std::size_t i = 0; i < fs.size(); ++i) {
        // A network's answer: its category, 1-based (1: the default mode), or kNoCategory.
        const bool category = fs[i] >= 1 && static_cast<std::size_t>(fs[i]) <= s.nets[i].params.max_categories;
        if (!category && fs[i] != kNoCategory) {
          throw std::runtime_error("last_published: entry " + std::to_string(i) + " is " + std::to_string(fs[i]) +
                                   ", not a category of network " + std::to_string(i) + " (1.." +
                                   std::to_string(s.nets[i].params.max_categories) + ", or -1 for a full network)");
        }
        v.f[i] = fs[i];
      }
      s.last_published = v;
      if (const auto r = it->find("run"); r != it->end()) s.last_run = r->get<std::uint32_t>();
    }
  } catch (const std::exception& e) {
    throw std::runtime_error("monitor snapshot " + path + ": " + e.what());
  }
  return s;
}

void Monitor::restore(const Snapshot& s) {
  // All or nothing: a snapshot that does not fit one network leaves every network as it was.
  std::vector<FuzzyArt> nets = nets_;
  for (std::size_t i = 0; i < kNumMonitorNetworks; ++i) nets[i].restore(s.nets[i]);
  nets_.swap(nets);
  sigma_ref_ = s.sigma_ref;
  calibrated_ = s.calibrated;
  fill_ = 0;
  reconfigured_in_window_ = false;
}

}  // namespace marc::brains
