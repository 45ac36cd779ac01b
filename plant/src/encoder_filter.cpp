#include "marc/plant/encoder_filter.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>

namespace marc::plant {

void SideEncoderFilter::configure(double q, double r1, double r2, double p0, double p_max) {
  q_ = q;
  r_ = {r1, r2};
  p0_ = p0;
  p_max_ = p_max;
  reset(0.0);
}

void SideEncoderFilter::reset(double x0) {
  x_ = x0;
  p_ = p0_;
}

void SideEncoderFilter::step(double z1, bool valid1, double z2, bool valid2) {
  // Predict: x- = x+, P- = P+ + Q.
  double p = std::min(p_ + q_, p_max_);
  double info = 1.0 / p;
  double innov = 0.0;
  if (valid1) {
    info += 1.0 / r_[0];
    innov += (z1 - x_) / r_[0];
  }
  if (valid2) {
    info += 1.0 / r_[1];
    innov += (z2 - x_) / r_[1];
  }
  p_ = 1.0 / info;
  x_ += p_ * innov;
}

namespace {
void check_r(double r, const char* what) {
  if (!(r > 0.0)) {  // also rejects NaN
    throw std::invalid_argument(std::string("encoder filter: ") + what +
                                " must be > 0 (use a very large value to exclude), got " +
                                std::to_string(r));
  }
}
}  // namespace

EncoderFusion::EncoderFusion(const EncoderFilterConfig& cfg) : cfg_(cfg) {
  for (double r : cfg.r) {
    check_r(r, "r");
  }
  check_r(cfg.q, "q");
  check_r(cfg.p0, "p0");
  check_r(cfg.p_max, "p_max");
  reset();
}

void EncoderFusion::reset() {
  left_.configure(cfg_.q, cfg_.r[0], cfg_.r[1], cfg_.p0, cfg_.p_max);
  right_.configure(cfg_.q, cfg_.r[2], cfg_.r[3], cfg_.p0, cfg_.p_max);
}

void EncoderFusion::step(const std::array<double, kWheels>& omega,
                         const std::array<bool, kWheels>& valid) {
  left_.step(omega[0], valid[0], omega[1], valid[1]);
  right_.step(omega[2], valid[2], omega[3], valid[3]);
}

void EncoderFusion::set_r(int encoder, double r) {
  if (encoder < 0 || encoder >= kWheels) {
    throw std::invalid_argument("encoder filter: encoder index must be 0..3, got " +
                                std::to_string(encoder));
  }
  check_r(r, "r");
  cfg_.r[static_cast<std::size_t>(encoder)] = r;
  (encoder < 2 ? left_ : right_).set_r(encoder % 2, r);
}

double EncoderFusion::r(int encoder) const { return (encoder < 2 ? left_ : right_).r(encoder % 2); }

}  // namespace marc::plant
