// Record.NodeReadsOurMcap, C++ side:
//   marc_record_node_fixture write DIR          writes DIR/{zstd,lz4,none}.mcap
//   marc_record_node_fixture check OUT.json     compares what read_mcap.mjs decoded (with
//                                               @mcap/core + @foxglove/omgidl-serialization)
//                                               with the values written; exit 0 if equal
// The messages are `m::S` (below) as XCDR1 little-endian CDR, serialised here by hand.
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "marc/record/writer.hpp"

namespace {

using marc::record::Compression;

constexpr const char* kIdl =
    "module m {\n"
    "  @final struct S {\n"
    "    uint32 a;\n"
    "    double b;\n"
    "    string<16> c;\n"
    "    sequence<double, 8> d;\n"
    "  };\n"
    "};\n";
constexpr int kMessages = 120;
const char* const kTopics[] = {"/rover/state", "/rover/cmd"};
const char* const kFiles[] = {"zstd.mcap", "lz4.mcap", "none.mcap"};

struct S {
  std::uint32_t a = 0;
  double b = 0;
  std::string c;
  std::vector<double> d;
};

S value(int i) {
  S s;
  s.a = static_cast<std::uint32_t>(i) * 2654435761U;
  s.b = (i % 2 == 0 ? 1.0 : -1.0) * (static_cast<double>(i) / 3.0 + 1e-300 * i);
  const std::string letters = "abcdefghijklmnopqrstuvwxyz";
  s.c = letters.substr(static_cast<std::size_t>(i) % 7, static_cast<std::size_t>(i) % 17);
  for (int k = 0; k < i % 9; ++k) s.d.push_back(0.1 * k - static_cast<double>(i) * 1e7 + 1.0 / (k + 3));
  return s;
}

// XCDR1, little endian: encapsulation 00 01 00 00, then fields aligned to their size
// (8 for double), offsets counted from after the encapsulation header.
std::vector<std::byte> serialize(const S& s) {
  std::vector<std::byte> out = {std::byte{0}, std::byte{1}, std::byte{0}, std::byte{0}};
  auto align = [&](std::size_t n) {
    while ((out.size() - 4) % n != 0) out.push_back(std::byte{0});
  };
  auto raw = [&](const void* p, std::size_t n) {
    const auto* b = static_cast<const std::byte*>(p);
    out.insert(out.end(), b, b + n);
  };
  auto u32 = [&](std::uint32_t v) {
    align(4);
    for (int k = 0; k < 4; ++k) out.push_back(static_cast<std::byte>(v >> (8 * k)));
  };
  auto f64 = [&](double v) {
    align(8);
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, 8);
    for (int k = 0; k < 8; ++k) out.push_back(static_cast<std::byte>(bits >> (8 * k)));
  };
  u32(s.a);
  f64(s.b);
  u32(static_cast<std::uint32_t>(s.c.size() + 1));  // length includes the NUL
  raw(s.c.data(), s.c.size());
  out.push_back(std::byte{0});
  u32(static_cast<std::uint32_t>(s.d.size()));
  for (const double v : s.d) f64(v);
  return out;
}

std::uint64_t log_time(int i) { return 1'715'000'000'000'000'000ULL + 10'000'000ULL * i; }

int write(const std::string& dir) {
  const Compression cs[] = {Compression::Zstd, Compression::Lz4, Compression::None};
  for (int f = 0; f < 3; ++f) {
    marc::record::McapWriter w(dir + "/" + kFiles[f], {.compression = cs[f], .chunk_size = 1024});
    const auto schema = w.add_schema("m::S", "omgidl", kIdl);
    std::uint16_t ch[2];
    for (int t = 0; t < 2; ++t) {
      ch[t] = w.add_channel(schema, kTopics[t], "cdr", {{"type", "m::S"}, {"qos", "reliable"}});
    }
    for (int i = 0; i < kMessages; ++i) {
      const auto p = serialize(value(i));
      w.write(ch[i % 2], static_cast<std::uint32_t>(i), log_time(i), log_time(i) - 5000, p);
    }
    w.write_metadata({"marc.lost_samples", {{kTopics[0], "0"}, {kTopics[1], "4"}}});
    w.close();
  }
  return 0;
}

int check(const std::string& json_path) {
  std::ifstream in(json_path);
  if (!in) {
    std::cerr << "cannot read " << json_path << "\n";
    return 1;
  }
  const auto j = nlohmann::json::parse(in);
  int errors = 0;
  auto fail = [&](const std::string& what) {
    if (++errors <= 20) std::cerr << "MISMATCH " << what << "\n";
  };
  for (const char* file : kFiles) {
    if (!j.contains(file)) {
      fail(std::string(file) + ": not in the node output");
      continue;
    }
    const auto& fj = j.at(file);
    for (const char* reader : {"indexed", "stream"}) {
      const std::string where = std::string(file) + " (" + reader + ")";
      const auto& msgs = fj.at(reader);
      if (msgs.size() != static_cast<std::size_t>(kMessages)) {
        fail(where + ": " + std::to_string(msgs.size()) + " messages");
        continue;
      }
      for (int i = 0; i < kMessages; ++i) {
        const auto& m = msgs.at(static_cast<std::size_t>(i));
        const S want = value(i);
        const std::string at = where + " message " + std::to_string(i) + ": ";
        if (m.at("topic") != kTopics[i % 2]) fail(at + "topic " + m.at("topic").dump());
        if (m.at("schema") != "m::S") fail(at + "schema " + m.at("schema").dump());
        if (m.at("encoding") != "cdr") fail(at + "encoding " + m.at("encoding").dump());
        if (m.at("sequence") != i) fail(at + "sequence " + m.at("sequence").dump());
        if (m.at("logTime") != std::to_string(log_time(i))) fail(at + "logTime");
        if (m.at("publishTime") != std::to_string(log_time(i) - 5000)) fail(at + "publishTime");
        const auto& v = m.at("value");
        if (v.at("a").get<std::uint64_t>() != want.a) fail(at + "a " + v.at("a").dump());
        if (v.at("b").get<double>() != want.b) fail(at + "b " + v.at("b").dump());
        if (v.at("c").get<std::string>() != want.c) fail(at + "c " + v.at("c").dump());
        if (v.at("d").get<std::vector<double>>() != want.d) fail(at + "d " + v.at("d").dump());
      }
    }
    const auto& st = fj.at("statistics");
    if (st.at("messageCount") != std::to_string(kMessages)) fail(std::string(file) + ": statistics");
    if (fj.at("chunks").get<int>() < 5) fail(std::string(file) + ": chunk count");
    const auto& md = fj.at("metadata");
    if (md.size() != 1 || md.at(0).at("name") != "marc.lost_samples" || md.at(0).at("metadata").at(kTopics[1]) != "4") {
      fail(std::string(file) + ": metadata " + md.dump());
    }
  }
  if (errors > 0) {
    std::cerr << errors << " mismatches between what marc wrote and what @mcap/core read\n";
    return 1;
  }
  std::cout << "node read " << kMessages << " messages x 3 files x 2 readers: all equal\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    const std::string cmd = argc > 1 ? argv[1] : "";
    if (cmd == "write" && argc == 3) return write(argv[2]);
    if (cmd == "check" && argc == 3) return check(argv[2]);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  std::cerr << "usage: marc_record_node_fixture write DIR | check NODE_OUTPUT.json\n";
  return 2;
}
