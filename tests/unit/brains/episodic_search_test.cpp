// brains::EpisodicSearch (issue 19 item 2): the (1+1)-ES with the 1/5 rule finds the minimum of
// a bowl, keeps only what scores better (never a NaN), adapts its step, is deterministic for a
// seed, allocates nothing per candidate, and four per-agent searches told the same score agree
// on every decision (the multiagent form the fault sweep's relearning uses).
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <vector>

#include "marc/brains/episodic_search.hpp"
#include "support/alloc_counter.hpp"

namespace marc::brains {
namespace {

double bowl(std::span<const double> w) {
  double s = 0.0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    const double d = w[i] - 0.1 * static_cast<double>(i % 7);
    s += d * d;
  }
  return s;
}

TEST(EpisodicSearch, FindsTheMinimumOfABowlAndShrinksItsStep) {
  const std::vector<double> start(25, 1.0);
  EpisodicSearchParams p;
  p.sigma = 0.1;
  EpisodicSearch s(start, bowl(start), p);
  const double first = s.best_score();
  double last = first;
  for (int i = 0; i < 3000; ++i) {
    s.report(bowl(s.propose()));
    ASSERT_LE(s.best_score(), last) << "the best got worse at candidate " << i;
    last = s.best_score();
  }
  EXPECT_LT(s.best_score(), 1e-3 * first) << first << " -> " << s.best_score();
  EXPECT_LT(s.sigma(), p.sigma);
  EXPECT_EQ(s.candidates(), 3000);
  EXPECT_GT(s.kept(), 100);
  EXPECT_NEAR(bowl(s.best()), s.best_score(), 1e-12);
}

TEST(EpisodicSearch, KeepsOnlyABetterFiniteScoreAndAllocatesNothingPerCandidate) {
  const std::vector<double> start(10, 0.0);
  EpisodicSearch s(start, 1.0);
  (void)s.propose();
  EXPECT_FALSE(s.report(std::numeric_limits<double>::quiet_NaN()));
  (void)s.propose();
  EXPECT_FALSE(s.report(std::numeric_limits<double>::infinity()));
  (void)s.propose();
  EXPECT_FALSE(s.report(1.0));  // equal is not better
  EXPECT_EQ(std::vector<double>(s.best().begin(), s.best().end()), start);
  const auto c = s.propose();
  const std::vector<double> kept(c.begin(), c.end());
  EXPECT_TRUE(s.report(0.5));
  EXPECT_DOUBLE_EQ(s.best_score(), 0.5);
  EXPECT_EQ(std::vector<double>(s.best().begin(), s.best().end()), kept);
  EXPECT_THROW(s.report(0.0), std::logic_error);  // no proposal outstanding
  marc::test::AllocationScope scope;
  for (int i = 0; i < 100; ++i) {
    (void)s.propose();
    s.report(i % 2 == 0 ? 0.4 - 0.001 * i : 2.0);  // every other one better
  }
  EXPECT_EQ(scope.allocations(), 0u);
  EXPECT_EQ(s.kept(), 51);
}

TEST(EpisodicSearch, IsDeterministicAndFourAgentsToldTheSameScoreAgree) {
  // Four searches over 25 weights each (seeds apart), each told the score of the joint
  // candidate: they keep and drop together and their steps stay equal.
  const std::vector<double> start(100, 0.5);
  std::vector<EpisodicSearch> agents;
  for (std::uint64_t k = 0; k < 4; ++k) {
    EpisodicSearchParams p;
    p.seed = 40 + k;
    agents.emplace_back(std::span<const double>(start).subspan(25 * k, 25), bowl(start), p);
  }
  std::vector<double> joint(100);
  int kept = 0;
  for (int i = 0; i < 1500; ++i) {
    for (std::size_t k = 0; k < 4; ++k) {
      const auto w = agents[k].propose();
      std::copy(w.begin(), w.end(), joint.begin() + static_cast<std::ptrdiff_t>(25 * k));
    }
    const double score = bowl(joint);
    std::array<bool, 4> verdict{};
    for (std::size_t k = 0; k < 4; ++k) verdict[k] = agents[k].report(score);
    for (std::size_t k = 1; k < 4; ++k) ASSERT_EQ(verdict[k], verdict[0]) << "candidate " << i;
    kept += verdict[0] ? 1 : 0;
  }
  for (std::size_t k = 1; k < 4; ++k) {
    EXPECT_EQ(agents[k].sigma(), agents[0].sigma());
    EXPECT_EQ(agents[k].best_score(), agents[0].best_score());
  }
  EXPECT_GT(kept, 20);
  EXPECT_LT(agents[0].best_score(), 0.1 * bowl(start));
  // The same seeds give the same search.
  EpisodicSearchParams p;
  p.seed = 40;
  EpisodicSearch a(std::span<const double>(start).subspan(0, 25), 10.0, p);
  EpisodicSearch b(std::span<const double>(start).subspan(0, 25), 10.0, p);
  for (int i = 0; i < 50; ++i) {
    const auto x = a.propose();
    const auto y = b.propose();
    ASSERT_TRUE(std::equal(x.begin(), x.end(), y.begin()));
    a.report(bowl(x));
    b.report(bowl(y));
  }
}

TEST(EpisodicSearch, RefusesWhatItCannotStartFrom) {
  const std::vector<double> w(3, 0.0);
  EXPECT_THROW(EpisodicSearch(std::span<const double>(), 1.0), std::invalid_argument);
  EXPECT_THROW(EpisodicSearch(w, std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  const std::vector<double> bad{0.0, std::numeric_limits<double>::infinity()};
  EXPECT_THROW(EpisodicSearch(bad, 1.0), std::invalid_argument);
  EpisodicSearchParams p;
  p.sigma = 0.0;
  EXPECT_THROW(EpisodicSearch(w, 1.0, p), std::invalid_argument);
  p = {};
  p.shrink = 1.2;
  EXPECT_THROW(EpisodicSearch(w, 1.0, p), std::invalid_argument);
}

}  // namespace
}  // namespace marc::brains
