// FrameAssembler: the sensor samples of a step gathered from three topics, in any order, however
// far ahead of the consumer they arrive; consumed steps are forgotten and their late samples dropped.
#include <gtest/gtest.h>

#include "marc/service/frames.hpp"

namespace marc {
namespace {

sensors::EncoderSample enc(std::uint64_t n, int wheel, double omega) {
  sensors::EncoderSample e;
  e.stamp().step(n);
  e.wheel(static_cast<std::uint8_t>(wheel));
  e.omega(omega);
  return e;
}

TEST(FrameAssembler, StepsFarAheadOfTheConsumerAreAllKept) {
  service::FrameAssembler f;
  const std::uint8_t encoders = 0x0f;
  for (std::uint64_t n = 1; n <= 2000; ++n) {  // a lagging consumer: 2000 steps queued
    for (int w = 1; w <= 4; ++w) f.add(enc(n, w, static_cast<double>(n) + 0.1 * w));
  }
  for (std::uint64_t n = 1; n <= 2000; ++n) {
    ASSERT_TRUE(f.complete(n, encoders)) << n;
    EXPECT_EQ(f.at(n).frame.enc[2].omega, static_cast<double>(n) + 0.3);
    f.consumed(n);
  }
  EXPECT_EQ(f.dropped(), 0u);
}

TEST(FrameAssembler, ConsumedStepsAreForgottenAndTheirLateSamplesDropped) {
  service::FrameAssembler f;
  f.add(enc(5, 1, 1.0));
  EXPECT_FALSE(f.complete(5, 0x03));
  f.add(enc(5, 2, 2.0));
  EXPECT_TRUE(f.complete(5, 0x03));
  EXPECT_TRUE(f.complete(6, 0));  // nothing sampled at step 6
  f.consumed(5);
  f.add(enc(5, 1, 9.0));  // late: stale
  EXPECT_FALSE(f.complete(5, 0x01));
  f.add(enc(7, 1, 3.0));
  EXPECT_TRUE(f.complete(7, 0x01));
}

}  // namespace
}  // namespace marc
