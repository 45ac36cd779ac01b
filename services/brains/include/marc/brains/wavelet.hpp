// Discrete wavelet transform (Daubechies db4), multilevel decomposition/reconstruction and
// wavelet denoising, following PyWavelets' conventions (pywt.dwt / wavedec / waverec) and
// MATLAB's ddencmp/wdencmp defaults. All buffers are sized in the constructors: analysing a
// window (decompose, denoise, reconstruct) never allocates.
#pragma once

#include <array>
#include <cstddef>
#include <span>
#include <vector>

namespace marc::brains {

inline constexpr std::size_t kMaxTaps = 8;

// Orthogonal wavelet filter bank, PyWavelets layout: dec_hi[k] = (-1)^(k+1) dec_lo[F-1-k],
// rec_lo = reverse(dec_lo), rec_hi = reverse(dec_hi).
struct WaveletFilters {
  std::size_t taps = 0;
  std::array<double, kMaxTaps> dec_lo{};
  std::array<double, kMaxTaps> dec_hi{};
  std::array<double, kMaxTaps> rec_lo{};
  std::array<double, kMaxTaps> rec_hi{};
};

// Daubechies with 4 vanishing moments (8 taps), identical to pywt.Wavelet('db4').
const WaveletFilters& db4();
// Haar (db1), used by MATLAB's ddencmp to estimate the noise level.
const WaveletFilters& haar();

// Signal extension at the window edges (PyWavelets mode names).
enum class Extension {
  kSymmetric,      // half-sample symmetric: ... x1 x0 | x0 x1 ... x_{N-1} | x_{N-1} x_{N-2} ...
  kPeriodization,  // periodic, critically sampled: N even, output length N/2
};

// Length of each coefficient vector of one dwt step on n samples.
// symmetric: floor((n + F - 1) / 2); periodization: ceil(n / 2) (n must be even).
std::size_t dwt_length(std::size_t n, std::size_t taps, Extension ext);
// Length of the full idwt output from l coefficients: symmetric 2l - F + 2; periodization 2l.
std::size_t idwt_length(std::size_t l, std::size_t taps, Extension ext);

// One analysis step: ca = (x * dec_lo) downsampled, cd = (x * dec_hi) downsampled.
// ca.size() == cd.size() == dwt_length(x.size()). Symmetric: y[o] = sum_j h[j] x_ext[2o+1-j].
void dwt(const WaveletFilters& f, Extension ext, std::span<const double> x, std::span<double> ca, std::span<double> cd);
// One synthesis step; writes out.size() <= idwt_length(ca.size()) samples (pywt.idwt truncated).
void idwt(const WaveletFilters& f, Extension ext, std::span<const double> ca, std::span<const double> cd,
          std::span<double> out);

// Multilevel decomposition of a fixed-length signal: pywt.wavedec(x, wavelet, mode, level)
// and pywt.waverec(coeffs)[:n]. For n = 64, db4, symmetric, 4 levels: detail lengths are
// 35, 21, 14, 10 (levels 1..4) and the approximation has 10 coefficients.
class MultilevelDwt {
 public:
  MultilevelDwt(std::size_t n, int levels, Extension ext = Extension::kSymmetric,
                const WaveletFilters& filters = db4());

  // Fill the coefficients from x (x.size() == signal_length()).
  void decompose(std::span<const double> x);
  // Inverse transform of the current (possibly modified) coefficients into out (signal_length()).
  void reconstruct(std::span<double> out);

  std::span<double> approx() { return span_of(0); }
  std::span<const double> approx() const { return span_of(0); }
  // Detail coefficients at level 1 (finest) .. levels() (coarsest).
  std::span<double> detail(int level) { return span_of(levels_ + 1 - level); }
  std::span<const double> detail(int level) const { return span_of(levels_ + 1 - level); }
  // All coefficients in pywt order [cA_L, cD_L, ..., cD_1], flattened.
  std::span<double> coeffs() { return coeffs_; }

  std::size_t signal_length() const { return n_; }
  int levels() const { return levels_; }
  Extension extension() const { return ext_; }
  const WaveletFilters& filters() const { return *filters_; }

 private:
  std::span<double> span_of(int block);
  std::span<const double> span_of(int block) const;

  std::size_t n_;
  int levels_;
  Extension ext_;
  const WaveletFilters* filters_;
  std::vector<std::size_t> offset_;           // block b = [offset_[b], offset_[b+1]), b 0 = cA_L
  std::vector<std::size_t> length_at_level_;  // signal length entering level l (index l-1)
  std::vector<double> coeffs_;
  std::vector<double> work_a_;
  std::vector<double> work_b_;
};

enum class NoiseEstimator {
  kHaarLevel1,    // MATLAB ddencmp('den','wv',x): median|cD1| of a level-1 db1 decomposition
  kDetailLevel1,  // median|cD1| of the analysing wavelet (db4) itself
};

struct DenoiseResult {
  double sigma = 0.0;      // noise std estimate median|d1| / 0.6745
  double threshold = 0.0;  // universal threshold sigma * sqrt(2 ln n)
};

// wdencmp('gbl', x, 'db4', levels, thr, 's', keepapp = 1) with thr from ddencmp:
// decompose, soft-threshold every detail coefficient with the universal threshold, keep the
// approximation, reconstruct.
class WaveletDenoiser {
 public:
  explicit WaveletDenoiser(std::size_t n, int levels = 4, NoiseEstimator estimator = NoiseEstimator::kHaarLevel1,
                           Extension ext = Extension::kSymmetric);

  // clean.size() == x.size() == n. Does not allocate.
  DenoiseResult denoise(std::span<const double> x, std::span<double> clean);
  // sigma = median(|d1|) / 0.6745 for the configured estimator.
  double estimate_sigma(std::span<const double> x);

 private:
  NoiseEstimator estimator_;
  MultilevelDwt dwt_;
  std::vector<double> d1_;  // level-1 details for the noise estimate
  std::vector<double> a1_;  // scratch approximation of the noise-estimate step
};

// Median of v (v is reordered). MATLAB convention: mean of the two middle values for even n.
double median_inplace(std::span<double> v);
// Soft thresholding: sign(c) max(|c| - t, 0).
inline double soft_threshold(double c, double t) {
  const double m = (c < 0 ? -c : c) - t;
  return m <= 0.0 ? 0.0 : (c < 0 ? -m : m);
}

}  // namespace marc::brains
