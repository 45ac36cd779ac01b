// Episodic direct policy search (issue 19 item 2): a (1+1) evolution strategy with the 1/5
// success rule over policy weights, judged by whole episodes instead of the one-step reward gate
// of eq. 4.6.
//
// Why: the thesis's update trains an agent toward its last explored action whenever the shared
// reward rose from one step to the next (ControlAgent::step). Under an actuator delay of k T_s
// an action's effect arrives k steps later, so that comparison credits the wrong action; on a
// weakened side the step-to-step rise is mostly the rover's own transient. Measured
// (docs/agents.md, "Faults that need a new controller"): relearning so from the running
// controller made MSE v 1.2-1.7 x worse on three gain faults and diverged under 40 T_s of delay.
// Here a candidate is the best weights plus sigma * N(0, I); it replaces the best only when its
// episode score (lower is better: the test MSE v + omega, the negative mean of the shared reward
// r = -(e_v^2 + e_omega^2)) is lower. Every `adapt_every` candidates sigma grows by `grow` when
// more than `target_success` of them were kept, else shrinks by `shrink` (Rechenberg's rule),
// bounded to [sigma_min, sigma_max].
//
// Multiagent: the search is separable by agent. Each control agent runs one over its own 25
// weights with its own seed; with the same scores and the same parameters, every agent keeps or
// drops its part of the candidate and adapts sigma identically, so the four agents together are
// one search over the whole controller without exchanging weights (the scores are what they
// already compute alike from the estimate and reference stream). No allocation after the
// constructor; deterministic for a seed.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "marc/brains/rng.hpp"

namespace marc::brains {

struct EpisodicSearchParams {
  double sigma = 0.05;  // initial perturbation std (weights, not normalised)
  double sigma_min = 1e-4;
  double sigma_max = 1.0;
  int adapt_every = 20;         // candidates per step-size decision
  double target_success = 0.2;  // the 1/5 rule
  double grow = 1.5;
  double shrink = 0.8;
  std::uint64_t seed = 1;
};

class EpisodicSearch {
 public:
  // `start`: the weights to improve on; `start_score`: their score (lower is better). Throws
  // std::invalid_argument on empty weights, a non-finite score or bad parameters (named).
  EpisodicSearch(std::span<const double> start, double start_score, const EpisodicSearchParams& p = {});

  // The next candidate's weights (valid until the next call of either function).
  std::span<const double> propose();
  // The score of the last proposed candidate; true when it became the best. A non-finite score
  // is a failed candidate. Throws std::logic_error without a proposal outstanding.
  bool report(double score);

  std::span<const double> best() const { return best_; }
  double best_score() const { return best_score_; }
  double sigma() const { return sigma_; }
  int candidates() const { return candidates_; }
  int kept() const { return kept_; }

 private:
  EpisodicSearchParams p_;
  Rng rng_;
  std::vector<double> best_;
  std::vector<double> candidate_;
  double best_score_;
  double sigma_;
  bool outstanding_ = false;
  int candidates_ = 0;
  int kept_ = 0;
  int window_kept_ = 0;
};

}  // namespace marc::brains
