// Both backends' decoders over a fixed corpus of malformed samples of every topic type
// (tests/support/cdr_corpus.hpp), with no network: bus::decode runs what a reader of that
// vendor runs on a payload. Nothing may crash or throw; what the corpus marks as malformed must
// never come out as a valid sample; the valid sample must come out equal on both.
#include <gtest/gtest.h>

#include <map>
#include <string>

#include "marc/bus/bus.hpp"
#include "support/cdr_corpus.hpp"

using namespace marc;
using bus::Vendor;

namespace {

struct Outcome {
  bool decoded = false;
  bool valid = false;
  std::string why;
};

Outcome run(Vendor v, const types::TypeEntry& e, const test::Mutant& m, const void* original) {
  Outcome o;
  void* s = e.create();
  o.decoded = bus::decode(v, e, m.bytes.data(), m.bytes.size(), s, &o.why);
  o.valid = o.decoded && e.validate(s, &o.why);
  if (m.expect == test::Expect::kValid && o.valid && !e.equal(s, original)) {
    o.valid = false;
    o.why = "decoded to a different sample";
  }
  e.destroy(s);
  return o;
}

}  // namespace

class DecodeFuzz : public testing::TestWithParam<Vendor> {};

TEST_P(DecodeFuzz, NoMalformedSampleOfAnyTypeComesOutValidAndNoneCrashes) {
  const Vendor v = GetParam();
  std::map<test::Expect, int> seen;
  std::map<test::Expect, int> refused;
  for (const auto& e : types::type_registry()) {
    void* original = e.create();
    e.fill(original, 1);
    for (const auto& m : test::make_corpus(e, 1)) {
      SCOPED_TRACE(std::string(e.name) + ": " + m.name);
      const Outcome o = run(v, e, m, original);
      ++seen[m.expect];
      if (!o.valid) ++refused[m.expect];
      switch (m.expect) {
        case test::Expect::kValid:
          EXPECT_TRUE(o.valid) << o.why;
          break;
        case test::Expect::kReject:
          EXPECT_FALSE(o.valid);
          break;
        case test::Expect::kRejectFast:
          if (v == Vendor::kFastDds) {
            EXPECT_FALSE(o.valid);
          }
          break;
        case test::Expect::kNoCrash:
          break;
      }
    }
    e.destroy(original);
  }
  std::printf(
      "%s: valid %d/%d decoded; malformed %d/%d refused; fast-only %d/%d refused; "
      "random %d/%d refused\n",
      std::string(bus::to_string(v)).c_str(), seen[test::Expect::kValid] - refused[test::Expect::kValid],
      seen[test::Expect::kValid], refused[test::Expect::kReject], seen[test::Expect::kReject],
      refused[test::Expect::kRejectFast], seen[test::Expect::kRejectFast], refused[test::Expect::kNoCrash],
      seen[test::Expect::kNoCrash]);
  EXPECT_EQ(seen[test::Expect::kValid], static_cast<int>(types::type_registry().size()));
}

TEST_P(DecodeFuzz, AnUndecodableSampleSaysWhy) {
  const Vendor v = GetParam();
  const auto& e = types::entry_of<estimation::Reference>();
  estimation::Reference r;
  r.goal_reached(true);
  std::vector<std::uint8_t> b;
  ASSERT_TRUE(e.serialize(&r, b));
  std::size_t at = 0;
  for (const auto& f : e.cdr_layout(b.data(), b.size())) {
    if (f.path == "goal_reached") at = f.offset;
  }
  ASSERT_GT(at, 0u);
  b[at] = 7;
  estimation::Reference out;
  std::string why;
  EXPECT_FALSE(bus::decode(v, e, b.data(), b.size(), &out, &why));
  EXPECT_FALSE(why.empty());
  if (v == Vendor::kFastDds) {
    EXPECT_NE(why.find("goal_reached"), std::string::npos) << why;
  }
}

INSTANTIATE_TEST_SUITE_P(BothVendors, DecodeFuzz, testing::Values(Vendor::kFastDds, Vendor::kCycloneDds),
                         [](const testing::TestParamInfo<Vendor>& p) {
                           return p.param == Vendor::kFastDds ? std::string("FastDds") : std::string("CycloneDds");
                         });
