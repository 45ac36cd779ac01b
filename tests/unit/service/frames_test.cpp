// FrameAssembler: the sensor samples of a step gathered from three topics, in any order, however
// far ahead of the consumer they arrive, or from the readings of the step's tick; consumed steps
// are forgotten and their late samples dropped.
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

// The tick's readings: exactly the modules its samples_mask names, the others left invalid.
TEST(FrameAssembler, ATickGivesTheReadingsItsMaskNamesAndNoOthers) {
  service::FrameAssembler f;
  sensors::PlantTick t;
  t.stamp().step(12);
  t.samples_mask(0x15);  // encoders 1 and 3, GPS; not encoders 2 and 4, not the INS
  t.enc_omega({1.5, 2.5, 3.5, 4.5});
  t.gps_position({10.0, 20.0, 0.5});
  t.ins_position({7.0, 8.0, 9.0});
  t.ins_heading(0.25);
  f.add(t);
  ASSERT_TRUE(f.complete(12, 0x15));
  EXPECT_FALSE(f.complete(12, 0x3f));
  const auto& fr = f.at(12).frame;
  EXPECT_TRUE(fr.enc[0].valid);
  EXPECT_EQ(fr.enc[0].omega, 1.5);
  EXPECT_FALSE(fr.enc[1].valid);
  EXPECT_TRUE(fr.enc[2].valid);
  EXPECT_EQ(fr.enc[2].omega, 3.5);
  EXPECT_FALSE(fr.enc[3].valid);
  EXPECT_TRUE(fr.gps.valid);
  EXPECT_EQ(fr.gps.enu.y(), 20.0);
  EXPECT_FALSE(fr.ins.valid);
  // The same frame as from the per-sensor samples of that step.
  service::FrameAssembler g;
  g.add(enc(12, 1, 1.5));
  g.add(enc(12, 3, 3.5));
  sensors::GpsSample gps;
  gps.stamp().step(12);
  gps.position({10.0, 20.0, 0.5});
  g.add(gps);
  ASSERT_TRUE(g.complete(12, 0x15));
  const auto& gr = g.at(12).frame;
  for (std::size_t k = 0; k < 4; ++k) {
    EXPECT_EQ(gr.enc[k].valid, fr.enc[k].valid) << k;
    EXPECT_EQ(gr.enc[k].omega, fr.enc[k].omega) << k;
  }
  EXPECT_EQ(gr.gps.enu, fr.gps.enu);
  // Consumed: a re-sent tick of the step is dropped.
  f.consumed(12);
  f.add(t);
  EXPECT_FALSE(f.complete(12, 0x01));
}

}  // namespace
}  // namespace marc
