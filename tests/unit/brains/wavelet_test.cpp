// DWT / denoising against PyWavelets golden values generated in the test setup: the ctest
// fixture brains.pywt_golden runs gen_pywt_golden.py (Debian's python3-pywt) into the build dir
// and these tests read the file at run time (MARC_PYWT_GOLDEN).
#include "marc/brains/wavelet.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "support/alloc_counter.hpp"

namespace marc::brains {
namespace {

struct GoldenCase {
  std::string name;
  Extension ext = Extension::kSymmetric;
  std::size_t n = 0;
  int level = 0;
  std::vector<double> x;
  std::vector<std::vector<double>> coeffs;
  std::vector<double> rec;
  bool has_den = false;
  double sigma = 0, thr = 0;
  std::vector<double> den;
};

std::vector<double> parse_values(std::istringstream& is) {
  std::vector<double> v;
  double d;
  while (is >> d) v.push_back(d);
  return v;
}

constexpr const char* kGoldenMissing =
    " is missing: it is written by the ctest fixture test brains.pywt_golden (run the wavelet "
    "tests through ctest, or /usr/bin/python3 tests/unit/brains/gen_pywt_golden.py FILE; needs "
    "python3-pywt)";

std::vector<GoldenCase> load_golden() {
  std::vector<GoldenCase> cases;
  std::ifstream in(MARC_PYWT_GOLDEN);
  if (!in) return cases;
  std::string line;
  GoldenCase c;
  while (std::getline(in, line)) {
    std::istringstream is(line);
    std::string tag;
    is >> tag;
    if (tag == "case") {
      c = GoldenCase{};
      std::string mode;
      is >> c.name >> mode >> c.n >> c.level;
      c.ext = mode == "symmetric" ? Extension::kSymmetric : Extension::kPeriodization;
    } else if (tag == "x") {
      c.x = parse_values(is);
    } else if (tag == "c") {
      c.coeffs.push_back(parse_values(is));
    } else if (tag == "rec") {
      c.rec = parse_values(is);
    } else if (tag == "den") {
      c.has_den = true;
      is >> c.sigma >> c.thr;
      c.den = parse_values(is);
    } else if (tag == "end") {
      cases.push_back(c);
    }
  }
  return cases;
}

const std::vector<GoldenCase>& golden_cases() {
  static const std::vector<GoldenCase> g = load_golden();
  return g;
}

// Every golden test starts with ASSERT_GOLDEN(): no file (or one without cases) fails the test
// naming the file instead of comparing nothing.
#define ASSERT_GOLDEN()                                                      \
  ASSERT_FALSE(golden_cases().empty()) << "golden file " << MARC_PYWT_GOLDEN \
                                       << (std::ifstream(MARC_PYWT_GOLDEN) ? " has no cases" : kGoldenMissing)

TEST(Wavelet, Db4FilterBankIsOrthonormal) {
  const auto& f = db4();
  ASSERT_EQ(f.taps, 8u);
  double s_lo = 0, e_lo = 0, s_hi = 0;
  for (std::size_t k = 0; k < 8; ++k) {
    s_lo += f.dec_lo[k];
    e_lo += f.dec_lo[k] * f.dec_lo[k];
    s_hi += f.dec_hi[k];
  }
  EXPECT_NEAR(s_lo, std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(e_lo, 1.0, 1e-12);
  EXPECT_NEAR(s_hi, 0.0, 1e-12);
  // 4 vanishing moments: sum k^p dec_hi[k] = 0 for p = 0..3
  for (int p = 0; p < 4; ++p) {
    double m = 0;
    for (std::size_t k = 0; k < 8; ++k) m += std::pow(static_cast<double>(k), p) * f.dec_hi[k];
    EXPECT_NEAR(m, 0.0, 1e-9) << "moment " << p;
  }
}

TEST(Wavelet, DetailLengthsFor64Samples) {
  MultilevelDwt dwt(64, 4);
  EXPECT_EQ(dwt.detail(1).size(), 35u);
  EXPECT_EQ(dwt.detail(2).size(), 21u);
  EXPECT_EQ(dwt.detail(3).size(), 14u);
  EXPECT_EQ(dwt.detail(4).size(), 10u);
  EXPECT_EQ(dwt.approx().size(), 10u);
  MultilevelDwt per(64, 4, Extension::kPeriodization);
  EXPECT_EQ(per.detail(1).size(), 32u);
  EXPECT_EQ(per.detail(4).size(), 4u);
}

TEST(Wavelet, GoldenFileHasCases) {
  ASSERT_GOLDEN();
  EXPECT_GE(golden_cases().size(), 12u);
}

TEST(Wavelet, WavedecMatchesPyWavelets) {
  ASSERT_GOLDEN();
  for (const auto& c : golden_cases()) {
    SCOPED_TRACE(c.name + (c.ext == Extension::kSymmetric ? " symmetric" : " periodization"));
    MultilevelDwt dwt(c.n, c.level, c.ext);
    dwt.decompose(c.x);
    ASSERT_EQ(c.coeffs.size(), static_cast<std::size_t>(c.level) + 1);
    // pywt order: cA_L, cD_L, ..., cD_1
    for (std::size_t b = 0; b < c.coeffs.size(); ++b) {
      std::span<const double> mine = b == 0 ? std::span<const double>(dwt.approx())
                                            : std::span<const double>(dwt.detail(c.level + 1 - static_cast<int>(b)));
      ASSERT_EQ(mine.size(), c.coeffs[b].size()) << "block " << b;
      for (std::size_t i = 0; i < mine.size(); ++i) {
        EXPECT_NEAR(mine[i], c.coeffs[b][i], 1e-10 * (1.0 + std::fabs(c.coeffs[b][i])))
            << "block " << b << " index " << i;
      }
    }
  }
}

TEST(Wavelet, WaverecMatchesPyWaveletsAndReconstructsPerfectly) {
  ASSERT_GOLDEN();
  for (const auto& c : golden_cases()) {
    SCOPED_TRACE(c.name);
    MultilevelDwt dwt(c.n, c.level, c.ext);
    dwt.decompose(c.x);
    std::vector<double> out(c.n);
    dwt.reconstruct(out);
    for (std::size_t i = 0; i < c.n; ++i) {
      EXPECT_NEAR(out[i], c.rec[i], 1e-10 * (1.0 + std::fabs(c.rec[i])));
      EXPECT_NEAR(out[i], c.x[i], 1e-10 * (1.0 + std::fabs(c.x[i])));
    }
  }
}

TEST(Wavelet, DenoiseMatchesPyWaveletsReference) {
  ASSERT_GOLDEN();
  int checked = 0;
  for (const auto& c : golden_cases()) {
    if (!c.has_den || c.level != 4) continue;
    SCOPED_TRACE(c.name);
    WaveletDenoiser den(c.n, c.level);
    std::vector<double> clean(c.n);
    const DenoiseResult r = den.denoise(c.x, clean);
    EXPECT_NEAR(r.sigma, c.sigma, 1e-10 * (1 + c.sigma));
    EXPECT_NEAR(r.threshold, c.thr, 1e-10 * (1 + c.thr));
    for (std::size_t i = 0; i < c.n; ++i) EXPECT_NEAR(clean[i], c.den[i], 1e-9);
    ++checked;
  }
  EXPECT_GE(checked, 6);
}

TEST(Wavelet, PerfectReconstructionRandomLengths) {
  std::mt19937 gen(7);
  std::normal_distribution<double> nd;
  for (std::size_t n : {32u, 33u, 50u, 64u, 65u, 99u, 256u}) {
    for (int level = 1; level <= 4; ++level) {
      std::vector<double> x(n), out(n);
      for (double& v : x) v = nd(gen);
      MultilevelDwt dwt(n, level);
      dwt.decompose(x);
      dwt.reconstruct(out);
      for (std::size_t i = 0; i < n; ++i) ASSERT_NEAR(out[i], x[i], 1e-10) << n << " " << level;
    }
  }
}

TEST(Wavelet, DenoisingANoisySineReducesTheError) {
  std::mt19937 gen(11);
  std::normal_distribution<double> nd(0.0, 0.3);
  const std::size_t n = 256;
  std::vector<double> clean(n), noisy(n), out(n);
  for (std::size_t i = 0; i < n; ++i) {
    clean[i] = std::sin(2.0 * M_PI * static_cast<double>(i) / 64.0);
    noisy[i] = clean[i] + nd(gen);
  }
  WaveletDenoiser den(n, 4);
  const DenoiseResult r = den.denoise(noisy, out);
  double e_noisy = 0, e_out = 0;
  for (std::size_t i = 0; i < n; ++i) {
    e_noisy += (noisy[i] - clean[i]) * (noisy[i] - clean[i]);
    e_out += (out[i] - clean[i]) * (out[i] - clean[i]);
  }
  EXPECT_NEAR(r.sigma, 0.3, 0.08);
  EXPECT_LT(e_out, 0.35 * e_noisy) << "rmse noisy " << std::sqrt(e_noisy / n) << " denoised " << std::sqrt(e_out / n);
}

TEST(Wavelet, DenoiseDoesNotAllocate) {
  std::vector<double> x(64, 1.0), out(64);
  for (std::size_t i = 0; i < 64; ++i) x[i] = std::sin(0.3 * static_cast<double>(i));
  WaveletDenoiser den(64, 4);
  MultilevelDwt dwt(64, 4);
  marc::test::AllocationScope scope;
  (void)den.denoise(x, out);
  dwt.decompose(out);
  EXPECT_EQ(scope.allocations(), 0u);
}

}  // namespace
}  // namespace marc::brains
