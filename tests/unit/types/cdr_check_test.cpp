// cdr_check: the structural check every received sample passes before a deserialiser sees it.
#include <gtest/gtest.h>

#include <fastcdr/Cdr.h>
#include <fastcdr/FastBuffer.h>

#include <string>
#include <vector>

#include "marc/types/types.hpp"
#include "support/cdr_corpus.hpp"

using namespace marc;

namespace {

std::vector<std::uint8_t> bytes_of(const estimation::Reference& r) {
  std::vector<std::uint8_t> b;
  EXPECT_TRUE(types::entry_of<estimation::Reference>().serialize(&r, b));
  return b;
}

std::size_t offset_of(const std::vector<types::CdrField>& layout, const std::string& path) {
  for (const auto& f : layout) {
    if (f.path == path) return f.offset;
  }
  ADD_FAILURE() << "no field " << path << " in the layout";
  return 0;
}

}  // namespace

TEST(CdrCheck, AcceptsWhatOurWriterMakesForEveryTypeAndLaysOutEveryBoolAndLength) {
  for (const auto& e : types::type_registry()) {
    for (std::uint64_t seed = 0; seed < 4; ++seed) {
      SCOPED_TRACE(std::string(e.name) + " seed " + std::to_string(seed));
      const auto b = test::valid_bytes(e, seed);
      std::string why;
      EXPECT_TRUE(e.check_cdr(b.data(), b.size(), &why)) << why;
      const auto layout = e.cdr_layout(b.data(), b.size());
      ASSERT_FALSE(layout.empty());
      for (const auto& f : layout) {
        EXPECT_LT(f.offset + f.size, b.size() + 1) << f.path;
        EXPECT_FALSE(f.path.empty());
      }
    }
  }
}

TEST(CdrCheck, ABoolByteOfSevenIsNamedAndFastcdrWouldThrowOnIt) {
  estimation::Reference r;
  r.goal_reached(true);
  auto b = bytes_of(r);
  const auto at = offset_of(types::entry_of<estimation::Reference>().cdr_layout(b.data(), b.size()), "goal_reached");
  ASSERT_EQ(b[at], 1);
  b[at] = 7;
  std::string why;
  EXPECT_FALSE(types::entry_of<estimation::Reference>().check_cdr(b.data(), b.size(), &why));
  EXPECT_NE(why.find("field 'goal_reached' = 7: a boolean byte must be 0 or 1"), std::string::npos) << why;
  // What the check stands in front of: fastcdr throws from inside the vendor's reader.
  estimation::Reference out;
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(b.data()), b.size());
  eprosima::fastcdr::Cdr des(fb, eprosima::fastcdr::Cdr::DEFAULT_ENDIAN, eprosima::fastcdr::Cdr::DDS_CDR);
  des.read_encapsulation();
  EXPECT_ANY_THROW(out.deserialize(des));
  // And the registry's decoder, which runs the check first, refuses without throwing.
  EXPECT_FALSE(types::entry_of<estimation::Reference>().deserialize(b.data(), b.size(), &out));
}

TEST(CdrCheck, SequenceAndStringLengthsPastTheirBoundOrThePayloadAreRefusedBeforeAnyAllocation) {
  monitor::MonitorSnapshot snap;
  types::fill_pattern(snap, 3);
  const auto& e = types::entry_of<monitor::MonitorSnapshot>();
  std::vector<std::uint8_t> b;
  ASSERT_TRUE(e.serialize(&snap, b));
  const auto layout = e.cdr_layout(b.data(), b.size());
  const auto at = offset_of(layout, "networks");
  std::string why;
  test::put_u32(b, at, 8);  // bound 7
  EXPECT_FALSE(e.check_cdr(b.data(), b.size(), &why));
  EXPECT_NE(why.find("field 'networks': sequence of 8 elements, bound is 7"), std::string::npos) << why;
  test::put_u32(b, at, 0xffffffffu);
  monitor::MonitorSnapshot out;
  EXPECT_FALSE(e.deserialize(b.data(), b.size(), &out));  // not a 2^32-element resize()

  agents::AgentStatus st;
  types::fill_pattern(st, 1);
  const auto& se = types::entry_of<agents::AgentStatus>();
  std::vector<std::uint8_t> sb;
  ASSERT_TRUE(se.serialize(&st, sb));
  const auto id_at = offset_of(se.cdr_layout(sb.data(), sb.size()), "agent_id");
  test::put_u32(sb, id_at, 200);  // string<32>: the 199 characters of issue 23's table
  EXPECT_FALSE(se.check_cdr(sb.data(), sb.size(), &why));
  EXPECT_NE(why.find("field 'agent_id': string of 199 characters, bound is 32"), std::string::npos) << why;
}

TEST(CdrCheck, HeaderTruncationAndTrailingBytesAreRefusedWithTheirReason) {
  estimation::Reference r;
  const auto good = bytes_of(r);
  const auto& e = types::entry_of<estimation::Reference>();
  std::string why;
  EXPECT_FALSE(e.check_cdr(good.data(), 3, &why));
  EXPECT_NE(why.find("shorter than the 4-byte encapsulation header"), std::string::npos) << why;
  auto pl = good;
  pl[1] = 0x03;
  EXPECT_FALSE(e.check_cdr(pl.data(), pl.size(), &why));
  EXPECT_NE(why.find("encapsulation 0x0003"), std::string::npos) << why;
  EXPECT_FALSE(e.check_cdr(good.data(), good.size() - 1, &why));
  EXPECT_NE(why.find("truncated"), std::string::npos) << why;
  auto longer = good;
  longer.insert(longer.end(), 7, 0);  // alignment padding: accepted
  EXPECT_TRUE(e.check_cdr(longer.data(), longer.size(), &why)) << why;
  longer.push_back(0);
  EXPECT_FALSE(e.check_cdr(longer.data(), longer.size(), &why));
  EXPECT_NE(why.find("8 bytes after the sample's last field"), std::string::npos) << why;
}

TEST(CdrCheck, BigEndianSamplesAreReadWithTheirOwnByteOrder) {
  // A CDR_BE sample (as a big-endian peer sends it) of a GpsSample: step, sim_time, position.
  sensors::GpsSample g;
  types::fill_pattern(g, 2);
  std::vector<std::uint8_t> be(4 + 64, 0);
  eprosima::fastcdr::FastBuffer fb(reinterpret_cast<char*>(be.data()), be.size());
  eprosima::fastcdr::Cdr ser(fb, eprosima::fastcdr::Cdr::BIG_ENDIANNESS, eprosima::fastcdr::Cdr::DDS_CDR);
  ser.serialize_encapsulation();
  g.serialize(ser);
  be.resize(ser.getSerializedDataLength());
  const auto& e = types::entry_of<sensors::GpsSample>();
  std::string why;
  EXPECT_TRUE(e.check_cdr(be.data(), be.size(), &why)) << why;
  sensors::GpsSample out;
  ASSERT_TRUE(e.deserialize(be.data(), be.size(), &out));
  EXPECT_TRUE(out == g);
}

TEST(CdrCheck, TheCorpusTargetedMutationsAreAllRefusedByTheRegistryDecoderOrValidation) {
  std::size_t targeted = 0;
  for (const auto& e : types::type_registry()) {
    for (const auto& m : test::make_corpus(e)) {
      SCOPED_TRACE(std::string(e.name) + ": " + m.name);
      void* s = e.create();
      const bool decoded = e.deserialize(m.bytes.data(), m.bytes.size(), s);
      const bool valid = decoded && e.validate(s, nullptr);
      if (m.expect == test::Expect::kValid) {
        EXPECT_TRUE(valid);
      } else if (m.expect == test::Expect::kReject || m.expect == test::Expect::kRejectFast) {
        ++targeted;
        EXPECT_FALSE(valid);  // our decoder is the Fast DDS one: fastddsgen + cdr_check
      }
      e.destroy(s);
    }
  }
  EXPECT_GT(targeted, 250u);
}
