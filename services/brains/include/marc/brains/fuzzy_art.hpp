// FuzzyART (Carpenter, Grossberg & Rosen 1991), thesis Table 3.1 / §5.3.
//   input        I = (a, 1 - a), a in [0,1]^M (complement coding, |I| = M)
//   choice       T_j = |I ∧ w_j| / (alpha + |w_j|)        (∧ = component-wise min, |.| = L1)
//   search       categories in descending T_j (ties: lower index first)
//   match        |I ∧ w_J| / |I| >= rho                     (vigilance)
//   learning     w_J <- beta (I ∧ w_J) + (1 - beta) w_J     (beta = 1: fast learning)
//   new category when none matches (w_new = I, "fast commit"); when max_categories are
//   committed and none matches the result is -1 (thesis §5.3) and nothing is learned.
// Categories are 1-based: the first category learned (the default, fault-free mode) is 1.
// The weights live in a buffer sized at construction: learn()/classify() never allocate.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace marc::brains {

struct FuzzyArtParams {
  std::size_t num_features = 1;    // M (the complement-coded input has 2M entries)
  double alpha = 0.001;            // choice parameter (> 0, small: prefer the tightest box)
  double rho = 0.75;               // vigilance in (0, 1]
  double beta = 1.0;               // learning rate in (0, 1]
  std::size_t max_categories = 8;  // committed categories at most
};

inline constexpr int kNoCategory = -1;  // "network full, input unlike every category"

// Plain value type of a network's state (maps 1:1 onto an IDL struct later).
struct FuzzyArtSnapshot {
  FuzzyArtParams params;
  std::uint32_t num_categories = 0;
  std::vector<double> weights;  // num_categories x 2M, row-major, category j at row j-1
};

// out = (a, 1 - a); a is clamped to [0, 1] first. out.size() == 2 a.size().
void complement_code(std::span<const double> a, std::span<double> out);

class FuzzyArt {
 public:
  explicit FuzzyArt(const FuzzyArtParams& params);

  // Classify I and learn (resonance updates the winner, no match commits a new category).
  // Returns the 1-based category, or kNoCategory when full.
  int learn(std::span<const double> input);
  // Classify without learning; returns the resonating category or kNoCategory.
  [[nodiscard]] int classify(std::span<const double> input) const;

  std::size_t num_categories() const { return num_categories_; }
  std::size_t input_size() const { return dim_; }
  const FuzzyArtParams& params() const { return params_; }
  std::span<const double> weight(int category) const;  // 1-based
  // Match |I ∧ w_j| / |I| and choice T_j of the given category (1-based), for diagnostics.
  double match(std::span<const double> input, int category) const;
  double choice(std::span<const double> input, int category) const;

  FuzzyArtSnapshot snapshot() const;
  // Throws std::invalid_argument when the snapshot's sizes are inconsistent.
  void restore(const FuzzyArtSnapshot& snapshot);
  void clear() { num_categories_ = 0; }

 private:
  // Returns the 0-based winner or -1 (no resonance among committed categories).
  int search(std::span<const double> input) const;

  FuzzyArtParams params_;
  std::size_t dim_;
  std::size_t num_categories_ = 0;
  std::vector<double> weights_;  // max_categories x dim_
};

}  // namespace marc::brains
