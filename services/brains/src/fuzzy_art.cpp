#include "marc/brains/fuzzy_art.hpp"

#include <algorithm>
#include <stdexcept>
#include "marc/base/check.hpp"

namespace marc::brains {

void complement_code(std::span<const double> a, std::span<double> out) {
  MARC_CHECK(out.size() == 2 * a.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    const double v = std::clamp(a[i], 0.0, 1.0);
    out[i] = v;
    out[a.size() + i] = 1.0 - v;
  }
}

FuzzyArt::FuzzyArt(const FuzzyArtParams& params) : params_(params), dim_(2 * params.num_features) {
  if (params.num_features == 0) throw std::invalid_argument("FuzzyArt: num_features must be > 0");
  if (!(params.alpha > 0.0)) throw std::invalid_argument("FuzzyArt: alpha must be > 0");
  if (!(params.rho > 0.0 && params.rho <= 1.0)) {
    throw std::invalid_argument("FuzzyArt: vigilance rho must be in (0, 1]");
  }
  if (!(params.beta > 0.0 && params.beta <= 1.0)) {
    throw std::invalid_argument("FuzzyArt: beta must be in (0, 1]");
  }
  if (params.max_categories == 0) throw std::invalid_argument("FuzzyArt: max_categories > 0");
  weights_.assign(params.max_categories * dim_, 1.0);
}

std::span<const double> FuzzyArt::weight(int category) const {
  MARC_CHECK(category >= 1 && static_cast<std::size_t>(category) <= num_categories_);
  return std::span<const double>(weights_).subspan(static_cast<std::size_t>(category - 1) * dim_, dim_);
}

namespace {
double l1_min(std::span<const double> a, std::span<const double> b) {
  double s = 0.0;
  for (std::size_t i = 0; i < a.size(); ++i) s += a[i] < b[i] ? a[i] : b[i];
  return s;
}
double l1(std::span<const double> a) {
  double s = 0.0;
  for (double v : a) s += v;
  return s;
}
}  // namespace

double FuzzyArt::match(std::span<const double> input, int category) const {
  const double norm = l1(input);
  return norm > 0.0 ? l1_min(input, weight(category)) / norm : 1.0;
}

double FuzzyArt::choice(std::span<const double> input, int category) const {
  const auto w = weight(category);
  return l1_min(input, w) / (params_.alpha + l1(w));
}

// Searching in descending T_j (ties: lower index) and stopping at the first category that
// passes vigilance picks the same category as the arg max of T_j over the categories that
// pass: one pass, no sort, no scratch.
int FuzzyArt::search(std::span<const double> input) const {
  MARC_CHECK(input.size() == dim_);
  const double norm = l1(input);
  int best = -1;
  double best_choice = 0.0;
  for (std::size_t j = 0; j < num_categories_; ++j) {
    const auto w = std::span<const double>(weights_).subspan(j * dim_, dim_);
    const double inter = l1_min(input, w);
    const double match = norm > 0.0 ? inter / norm : 1.0;
    if (match < params_.rho) continue;
    const double t = inter / (params_.alpha + l1(w));
    if (best < 0 || t > best_choice) {
      best = static_cast<int>(j);
      best_choice = t;
    }
  }
  return best;
}

int FuzzyArt::classify(std::span<const double> input) const {
  const int j = search(input);
  return j < 0 ? kNoCategory : j + 1;
}

int FuzzyArt::learn(std::span<const double> input) {
  const int j = search(input);
  if (j >= 0) {
    double* w = weights_.data() + static_cast<std::size_t>(j) * dim_;
    const double b = params_.beta;
    for (std::size_t i = 0; i < dim_; ++i) {
      const double m = input[i] < w[i] ? input[i] : w[i];
      w[i] = b * m + (1.0 - b) * w[i];
    }
    return j + 1;
  }
  if (num_categories_ >= params_.max_categories) return kNoCategory;
  double* w = weights_.data() + num_categories_ * dim_;
  std::copy(input.begin(), input.end(), w);  // fast commit: w_new = I ∧ 1 = I
  ++num_categories_;
  return static_cast<int>(num_categories_);
}

FuzzyArtSnapshot FuzzyArt::snapshot() const {
  FuzzyArtSnapshot s;
  s.params = params_;
  s.num_categories = static_cast<std::uint32_t>(num_categories_);
  s.weights.assign(weights_.begin(), weights_.begin() + static_cast<std::ptrdiff_t>(num_categories_ * dim_));
  return s;
}

void FuzzyArt::restore(const FuzzyArtSnapshot& s) {
  if (s.params.num_features != params_.num_features || s.num_categories > s.params.max_categories ||
      s.weights.size() != static_cast<std::size_t>(s.num_categories) * dim_) {
    throw std::invalid_argument("FuzzyArt::restore: snapshot sizes do not match the network");
  }
  FuzzyArt fresh(s.params);  // validates the parameters
  *this = std::move(fresh);
  std::copy(s.weights.begin(), s.weights.end(), weights_.begin());
  num_categories_ = s.num_categories;
}

}  // namespace marc::brains
