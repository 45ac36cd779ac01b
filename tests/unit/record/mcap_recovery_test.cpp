// McapReader on damaged files: a cut at every byte offset, corrupted chunks, files that are
// not MCAP, and a writer killed with SIGKILL mid-write.
#include <gtest/gtest.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <set>

#include "marc/record/info.hpp"
#include "record_test_util.hpp"

namespace marc::record {
namespace {

using test::file_bytes;
using test::payload;
using test::read_all;
using test::ScratchDir;
using test::write_bytes;

// A small multi-chunk file: 3 channels, a metadata record between chunks.
std::uint32_t write_small(const std::filesystem::path& file, Compression c) {
  McapWriter w(file, {.compression = c, .chunk_size = 400});
  const auto s = w.add_schema("m::S", "omgidl", "module m { struct S { long a; }; };");
  std::uint16_t ch[3];
  for (int i = 0; i < 3; ++i) ch[i] = w.add_channel(s, "/t" + std::to_string(i), "cdr");
  std::uint32_t seq = 0;
  for (; seq < 60; ++seq) {
    const auto c_id = ch[seq % 3];
    w.write(c_id, seq, 1000 + seq, 1000 + seq, payload(c_id, seq, 20 + seq % 13));
    if (seq == 30) w.write_metadata({"marc.note", {{"k", "v"}}});
  }
  w.write_metadata({"marc.lost_samples", {{"/t0", "3"}}});
  w.close();
  return seq;
}

class Truncation : public ::testing::TestWithParam<Compression> {};

TEST_P(Truncation, EveryByteOffsetRecoversTheCompleteChunks) {
  ScratchDir dir("trunc");
  const auto file = dir / "full.mcap";
  const std::uint32_t total = write_small(file, GetParam());
  const auto bytes = file_bytes(file);

  // For each chunk: its end offset and the sequences it holds (from one-chunk files: the
  // full file cut right after that chunk, minus what the previous cut held).
  McapReader full(file);
  ASSERT_TRUE(full.has_summary());
  ASSERT_GE(full.chunks().size(), 5U);
  std::vector<std::pair<std::uint64_t, std::set<std::uint32_t>>> chunk_seqs;
  {
    std::uint64_t pos = 0;
    std::set<std::uint32_t> seen;
    for (const auto& c : full.chunks()) {
      pos = c.index.chunk_start_offset + c.index.chunk_length;
      write_bytes(dir / "cut.mcap", bytes.data(), pos);
      McapReader r(dir / "cut.mcap");
      std::set<std::uint32_t> now;
      for (const auto& g : read_all(r)) now.insert(g.sequence);
      std::set<std::uint32_t> mine;
      for (const auto s : now) {
        if (seen.count(s) == 0) mine.insert(s);
      }
      ASSERT_FALSE(mine.empty());
      seen = now;
      chunk_seqs.emplace_back(pos, mine);
    }
    ASSERT_EQ(seen.size(), total);
  }

  for (std::size_t cut = 0; cut <= bytes.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut) + " of " + std::to_string(bytes.size()));
    write_bytes(dir / "cut.mcap", bytes.data(), cut);
    if (cut < 8) {
      EXPECT_THROW(McapReader(dir / "cut.mcap"), Error);
      continue;
    }
    std::optional<McapReader> r;
    ASSERT_NO_THROW(r.emplace(dir / "cut.mcap"));
    std::set<std::uint32_t> want;
    std::size_t complete = 0;
    for (const auto& [end, seqs] : chunk_seqs) {
      if (end <= cut) {
        want.insert(seqs.begin(), seqs.end());
        ++complete;
      }
    }
    std::set<std::uint32_t> got;
    for (const auto& g : read_all(*r)) {
      EXPECT_TRUE(got.insert(g.sequence).second) << "duplicate " << g.sequence;
      EXPECT_EQ(g.topic, "/t" + std::to_string(g.sequence % 3));
      EXPECT_EQ(g.schema, "m::S");
    }
    ASSERT_EQ(got, want);
    EXPECT_EQ(r->chunks().size(), complete);
    EXPECT_EQ(r->statistics().message_count, want.size());
    EXPECT_TRUE(r->problems().empty()) << r->problems().front();
    EXPECT_EQ(r->truncated(), cut < bytes.size());
    if (cut < bytes.size()) {
      ASSERT_TRUE(r->truncation().has_value());
      EXPECT_LE(r->truncation()->offset, cut);
      // A cut inside a chunk says so.
      for (const auto& c : full.chunks()) {
        const auto b = c.index.chunk_start_offset, e = b + c.index.chunk_length;
        if (cut > b + 9 && cut < e) {
          EXPECT_NE(r->truncation()->reason.find("cut inside a chunk at byte " + std::to_string(cut)),
                    std::string::npos)
              << r->truncation()->reason;
        }
      }
      // Both Metadata records precede the last chunk (written outside the open chunk).
      if (cut >= chunk_seqs.back().first) {
        EXPECT_EQ(r->metadata().size(), 2U);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Record, Truncation, ::testing::Values(Compression::Zstd, Compression::Lz4, Compression::None),
                         [](const auto& param_info) {
                           const auto n = compression_name(param_info.param);
                           return n.empty() ? std::string("none") : std::string(n);
                         });

TEST(Record, TruncatedInfoSaysWhere) {
  ScratchDir dir("truncinfo");
  const auto file = dir / "f.mcap";
  write_small(file, Compression::Zstd);
  McapReader full(file);
  const auto& c = full.chunks()[2];
  const auto bytes = file_bytes(file);
  const std::uint64_t cut = c.index.chunk_start_offset + c.index.chunk_length / 2;
  write_bytes(dir / "cut.mcap", bytes.data(), cut);
  const auto bi = info(dir / "cut.mcap");
  EXPECT_TRUE(bi.truncated);
  EXPECT_FALSE(bi.has_summary);
  EXPECT_EQ(bi.chunk_count, 2U);
  EXPECT_EQ(bi.topics.size(), 3U);
  const auto text = render_info(bi);
  EXPECT_NE(text.find("truncated:    yes (cut inside a chunk at byte " + std::to_string(cut)), std::string::npos)
      << text;
}

TEST(Record, CorruptedCrcIsDetectedAndOtherChunksStayReadable) {
  ScratchDir dir("crc");
  const auto file = dir / "c.mcap";
  const std::uint32_t total = write_small(file, Compression::None);
  std::uint64_t bad_offset = 0, bad_count = 0;
  auto bytes = file_bytes(file);
  {
    McapReader r(file);
    const auto& c = r.chunks()[1];
    bad_offset = c.index.chunk_start_offset;
    // Flip one payload byte near the end of the chunk's (uncompressed) records.
    bytes[c.index.chunk_start_offset + c.index.chunk_length - 3] ^= 0x5A;
    // Its message count: messages whose log time is in its range (times are unique here).
    for (const auto& g : read_all(r)) {
      if (g.log_time >= c.index.message_start_time && g.log_time <= c.index.message_end_time) {
        ++bad_count;
      }
    }
  }
  write_bytes(dir / "bad.mcap", bytes.data(), bytes.size());
  for (const bool via_summary : {true, false}) {
    SCOPED_TRACE(via_summary ? "summary" : "scan");
    const auto path = dir / (via_summary ? "bad.mcap" : "bad_cut.mcap");
    if (!via_summary) write_bytes(path, bytes.data(), bytes.size() - 1);  // forces the scan
    McapReader r(path);
    EXPECT_EQ(r.has_summary(), via_summary);
    const auto got = read_all(r);
    EXPECT_EQ(got.size(), total - bad_count);
    ASSERT_FALSE(r.problems().empty());
    const std::string want = "chunk at byte " + std::to_string(bad_offset) + ": CRC mismatch";
    EXPECT_NE(r.problems().front().find(want), std::string::npos) << r.problems().front();
    EXPECT_NE(r.problems().front().find(path.string()), std::string::npos);
  }
  // verify() reports it too, and a clean check can be turned off.
  McapReader r(dir / "bad.mcap");
  const auto p = r.verify();
  ASSERT_EQ(p.size(), 1U);
  McapReader unchecked(dir / "bad.mcap", {.check_crc = false});
  EXPECT_EQ(read_all(unchecked).size(), total);

  // A corrupted zstd chunk: decompression or CRC fails, named by offset.
  const auto zfile = dir / "z.mcap";
  write_small(zfile, Compression::Zstd);
  auto zb = file_bytes(zfile);
  std::uint64_t zoff = 0;
  {
    McapReader zr(zfile);
    const auto& c = zr.chunks()[3];
    zoff = c.index.chunk_start_offset;
    zb[c.index.chunk_start_offset + c.index.chunk_length - 6] ^= 0xFF;
  }
  write_bytes(dir / "zbad.mcap", zb.data(), zb.size());
  McapReader zr(dir / "zbad.mcap");
  EXPECT_LT(read_all(zr).size(), total);
  EXPECT_GT(read_all(zr).size(), 0U);
  ASSERT_FALSE(zr.problems().empty());
  EXPECT_NE(zr.problems().front().find("chunk at byte " + std::to_string(zoff)), std::string::npos)
      << zr.problems().front();
}

TEST(Record, NotAnMcapFile) {
  ScratchDir dir("notmcap");
  const std::string text = "this is a text file, not a recording\n";
  write_bytes(dir / "t.txt", reinterpret_cast<const unsigned char*>(text.data()), text.size());
  try {
    McapReader r(dir / "t.txt");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_EQ(std::string(e.what()), (dir / "t.txt").string() + " is not an MCAP file (bad magic)");
  }
  write_bytes(dir / "e.mcap", nullptr, 0);
  EXPECT_THROW(McapReader(dir / "e.mcap"), Error);
  try {
    McapReader r(dir / "missing.mcap");
    FAIL() << "expected an error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("missing.mcap: cannot open"), std::string::npos) << e.what();
  }
  EXPECT_THROW((void)info(dir / "t.txt"), Error);
}

// A child writes messages in a loop (small chunks) and reports each finished chunk on a pipe;
// the parent SIGKILLs it after 200 chunks. Every message the child had reported as flushed
// must be readable, in sequence, and nothing beyond the last finished chunk.
TEST(Record, SigkillMidWriteKeepsEveryFinishedChunk) {
  ScratchDir dir("sigkill");
  const auto file = dir / "killed.mcap";
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    ::close(fds[0]);
    try {
      McapWriter w(file, {.compression = Compression::Zstd, .chunk_size = 8 * 1024});
      const auto s = w.add_schema("m::S", "omgidl", "module m { struct S { long a; }; };");
      const auto c = w.add_channel(s, "/loop", "cdr");
      std::uint64_t reported = 0;
      // Bounded: ends by itself after 2 M messages (~10 s) if nobody kills it.
      for (std::uint32_t i = 0; i < 2'000'000; ++i) {
        w.write(c, i, 1'000'000ULL * i, 1'000'000ULL * i, payload(c, i, 200));
        if (w.messages_flushed() != reported) {
          reported = w.messages_flushed();
          if (::write(fds[1], &reported, sizeof reported) != sizeof reported) ::_exit(3);
        }
      }
      w.close();
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);
  }
  ::close(fds[1]);
  std::uint64_t last = 0;
  int reports = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (reports < 200 && std::chrono::steady_clock::now() < deadline) {
    pollfd p{fds[0], POLLIN, 0};
    if (::poll(&p, 1, 1000) <= 0) continue;
    std::uint64_t v = 0;
    if (::read(fds[0], &v, sizeof v) != sizeof v) break;
    last = v;
    ++reports;
  }
  ::kill(pid, SIGKILL);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "the child ended by itself (status " << status << ")";
  // Reports the child wrote before it died.
  for (;;) {
    std::uint64_t v = 0;
    if (::read(fds[0], &v, sizeof v) != sizeof v) break;
    last = v;
  }
  ::close(fds[0]);
  ASSERT_GE(reports, 200);

  McapReader r(file);
  EXPECT_TRUE(r.truncated());
  EXPECT_TRUE(r.problems().empty()) << r.problems().front();
  const auto got = read_all(r);
  // All flushed messages, and at most the one chunk that was written but not yet reported.
  ASSERT_GE(got.size(), last);
  std::uint64_t per_chunk = 0;
  for (const auto& c : r.chunks()) {
    const std::uint64_t n = (c.index.message_end_time - c.index.message_start_time) / 1'000'000ULL + 1;
    per_chunk = std::max(per_chunk, n);
  }
  EXPECT_LE(got.size(), last + per_chunk);
  for (std::size_t i = 0; i < got.size(); ++i) {
    ASSERT_EQ(got[i].sequence, i);
    ASSERT_EQ(got[i].data, payload(1, static_cast<std::uint32_t>(i), 200));
  }
  EXPECT_EQ(r.statistics().message_count, got.size());
}

}  // namespace
}  // namespace marc::record
