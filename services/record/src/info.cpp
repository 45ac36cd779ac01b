// info(path) and the text of `marc bag info`.
#include "marc/record/info.hpp"

#include <algorithm>
#include <cinttypes>
#include <cstdio>
#include <ctime>
#include <sstream>

#include "marc/record/reader.hpp"

namespace marc::record {

BagInfo info(const std::filesystem::path& path) {
  McapReader r(path);
  BagInfo b;
  b.path = path;
  b.file_size = r.file_size();
  b.profile = r.header().profile;
  b.library = r.header().library;
  const Statistics& st = r.statistics();
  b.message_count = st.message_count;
  b.start_time = st.message_start_time;
  b.end_time = st.message_end_time;
  b.duration_s = static_cast<double>(b.end_time - b.start_time) * 1e-9;
  for (const auto& [id, ch] : r.channels()) {
    TopicInfo t;
    t.channel_id = id;
    t.topic = ch.topic;
    t.message_encoding = ch.message_encoding;
    t.metadata = ch.metadata;
    const auto s = r.schemas().find(ch.schema_id);
    if (s != r.schemas().end()) t.type = s->second.name;
    const auto n = st.channel_message_counts.find(id);
    if (n != st.channel_message_counts.end()) t.message_count = n->second;
    t.rate_hz = b.duration_s > 0 ? static_cast<double>(t.message_count) / b.duration_s : 0.0;
    b.topics.push_back(std::move(t));
  }
  std::stable_sort(b.topics.begin(), b.topics.end(),
                   [](const TopicInfo& x, const TopicInfo& y) { return x.topic < y.topic; });
  b.chunk_count = static_cast<std::uint32_t>(r.chunks().size());
  for (const auto& c : r.chunks()) {
    ++b.chunks_by_compression[c.index.compression];
    b.compressed_bytes += c.index.compressed_size;
    b.uncompressed_bytes += c.index.uncompressed_size;
  }
  b.compression_ratio = b.compressed_bytes > 0
                            ? static_cast<double>(b.uncompressed_bytes) / static_cast<double>(b.compressed_bytes)
                            : 1.0;
  b.metadata = r.metadata();
  b.has_summary = r.has_summary();
  b.truncated = r.truncated();
  if (r.truncation()) b.truncation = r.truncation()->reason;
  b.problems = r.problems();
  return b;
}

std::string format_time(std::uint64_t ns) {
  constexpr std::uint64_t k2000 = 946684800ULL * 1000000000ULL;
  char buf[96];
  const std::uint64_t sec = ns / 1000000000ULL;
  const auto frac = static_cast<unsigned>(ns % 1000000000ULL);
  if (ns < k2000) {
    std::snprintf(buf, sizeof buf, "%" PRIu64 ".%09u s", sec, frac);
    return buf;
  }
  const auto t = static_cast<std::time_t>(sec);
  std::tm tm{};
  gmtime_r(&t, &tm);
  char date[40];
  std::strftime(date, sizeof date, "%Y-%m-%d %H:%M:%S", &tm);
  std::snprintf(buf, sizeof buf, "%s.%09u UTC", date, frac);
  return buf;
}

namespace {

std::string human_bytes(std::uint64_t n) {
  const char* units[] = {"B", "KiB", "MiB", "GiB", "TiB"};
  double v = static_cast<double>(n);
  int u = 0;
  while (v >= 1024.0 && u < 4) {
    v /= 1024.0;
    ++u;
  }
  char buf[32];
  std::snprintf(buf, sizeof buf, u == 0 ? "%.0f %s" : "%.1f %s", v, units[u]);
  return buf;
}

std::string fixed(double v, int digits) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

std::string render_info(const BagInfo& b) {
  std::ostringstream o;
  o << "path:         " << b.path.string() << "\n";
  o << "size:         " << human_bytes(b.file_size) << " (" << b.file_size << " bytes)\n";
  if (!b.library.empty()) o << "library:      " << b.library << "\n";
  if (!b.profile.empty()) o << "profile:      " << b.profile << "\n";
  o << "duration:     " << fixed(b.duration_s, 3) << " s\n";
  if (b.message_count > 0) {
    o << "start:        " << format_time(b.start_time) << "\n";
    o << "end:          " << format_time(b.end_time) << "\n";
  }
  o << "messages:     " << b.message_count << "\n";
  o << "chunks:       " << b.chunk_count;
  if (!b.chunks_by_compression.empty()) {
    o << " (";
    bool first = true;
    for (const auto& [name, n] : b.chunks_by_compression) {
      o << (first ? "" : ", ") << (name.empty() ? "uncompressed" : name) << ": " << n;
      first = false;
    }
    o << ")";
  }
  o << "\n";
  if (b.compressed_bytes > 0) {
    o << "compression:  " << human_bytes(b.uncompressed_bytes) << " -> " << human_bytes(b.compressed_bytes)
      << " (ratio " << fixed(b.compression_ratio, 2) << ")\n";
  }
  o << "summary:      " << (b.has_summary ? "yes" : "no") << "\n";
  o << "truncated:    " << (b.truncated ? "yes" : "no");
  if (b.truncated) o << " (" << b.truncation << ")";
  o << "\n";
  std::size_t w_topic = 5, w_type = 4;
  for (const auto& t : b.topics) {
    w_topic = std::max(w_topic, t.topic.size());
    w_type = std::max(w_type, t.type.size());
  }
  o << "topics:       " << b.topics.size() << "\n";
  for (const auto& t : b.topics) {
    o << "  " << t.topic << std::string(w_topic - t.topic.size(), ' ') << "  "
      << (t.type.empty() ? std::string("-") : t.type)
      << std::string(w_type - std::max<std::size_t>(t.type.size(), 1), ' ') << "  " << t.message_count << " msgs  "
      << fixed(t.rate_hz, 2) << " Hz\n";
  }
  if (!b.metadata.empty()) {
    o << "metadata:     " << b.metadata.size() << "\n";
    for (const auto& m : b.metadata) {
      o << "  " << m.name << ":\n";
      for (const auto& [k, v] : m.entries) o << "    " << k << ": " << v << "\n";
    }
  }
  for (const auto& p : b.problems) o << "problem:      " << p << "\n";
  return o.str();
}

}  // namespace marc::record
