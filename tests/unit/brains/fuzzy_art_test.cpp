#include "marc/brains/fuzzy_art.hpp"

#include <gtest/gtest.h>

#include <array>
#include <random>
#include <vector>

namespace marc::brains {
namespace {

std::array<double, 2> cc(double a) { return {a, 1.0 - a}; }

// Hand-worked example, M = 1, alpha = 0.1, rho = 0.8, beta = 1, at most 3 categories.
// |I| = 1 for every complement-coded 1-D input, so match = |I ∧ w|.
TEST(FuzzyArt, HandWorkedExample) {
  FuzzyArt art({.num_features = 1, .alpha = 0.1, .rho = 0.8, .beta = 1.0, .max_categories = 3});
  // 1) I = (0.2, 0.8): no category yet -> commit 1, w1 = (0.2, 0.8)
  EXPECT_EQ(art.learn(cc(0.2)), 1);
  // 2) I = (0.3, 0.7): |I∧w1| = 0.2 + 0.7 = 0.9, T1 = 0.9 / 1.1 = 0.8182, match 0.9 >= 0.8
  //    -> resonance, w1 = I∧w1 = (0.2, 0.7)  (the box [0.2, 0.3])
  EXPECT_NEAR(art.choice(cc(0.3), 1), 0.9 / 1.1, 1e-12);
  EXPECT_EQ(art.learn(cc(0.3)), 1);
  EXPECT_DOUBLE_EQ(art.weight(1)[0], 0.2);
  EXPECT_DOUBLE_EQ(art.weight(1)[1], 0.7);
  // 3) I = (0.9, 0.1): match1 = 0.2 + 0.1 = 0.3 < 0.8 -> commit 2, w2 = (0.9, 0.1)
  EXPECT_EQ(art.learn(cc(0.9)), 2);
  // 4) I = (0.35, 0.65): T1 = (0.2 + 0.65) / (0.1 + 0.9) = 0.85, T2 = (0.35 + 0.1) / 1.1 =
  //    0.4091 -> try 1 first, match 0.85 >= 0.8 -> w1 = (0.2, 0.65)
  EXPECT_NEAR(art.choice(cc(0.35), 1), 0.85, 1e-12);
  EXPECT_NEAR(art.choice(cc(0.35), 2), 0.45 / 1.1, 1e-12);
  EXPECT_EQ(art.learn(cc(0.35)), 1);
  EXPECT_DOUBLE_EQ(art.weight(1)[1], 0.65);
  // 5) I = (0.55, 0.45): T1 = 0.65 / 0.95 = 0.684, T2 = 0.65 / 1.1 = 0.591;
  //    match1 = 0.65, match2 = 0.65, both < 0.8 -> commit 3
  EXPECT_NEAR(art.match(cc(0.55), 1), 0.65, 1e-12);
  EXPECT_NEAR(art.match(cc(0.55), 2), 0.65, 1e-12);
  EXPECT_EQ(art.learn(cc(0.55)), 3);
  EXPECT_EQ(art.num_categories(), 3u);
  // 6) I = (0, 1): match 0.65, 0.1, 0.45 -> none; full -> -1, nothing learned
  const auto before = art.snapshot();
  EXPECT_EQ(art.learn(cc(0.0)), kNoCategory);
  EXPECT_EQ(art.num_categories(), 3u);
  EXPECT_EQ(art.snapshot().weights, before.weights);
  // classify does not learn
  EXPECT_EQ(art.classify(cc(0.25)), 1);
  EXPECT_EQ(art.classify(cc(0.0)), kNoCategory);
}

// Slow learning: beta = 0.5 moves w halfway toward I ∧ w.
TEST(FuzzyArt, SlowLearning) {
  FuzzyArt art({.num_features = 1, .alpha = 0.1, .rho = 0.8, .beta = 0.5, .max_categories = 4});
  EXPECT_EQ(art.learn(cc(0.2)), 1);  // fast commit: w1 = (0.2, 0.8)
  EXPECT_EQ(art.learn(cc(0.3)), 1);  // I∧w1 = (0.2, 0.7) -> w1 = (0.2, 0.75)
  EXPECT_DOUBLE_EQ(art.weight(1)[0], 0.2);
  EXPECT_DOUBLE_EQ(art.weight(1)[1], 0.75);
}

// Search with reset: the best choice resonates, or every category is reset and a new one
// is committed (learned with rho = 0.5, then searched with rho = 0.7).
// M = 1, alpha = 0.1, rho = 0.7. w1 = box [0.1, 0.6] = (0.1, 0.4), w2 = point 0.9 = (0.9, 0.1).
// I = (0.75, 0.25): |I∧w1| = 0.1 + 0.25 = 0.35, T1 = 0.35 / 0.6 = 0.583;
// |I∧w2| = 0.75 + 0.1 = 0.85, T2 = 0.85 / 1.1 = 0.773 -> 2 first, match2 = 0.85 >= 0.7 -> 2.
// I = (0.45, 0.55): T1 = (0.1 + 0.4) / 0.6 = 0.833, match1 = 0.5 < 0.7 -> reset;
// T2 = (0.45 + 0.1) / 1.1 = 0.5, match2 = 0.55 < 0.7 -> reset; commit 3.
TEST(FuzzyArt, SearchInDescendingChoiceWithReset) {
  FuzzyArt art({.num_features = 1, .alpha = 0.1, .rho = 0.5, .beta = 1.0, .max_categories = 4});
  EXPECT_EQ(art.learn(cc(0.1)), 1);
  EXPECT_EQ(art.learn(cc(0.6)), 1);  // match 0.1 + 0.4 = 0.5 >= 0.5 -> box [0.1, 0.6]
  EXPECT_EQ(art.learn(cc(0.9)), 2);  // match 0.1 + 0.1 = 0.2
  FuzzyArtSnapshot s = art.snapshot();
  s.params.rho = 0.7;
  FuzzyArt strict(s.params);
  strict.restore(s);
  EXPECT_NEAR(strict.choice(cc(0.75), 1), 0.35 / 0.6, 1e-12);
  EXPECT_NEAR(strict.choice(cc(0.75), 2), 0.85 / 1.1, 1e-12);
  EXPECT_EQ(strict.classify(cc(0.75)), 2);
  EXPECT_NEAR(strict.choice(cc(0.45), 1), 0.5 / 0.6, 1e-12);
  EXPECT_EQ(strict.learn(cc(0.45)), 3);
}

// Order matters only when several categories pass vigilance or the best choice fails it.
// M = 1, alpha = 0.1. w1 = point 0.45 = (0.45, 0.55), w2 = box [0.4, 0.6] = (0.4, 0.4).
// I = (0.5, 0.5): |I∧w1| = 0.95, T1 = 0.95 / 1.1 = 0.864, match1 = 0.95;
//                 |I∧w2| = 0.8,  T2 = 0.8 / 0.9 = 0.889,  match2 = 0.8.
// rho = 0.7: both pass, T2 > T1 -> 2 (index order or best match would give 1).
// rho = 0.9: 2 is tried first and reset, 1 resonates (stopping at the best choice would commit).
TEST(FuzzyArt, HighestChoiceWinsAndResetContinuesTheSearch) {
  FuzzyArtSnapshot s{.params = {.num_features = 1, .alpha = 0.1, .rho = 0.7, .beta = 1.0, .max_categories = 4},
                     .num_categories = 2,
                     .weights = {0.45, 0.55, 0.4, 0.4}};
  FuzzyArt loose(s.params);
  loose.restore(s);
  EXPECT_NEAR(loose.choice(cc(0.5), 1), 0.95 / 1.1, 1e-12);
  EXPECT_NEAR(loose.choice(cc(0.5), 2), 0.8 / 0.9, 1e-12);
  EXPECT_EQ(loose.classify(cc(0.5)), 2);
  s.params.rho = 0.9;
  FuzzyArt strict(s.params);
  strict.restore(s);
  EXPECT_EQ(strict.classify(cc(0.5)), 1);
  EXPECT_EQ(strict.learn(cc(0.5)), 1);
  EXPECT_EQ(strict.num_categories(), 2u);
}

TEST(FuzzyArt, FastLearningIsStableOnRepresentation) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  FuzzyArt art({.num_features = 3, .alpha = 0.001, .rho = 0.8, .beta = 1.0, .max_categories = 200});
  std::vector<std::array<double, 6>> inputs(100);
  for (auto& in : inputs) {
    const std::array<double, 3> a{u(gen), u(gen), u(gen)};
    complement_code(a, in);
  }
  for (const auto& in : inputs) ASSERT_NE(art.learn(in), kNoCategory);
  const std::size_t n1 = art.num_categories();
  // second pass may still shrink boxes (fast learning converges in a few epochs) but the
  // category count may not grow once every input has been coded; third pass: fixed point
  for (int epoch = 0; epoch < 2; ++epoch) {
    for (const auto& in : inputs) (void)art.learn(in);
  }
  EXPECT_EQ(art.num_categories(), n1);
  const auto w = art.snapshot().weights;
  for (const auto& in : inputs) (void)art.learn(in);
  EXPECT_EQ(art.snapshot().weights, w) << "weights changed after convergence";
  EXPECT_GT(n1, 1u);
}

TEST(FuzzyArt, SnapshotRestoreRoundTrip) {
  FuzzyArt a({.num_features = 2, .alpha = 0.01, .rho = 0.9, .beta = 1.0, .max_categories = 5});
  std::array<double, 4> in{};
  for (double v : {0.1, 0.5, 0.9}) {
    complement_code(std::array<double, 2>{v, 1 - v}, in);
    (void)a.learn(in);
  }
  FuzzyArt b({.num_features = 2});
  b.restore(a.snapshot());
  EXPECT_EQ(b.num_categories(), a.num_categories());
  EXPECT_EQ(b.snapshot().weights, a.snapshot().weights);
  complement_code(std::array<double, 2>{0.52, 0.47}, in);
  EXPECT_EQ(b.classify(in), a.classify(in));
  FuzzyArtSnapshot bad = a.snapshot();
  bad.weights.pop_back();
  EXPECT_THROW(b.restore(bad), std::invalid_argument);
}

TEST(FuzzyArt, RejectsBadParameters) {
  EXPECT_THROW(FuzzyArt({.num_features = 1, .rho = 0.0}), std::invalid_argument);
  EXPECT_THROW(FuzzyArt({.num_features = 1, .beta = 1.5}), std::invalid_argument);
  EXPECT_THROW(FuzzyArt({.num_features = 0}), std::invalid_argument);
}

}  // namespace
}  // namespace marc::brains
