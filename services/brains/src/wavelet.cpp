#include "marc/brains/wavelet.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include "marc/base/check.hpp"

namespace marc::brains {
namespace {

WaveletFilters make_filters(std::span<const double> dec_lo) {
  WaveletFilters f;
  f.taps = dec_lo.size();
  const std::size_t n = f.taps;
  for (std::size_t k = 0; k < n; ++k) {
    f.dec_lo[k] = dec_lo[k];
    const double sign = (k % 2 == 0) ? -1.0 : 1.0;  // (-1)^(k+1)
    f.dec_hi[k] = sign * dec_lo[n - 1 - k];
  }
  for (std::size_t k = 0; k < n; ++k) {
    f.rec_lo[k] = f.dec_lo[n - 1 - k];
    f.rec_hi[k] = f.dec_hi[n - 1 - k];
  }
  return f;
}

// Index into a half-sample-symmetric extension of a length-n signal.
inline std::size_t symmetric_index(long i, long n) {
  while (i < 0 || i >= n) {
    if (i < 0) i = -i - 1;
    if (i >= n) i = 2 * n - 1 - i;
  }
  return static_cast<std::size_t>(i);
}

inline std::size_t periodic_index(long i, long n) {
  i %= n;
  return static_cast<std::size_t>(i < 0 ? i + n : i);
}

}  // namespace

const WaveletFilters& db4() {
  // pywt.Wavelet('db4').dec_lo (PyWavelets 1.1.1).
  static const double kDecLo[8] = {-0.010597401785069032, 0.0328830116668852,    0.030841381835560764,
                                   -0.18703481171909309,  -0.027983769416859854, 0.6308807679298589,
                                   0.7148465705529157,    0.2303778133088965};
  static const WaveletFilters f = make_filters(kDecLo);
  return f;
}

const WaveletFilters& haar() {
  static const double kDecLo[2] = {0.7071067811865476, 0.7071067811865476};
  static const WaveletFilters f = make_filters(kDecLo);
  return f;
}

std::size_t dwt_length(std::size_t n, std::size_t taps, Extension ext) {
  if (ext == Extension::kPeriodization) return (n + 1) / 2;
  return (n + taps - 1) / 2;
}

std::size_t idwt_length(std::size_t l, std::size_t taps, Extension ext) {
  if (ext == Extension::kPeriodization) return 2 * l;
  return 2 * l + 2 - taps;
}

void dwt(const WaveletFilters& f, Extension ext, std::span<const double> x, std::span<double> ca,
         std::span<double> cd) {
  const long n = static_cast<long>(x.size());
  const long taps = static_cast<long>(f.taps);
  const std::size_t len = dwt_length(x.size(), f.taps, ext);
  MARC_CHECK(ca.size() == len && cd.size() == len);
  (void)len;
  if (ext == Extension::kSymmetric) {
    for (std::size_t o = 0; o < ca.size(); ++o) {
      const long i = 2 * static_cast<long>(o) + 1;
      double sa = 0.0;
      double sd = 0.0;
      if (i - (taps - 1) >= 0 && i < n) {  // interior: no extension needed
        const double* xp = x.data() + i;
        for (long j = 0; j < taps; ++j) {
          sa += f.dec_lo[j] * xp[-j];
          sd += f.dec_hi[j] * xp[-j];
        }
      } else {
        for (long j = 0; j < taps; ++j) {
          const double v = x[symmetric_index(i - j, n)];
          sa += f.dec_lo[j] * v;
          sd += f.dec_hi[j] * v;
        }
      }
      ca[o] = sa;
      cd[o] = sd;
    }
  } else {
    MARC_CHECK(n % 2 == 0);
    const long off = taps / 2;  // pywt periodization alignment
    for (std::size_t o = 0; o < ca.size(); ++o) {
      const long i = 2 * static_cast<long>(o) + off;
      double sa = 0.0;
      double sd = 0.0;
      for (long j = 0; j < taps; ++j) {
        const double v = x[periodic_index(i - j, n)];
        sa += f.dec_lo[j] * v;
        sd += f.dec_hi[j] * v;
      }
      ca[o] = sa;
      cd[o] = sd;
    }
  }
}

void idwt(const WaveletFilters& f, Extension ext, std::span<const double> ca, std::span<const double> cd,
          std::span<double> out) {
  MARC_CHECK(ca.size() == cd.size());
  const long l = static_cast<long>(ca.size());
  const long taps = static_cast<long>(f.taps);
  if (ext == Extension::kSymmetric) {
    MARC_CHECK(out.size() <= idwt_length(ca.size(), f.taps, ext));
    // x[n] = sum_k ca[k] rec_lo[n + F - 2 - 2k] + cd[k] rec_hi[n + F - 2 - 2k]
    for (std::size_t n = 0; n < out.size(); ++n) {
      const long base = static_cast<long>(n) + taps - 2;
      // k such that 0 <= base - 2k < taps
      long k_lo = (base - taps + 2) / 2;  // ceil((base - taps + 1) / 2)
      if (k_lo < 0) k_lo = 0;
      long k_hi = base / 2;
      if (k_hi > l - 1) k_hi = l - 1;
      double s = 0.0;
      for (long k = k_lo; k <= k_hi; ++k) {
        const long m = base - 2 * k;
        s += ca[k] * f.rec_lo[m] + cd[k] * f.rec_hi[m];
      }
      out[n] = s;
    }
  } else {
    const long n_out = 2 * l;
    MARC_CHECK(static_cast<long>(out.size()) == n_out);
    std::fill(out.begin(), out.end(), 0.0);
    const long off = taps / 2 - 1;  // inverse of the analysis alignment
    for (long k = 0; k < l; ++k) {
      for (long m = 0; m < taps; ++m) {
        out[periodic_index(2 * k + m - off, n_out)] += ca[k] * f.rec_lo[m] + cd[k] * f.rec_hi[m];
      }
    }
  }
}

// ---- MultilevelDwt ---------------------------------------------------------------------------

MultilevelDwt::MultilevelDwt(std::size_t n, int levels, Extension ext, const WaveletFilters& filters)
    : n_(n), levels_(levels), ext_(ext), filters_(&filters) {
  if (levels < 1) throw std::invalid_argument("MultilevelDwt: levels must be >= 1");
  if (n < 2) throw std::invalid_argument("MultilevelDwt: signal length must be >= 2");
  if (ext == Extension::kPeriodization && n % (std::size_t{1} << levels) != 0) {
    throw std::invalid_argument("MultilevelDwt: periodization needs n divisible by 2^levels");
  }
  // lengths of cD_1..cD_L
  std::vector<std::size_t> dlen(static_cast<std::size_t>(levels));
  std::size_t len = n;
  for (int l = 0; l < levels; ++l) {
    length_at_level_.push_back(len);
    len = dwt_length(len, filters.taps, ext);
    dlen[static_cast<std::size_t>(l)] = len;
  }
  // blocks: [cA_L, cD_L, ..., cD_1]
  offset_.push_back(0);
  offset_.push_back(dlen.back());  // cA_L has the same length as cD_L
  for (int l = levels; l >= 1; --l) offset_.push_back(offset_.back() + dlen[static_cast<std::size_t>(l - 1)]);
  coeffs_.assign(offset_.back(), 0.0);
  const std::size_t work = n + filters.taps;
  work_a_.assign(work, 0.0);
  work_b_.assign(work, 0.0);
}

std::span<double> MultilevelDwt::span_of(int block) {
  const auto b = static_cast<std::size_t>(block);
  return std::span<double>(coeffs_).subspan(offset_[b], offset_[b + 1] - offset_[b]);
}
std::span<const double> MultilevelDwt::span_of(int block) const {
  const auto b = static_cast<std::size_t>(block);
  return std::span<const double>(coeffs_).subspan(offset_[b], offset_[b + 1] - offset_[b]);
}

void MultilevelDwt::decompose(std::span<const double> x) {
  MARC_CHECK(x.size() == n_);
  std::span<const double> in = x;
  double* bufs[2] = {work_a_.data(), work_b_.data()};
  for (int l = 1; l <= levels_; ++l) {
    auto cd = detail(l);
    std::span<double> ca = (l == levels_) ? approx() : std::span<double>(bufs[l % 2], cd.size());
    dwt(*filters_, ext_, in, ca, cd);
    in = ca;
  }
}

void MultilevelDwt::reconstruct(std::span<double> out) {
  MARC_CHECK(out.size() == n_);
  std::span<const double> a = approx();
  double* bufs[2] = {work_a_.data(), work_b_.data()};
  for (int l = levels_; l >= 1; --l) {
    // pywt.waverec: the approximation is cut to the detail length when it is one longer.
    const auto d = std::span<const double>(detail(l));
    a = a.first(d.size());
    const std::size_t target = length_at_level_[static_cast<std::size_t>(l - 1)];
    std::span<double> dst = (l == 1) ? out : std::span<double>(bufs[l % 2], target);
    idwt(*filters_, ext_, a, d, dst.first(target));
    a = dst.first(target);
  }
}

// ---- denoising -------------------------------------------------------------------------------

double median_inplace(std::span<double> v) {
  MARC_CHECK(!v.empty());
  const std::size_t n = v.size();
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(n / 2);
  std::nth_element(v.begin(), mid, v.end());
  const double upper = *mid;
  if (n % 2 == 1) return upper;
  const double lower = *std::max_element(v.begin(), mid);
  return 0.5 * (lower + upper);
}

WaveletDenoiser::WaveletDenoiser(std::size_t n, int levels, NoiseEstimator estimator, Extension ext)
    : estimator_(estimator), dwt_(n, levels, ext, db4()) {
  const WaveletFilters& f = (estimator == NoiseEstimator::kHaarLevel1) ? haar() : db4();
  const std::size_t l1 = dwt_length(n, f.taps, ext);
  d1_.assign(l1, 0.0);
  a1_.assign(l1, 0.0);
}

double WaveletDenoiser::estimate_sigma(std::span<const double> x) {
  const WaveletFilters& f = (estimator_ == NoiseEstimator::kHaarLevel1) ? haar() : db4();
  dwt(f, dwt_.extension(), x, a1_, d1_);
  for (double& d : d1_) d = std::fabs(d);
  return median_inplace(d1_) / 0.6745;
}

DenoiseResult WaveletDenoiser::denoise(std::span<const double> x, std::span<double> clean) {
  MARC_CHECK(x.size() == dwt_.signal_length() && clean.size() == x.size());
  DenoiseResult r;
  r.sigma = estimate_sigma(x);
  r.threshold = r.sigma * std::sqrt(2.0 * std::log(static_cast<double>(x.size())));
  dwt_.decompose(x);
  for (int l = 1; l <= dwt_.levels(); ++l) {
    for (double& c : dwt_.detail(l)) c = soft_threshold(c, r.threshold);
  }
  dwt_.reconstruct(clean);
  return r;
}

}  // namespace marc::brains
