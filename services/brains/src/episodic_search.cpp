#include "marc/brains/episodic_search.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace marc::brains {

EpisodicSearch::EpisodicSearch(std::span<const double> start, double start_score, const EpisodicSearchParams& p)
    : p_(p),
      rng_(p.seed),
      best_(start.begin(), start.end()),
      candidate_(start.size()),
      best_score_(start_score),
      sigma_(p.sigma) {
  const auto need = [](bool ok, const char* what) {
    if (!ok) throw std::invalid_argument(std::string("episodic search: ") + what);
  };
  need(!best_.empty(), "no weights to start from");
  need(std::all_of(best_.begin(), best_.end(), [](double w) { return std::isfinite(w); }),
       "the starting weights must be finite");
  need(std::isfinite(start_score), "the starting score must be finite (score the start first)");
  need(p.sigma_min > 0.0 && p.sigma_min <= p.sigma && p.sigma <= p.sigma_max,
       "need 0 < sigma_min <= sigma <= sigma_max");
  need(p.adapt_every >= 1, "adapt_every must be >= 1");
  need(p.target_success > 0.0 && p.target_success < 1.0, "target_success must be in (0, 1)");
  need(p.grow > 1.0 && p.shrink > 0.0 && p.shrink < 1.0, "need grow > 1 and 0 < shrink < 1");
}

std::span<const double> EpisodicSearch::propose() {
  for (std::size_t i = 0; i < best_.size(); ++i) candidate_[i] = best_[i] + sigma_ * rng_.gaussian();
  outstanding_ = true;
  return candidate_;
}

bool EpisodicSearch::report(double score) {
  if (!outstanding_) throw std::logic_error("episodic search: report() without a proposed candidate");
  outstanding_ = false;
  ++candidates_;
  const bool better = std::isfinite(score) && score < best_score_;
  if (better) {
    best_.swap(candidate_);
    best_score_ = score;
    ++kept_;
    ++window_kept_;
  }
  if (candidates_ % p_.adapt_every == 0) {
    const double rate = static_cast<double>(window_kept_) / p_.adapt_every;
    sigma_ = std::clamp(sigma_ * (rate > p_.target_success ? p_.grow : p_.shrink), p_.sigma_min, p_.sigma_max);
    window_kept_ = 0;
  }
  return better;
}

}  // namespace marc::brains
