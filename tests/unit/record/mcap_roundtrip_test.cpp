// McapWriter -> McapReader: round trips with each compression, chunk boundaries, the summary
// and its statistics, metadata, info() and splitting.
#include <gtest/gtest.h>

#include <algorithm>
#include <map>

#include "marc/record/info.hpp"
#include "record_test_util.hpp"

namespace marc::record {
namespace {

using test::Got;
using test::payload;
using test::read_all;
using test::ScratchDir;

struct Written {
  std::vector<Got> messages;  // in write order
  std::map<std::uint16_t, std::uint64_t> per_channel;
};

// 3 channels on 2 schemas, interleaved at different rates; log times are not globally sorted
// (channel 3 lags by 1.5 ms), like a recorder with several readers.
Written write_sample(McapWriter& w, int n, std::size_t size_base) {
  const auto s1 = w.add_schema("m::A", "omgidl", "module m { struct A { long x; }; };");
  const auto s2 = w.add_schema("m::B", "omgidl", "module m { struct B { double y; }; };");
  const auto c1 = w.add_channel(s1, "/a", "cdr", {{"type", "m::A"}, {"qos", "reliable"}});
  const auto c2 = w.add_channel(s2, "/b", "cdr", {{"type", "m::B"}});
  const auto c3 = w.add_channel(s1, "/c", "cdr");
  Written out;
  std::uint32_t seq[4] = {0, 0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const std::uint64_t t = 1'700'000'000'000'000'000ULL + static_cast<std::uint64_t>(i) * 1'000'000;
    for (const auto c : {c1, c2, c3}) {
      if (c == c2 && i % 3 != 0) continue;
      const std::uint64_t lt = c == c3 ? t - 1'500'000 : t;
      const auto p = payload(c, seq[c], size_base + (seq[c] * 7) % 97);
      w.write(c, seq[c], lt, lt - 1000, p);
      out.messages.push_back({c, seq[c], lt, lt - 1000, p, "", ""});
      ++out.per_channel[c];
      ++seq[c];
    }
  }
  return out;
}

void expect_same(const std::vector<Got>& got, std::vector<Got> want) {
  std::stable_sort(want.begin(), want.end(), [](const Got& a, const Got& b) { return a.log_time < b.log_time; });
  ASSERT_EQ(got.size(), want.size());
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].log_time, want[i].log_time) << i;
    ASSERT_EQ(got[i].channel, want[i].channel) << i;
    ASSERT_EQ(got[i].sequence, want[i].sequence) << i;
    ASSERT_EQ(got[i].publish_time, want[i].publish_time) << i;
    ASSERT_EQ(got[i].data, want[i].data) << i;
  }
}

class RoundTrip : public ::testing::TestWithParam<Compression> {};

TEST_P(RoundTrip, ManyMessagesOnSeveralChannels) {
  ScratchDir dir("roundtrip");
  const auto file = dir / "a.mcap";
  WriterOptions opt;
  opt.compression = GetParam();
  opt.chunk_size = 64 * 1024;
  Written w;
  {
    McapWriter writer(file, opt);
    w = write_sample(writer, 3000, 150);
    writer.close();
  }
  McapReader r(file);
  EXPECT_TRUE(r.has_summary());
  EXPECT_FALSE(r.truncated());
  EXPECT_TRUE(r.problems().empty());
  EXPECT_EQ(r.header().profile, "");
  EXPECT_EQ(r.header().library.rfind("marc ", 0), 0U) << r.header().library;
  ASSERT_EQ(r.channels().size(), 3U);
  EXPECT_EQ(r.channels().at(1).topic, "/a");
  EXPECT_EQ(r.channels().at(1).metadata.at("qos"), "reliable");
  EXPECT_EQ(r.channels().at(2).message_encoding, "cdr");
  EXPECT_EQ(r.schemas().at(2).name, "m::B");
  EXPECT_EQ(r.schemas().at(2).encoding, "omgidl");
  EXPECT_GT(r.chunks().size(), 5U);
  for (const auto& c : r.chunks()) EXPECT_EQ(c.index.compression, compression_name(GetParam()));

  const auto got = read_all(r);
  expect_same(got, w.messages);
  for (const auto& g : got) {
    EXPECT_EQ(g.topic, g.channel == 1 ? "/a" : g.channel == 2 ? "/b" : "/c");
    EXPECT_EQ(g.schema, g.channel == 2 ? "m::B" : "m::A");
  }
  // File order gives the same set, each channel in its own sequence order.
  const auto in_file = read_all(r, ReadOrder::File);
  ASSERT_EQ(in_file.size(), w.messages.size());
  for (std::size_t i = 0; i < in_file.size(); ++i) {
    EXPECT_EQ(in_file[i].sequence, w.messages[i].sequence);
    EXPECT_EQ(in_file[i].channel, w.messages[i].channel);
  }
  EXPECT_TRUE(r.verify().empty());
}

INSTANTIATE_TEST_SUITE_P(Record, RoundTrip, ::testing::Values(Compression::Zstd, Compression::Lz4, Compression::None),
                         [](const auto& param_info) {
                           const auto n = compression_name(param_info.param);
                           return n.empty() ? std::string("none") : std::string(n);
                         });

TEST(Record, SummaryAndStatistics) {
  ScratchDir dir("stats");
  const auto file = dir / "s.mcap";
  Written w;
  Statistics writer_stats;
  {
    McapWriter writer(file, {.compression = Compression::Zstd, .chunk_size = 16 * 1024});
    w = write_sample(writer, 500, 100);
    writer.write_metadata({"marc.lost_samples", {{"/a", "0"}, {"/b", "12"}}});
    writer.write_metadata({"marc.recorder", {{"host", "h1"}, {"version", "0.1.0"}}});
    writer_stats = writer.statistics();
    writer.close();
  }
  McapReader r(file);
  ASSERT_TRUE(r.has_summary());
  const auto& st = r.statistics();
  EXPECT_EQ(st.message_count, w.messages.size());
  EXPECT_EQ(st.schema_count, 2);
  EXPECT_EQ(st.channel_count, 3U);
  EXPECT_EQ(st.metadata_count, 2U);
  EXPECT_EQ(st.attachment_count, 0U);
  EXPECT_EQ(st.chunk_count, r.chunks().size());
  EXPECT_EQ(st.channel_message_counts, w.per_channel);
  std::uint64_t lo = ~0ULL, hi = 0;
  for (const auto& m : w.messages) {
    lo = std::min(lo, m.log_time);
    hi = std::max(hi, m.log_time);
  }
  EXPECT_EQ(st.message_start_time, lo);
  EXPECT_EQ(st.message_end_time, hi);
  EXPECT_EQ(writer_stats.message_count, st.message_count);
  ASSERT_EQ(r.metadata().size(), 2U);
  EXPECT_EQ(r.metadata()[0].name, "marc.lost_samples");
  EXPECT_EQ(r.metadata()[0].entries.at("/b"), "12");

  // Chunk indexes agree with the chunks, are in file order and cover the messages.
  std::uint64_t prev_end = 0, total = 0;
  for (const auto& c : r.chunks()) {
    EXPECT_GT(c.index.chunk_start_offset, prev_end);
    prev_end = c.index.chunk_start_offset + c.index.chunk_length;
    EXPECT_LE(c.index.message_start_time, c.index.message_end_time);
    EXPECT_FALSE(c.index.message_index_offsets.empty());
    EXPECT_GT(c.index.message_index_length, 0U);
    EXPECT_NE(c.uncompressed_crc, 0U);
    total += c.index.uncompressed_size;
  }
  EXPECT_GT(total, w.messages.size() * 100);

  const auto bi = info(file);
  EXPECT_EQ(bi.message_count, w.messages.size());
  EXPECT_FALSE(bi.truncated);
  EXPECT_TRUE(bi.has_summary);
  ASSERT_EQ(bi.topics.size(), 3U);
  EXPECT_EQ(bi.topics[1].topic, "/b");
  EXPECT_EQ(bi.topics[1].type, "m::B");
  EXPECT_EQ(bi.topics[1].message_count, w.per_channel[2]);
  EXPECT_NEAR(bi.topics[0].rate_hz, 1000.0, 5.0);
  EXPECT_GT(bi.compression_ratio, 1.5);
  EXPECT_EQ(bi.chunks_by_compression.at("zstd"), bi.chunk_count);
  const std::string text = render_info(bi);
  EXPECT_NE(text.find("truncated:    no"), std::string::npos) << text;
  EXPECT_NE(text.find("/b"), std::string::npos) << text;
  EXPECT_NE(text.find("m::B"), std::string::npos) << text;
  EXPECT_NE(text.find("marc.lost_samples"), std::string::npos) << text;
  EXPECT_NE(text.find("2023-11-14 22:13:20"), std::string::npos) << text;
}

TEST(Record, MessagesBiggerThanTheChunkSize) {
  ScratchDir dir("bigmsg");
  const auto file = dir / "big.mcap";
  std::vector<Got> want;
  {
    McapWriter writer(file, {.compression = Compression::Lz4, .chunk_size = 1000});
    const auto s = writer.add_schema("m::Blob", "omgidl", "module m { struct Blob { sequence<octet> b; }; };");
    const auto c = writer.add_channel(s, "/blob", "cdr");
    for (std::uint32_t i = 0; i < 40; ++i) {
      const std::size_t size = i % 4 == 0 ? 5000 + i * 100 : (i % 4 == 1 ? 0 : 300);
      const auto p = payload(c, i, size);
      writer.write(c, i, 1000 + i, 1000 + i, p);
      want.push_back({c, i, 1000 + i, 1000 + i, p, "", ""});
    }
    writer.close();
  }
  McapReader r(file);
  EXPECT_FALSE(r.truncated());
  // Every chunk closes as soon as it holds >= 1000 bytes: a big message is a chunk on its own.
  EXPECT_GE(r.chunks().size(), 10U);
  for (const auto& ch : r.chunks()) {
    EXPECT_LT(ch.index.uncompressed_size, 1000U + 5000U + 4000U + 64U);
  }
  expect_same(read_all(r), want);
  const auto st = r.statistics();
  EXPECT_EQ(st.message_count, 40U);
}

TEST(Record, EmptyFileIsValid) {
  ScratchDir dir("empty");
  const auto file = dir / "e.mcap";
  {
    McapWriter writer(file);
    writer.close();
  }
  McapReader r(file);
  EXPECT_TRUE(r.has_summary());
  EXPECT_FALSE(r.truncated());
  EXPECT_EQ(r.statistics().message_count, 0U);
  EXPECT_TRUE(read_all(r).empty());
  EXPECT_NE(render_info(info(file)).find("messages:     0"), std::string::npos);
}

TEST(Record, WriterErrorsNameTheFile) {
  ScratchDir dir("errors");
  try {
    McapWriter w(dir / "no" / "such" / "dir.mcap");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("no/such/dir.mcap"), std::string::npos) << e.what();
  }
  McapWriter w(dir / "x.mcap");
  EXPECT_THROW(w.add_channel(7, "/t", "cdr"), Error);
  EXPECT_THROW(w.write(3, 0, 0, 0, nullptr, 0), Error);
  const auto c = w.add_channel(0, "/t", "cdr", {}, 5);
  EXPECT_EQ(c, 5);
  EXPECT_THROW(w.add_channel(0, "/u", "cdr", {}, 5), Error);
}

TEST(Record, SplittingBySize) {
  ScratchDir dir("split");
  const auto base = dir / "run.mcap";
  std::vector<std::filesystem::path> files;
  std::uint32_t n = 0;
  int closes = 0;
  {
    SplittingWriter w(base, {.max_bytes = 200 * 1024}, {.compression = Compression::Zstd, .chunk_size = 32 * 1024});
    w.on_close([&](McapWriter& f) {
      ++closes;
      f.write_metadata({"marc.part", {{"messages", std::to_string(f.statistics().message_count)}}});
    });
    const auto s = w.add_schema("m::A", "omgidl", "module m { struct A { long x; }; };");
    const auto c1 = w.add_channel(s, "/a", "cdr", {{"type", "m::A"}});
    const auto c2 = w.add_channel(s, "/b", "cdr");
    for (; n < 8000; ++n) {
      const auto c = n % 2 == 0 ? c1 : c2;
      w.write(c, n, 1000ULL * n, 1000ULL * n, payload(c, n, 120));
    }
    w.close();
    files = w.files();
  }
  EXPECT_EQ(files.front(), dir / "run_0001.mcap");
  ASSERT_GE(files.size(), 3U);
  EXPECT_EQ(files[1], dir / "run_0002.mcap");
  EXPECT_EQ(closes, static_cast<int>(files.size()));
  std::uint32_t next = 0;
  for (const auto& f : files) {
    McapReader r(f);
    EXPECT_FALSE(r.truncated()) << f;
    // Each part is a complete file: both channels and the schema, same ids.
    ASSERT_EQ(r.channels().size(), 2U) << f;
    EXPECT_EQ(r.channels().at(2).topic, "/b");
    EXPECT_EQ(r.schemas().at(1).name, "m::A");
    ASSERT_EQ(r.metadata().size(), 1U);
    EXPECT_EQ(r.metadata()[0].entries.at("messages"), std::to_string(r.statistics().message_count));
    // Parts hold consecutive messages; all but the last reached the size limit.
    for (const auto& g : read_all(r)) EXPECT_EQ(g.sequence, next++);
    if (f != files.back()) {
      EXPECT_GE(std::filesystem::file_size(f), 200U * 1024U);
      EXPECT_LT(std::filesystem::file_size(f), 200U * 1024U + 64U * 1024U);
    }
  }
  EXPECT_EQ(next, n);
}

TEST(Record, SplittingByDuration) {
  ScratchDir dir("splitdur");
  std::vector<std::filesystem::path> files;
  {
    SplittingWriter w(dir / "d.mcap", {.max_duration_ns = 1'000'000'000ULL});
    const auto c = w.add_channel(0, "/tick", "cdr");
    for (std::uint32_t i = 0; i < 35; ++i) {  // 10 Hz for 3.5 s
      w.write(c, i, 100'000'000ULL * i, 100'000'000ULL * i, payload(c, i, 10));
    }
    w.close();
    files = w.files();
  }
  ASSERT_EQ(files.size(), 4U);
  for (std::size_t i = 0; i < files.size(); ++i) {
    McapReader r(files[i]);
    EXPECT_EQ(r.statistics().message_count, i < 3 ? 10U : 5U) << files[i];
  }
}

}  // namespace
}  // namespace marc::record
