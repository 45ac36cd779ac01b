// marc_mcap_conformance DIR...: runs marc::record's readers over the MCAP project's reader
// conformance inputs (each NAME.mcap with the NAME.json of the records a streamed reader must
// produce; tests/data/mcap-conformance/README.md) found under DIR (recursively):
//   streamed — record::stream_records, every record in file order, compared field by field;
//   indexed  — record::McapReader (the reader `marc play`, `marc report`, `marc bag` use) where
//              the file has a summary: its schemas, channels, statistics and metadata, and the
//              messages in log-time order, against the same JSON.
// Prints each failure with its first difference, then "passed P of N" (N files), and exits 0
// only when every file passed both ways.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <variant>
#include <vector>

#include "marc/record/reader.hpp"
#include "marc/record/stream.hpp"

namespace fs = std::filesystem;
using nlohmann::json;
using namespace marc::record;

namespace {

std::string num(std::uint64_t v) { return std::to_string(v); }

json bytes_json(const void* p, std::size_t n) {
  json a = json::array();
  const auto* b = static_cast<const unsigned char*>(p);
  for (std::size_t i = 0; i < n; ++i) a.push_back(num(b[i]));
  return a;
}

json value_json(const FieldValue& v) {
  return std::visit(
      [](const auto& x) -> json {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, std::uint64_t>) {
          return num(x);
        } else if constexpr (std::is_same_v<T, std::string>) {
          return x;
        } else if constexpr (std::is_same_v<T, Bytes>) {
          return bytes_json(x.data(), x.size());
        } else if constexpr (std::is_same_v<T, StringMap>) {
          json o = json::object();
          for (const auto& [k, s] : x) o[k] = s;
          return o;
        } else {
          json o = json::object();
          for (const auto& [k, n] : x) o[num(k)] = num(n);
          return o;
        }
      },
      v);
}

// {"type", "fields": [[name, value]...] sorted by name}, as the suite writes a record.
json record_json(const std::string& type, std::vector<std::pair<std::string, json>> fields) {
  std::sort(fields.begin(), fields.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  json f = json::array();
  for (auto& [k, v] : fields) f.push_back(json::array({k, std::move(v)}));
  return {{"type", type}, {"fields", std::move(f)}};
}

// The first place two record lists differ ("" when equal).
std::string first_difference(const json& got, const json& want) {
  for (std::size_t i = 0; i < std::max(got.size(), want.size()); ++i) {
    if (i >= got.size()) return "record " + std::to_string(i) + " missing: " + want[i].dump();
    if (i >= want.size()) return "record " + std::to_string(i) + " extra: " + got[i].dump();
    if (got[i] != want[i]) return "record " + std::to_string(i) + ": got " + got[i].dump() + ", want " + want[i].dump();
  }
  return "";
}

std::string streamed(const fs::path& mcap, const json& want) {
  json got = json::array();
  stream_records(mcap, [&](const StreamedRecord& r) {
    std::vector<std::pair<std::string, json>> f;
    for (const auto& [k, v] : r.fields) f.emplace_back(k, value_json(v));
    got.push_back(record_json(r.type, std::move(f)));
  });
  return first_difference(got, want);
}

// What the indexed reader gives, in the suite's form, against the expected records of the same
// kinds: schemas and channels (each once, by id), statistics, metadata, messages by log time.
// `checked` says whether the file's summary indexes it (else there is nothing indexed to check:
// the streamed check covers it).
std::string indexed(const fs::path& mcap, const json& want_all, bool& checked) {
  McapReader r(mcap);
  checked = r.has_summary();
  if (!checked) return "";
  json want = json::array(), got = json::array();
  std::map<std::string, json> schemas, channels;
  json messages = json::array(), stats = json::array(), metadata = json::array();
  for (const auto& rec : want_all) {
    const std::string t = rec["type"];
    if (t == "Schema") schemas[rec["fields"][2][1]] = rec;  // by id ([data, encoding, id, name])
    if (t == "Channel") channels[rec["fields"][0][1]] = rec;
    if (t == "Message") messages.push_back(rec);
    if (t == "Metadata") metadata.push_back(rec);
    if (t == "Statistics") stats = json::array({rec});
  }
  std::stable_sort(messages.begin(), messages.end(), [](const json& a, const json& b) {
    return std::stoull(a["fields"][2][1].get<std::string>()) < std::stoull(b["fields"][2][1].get<std::string>());
  });
  for (auto& [id, s] : schemas) want.push_back(s);
  for (auto& [id, c] : channels) want.push_back(c);
  for (auto& s : stats) want.push_back(s);
  for (auto& m : metadata) want.push_back(m);
  for (auto& m : messages) want.push_back(m);
  // ids as the suite's strings sort as strings: so do ours.
  std::map<std::string, json> gs, gc;
  for (const auto& [id, s] : r.schemas()) {
    gs[num(id)] = record_json("Schema", {{"id", num(s.id)},
                                         {"name", s.name},
                                         {"encoding", s.encoding},
                                         {"data", bytes_json(s.data.data(), s.data.size())}});
  }
  for (const auto& [id, c] : r.channels()) {
    json md = json::object();
    for (const auto& [k, v] : c.metadata) md[k] = v;
    gc[num(id)] = record_json("Channel", {{"id", num(c.id)},
                                          {"schema_id", num(c.schema_id)},
                                          {"topic", c.topic},
                                          {"message_encoding", c.message_encoding},
                                          {"metadata", md}});
  }
  for (auto& [id, s] : gs) got.push_back(s);
  for (auto& [id, c] : gc) got.push_back(c);
  if (!stats.empty()) {
    const auto& s = r.statistics();
    json counts = json::object();
    for (const auto& [k, n] : s.channel_message_counts) counts[num(k)] = num(n);
    got.push_back(record_json("Statistics", {{"message_count", num(s.message_count)},
                                             {"schema_count", num(s.schema_count)},
                                             {"channel_count", num(s.channel_count)},
                                             {"attachment_count", num(s.attachment_count)},
                                             {"metadata_count", num(s.metadata_count)},
                                             {"chunk_count", num(s.chunk_count)},
                                             {"message_start_time", num(s.message_start_time)},
                                             {"message_end_time", num(s.message_end_time)},
                                             {"channel_message_counts", counts}}));
  }
  for (const auto& m : r.metadata()) {
    json md = json::object();
    for (const auto& [k, v] : m.entries) md[k] = v;
    got.push_back(record_json("Metadata", {{"name", m.name}, {"metadata", md}}));
  }
  r.for_each_message([&](const MessageView& m) {
    got.push_back(record_json("Message", {{"channel_id", num(m.channel_id)},
                                          {"sequence", num(m.sequence)},
                                          {"log_time", num(m.log_time)},
                                          {"publish_time", num(m.publish_time)},
                                          {"data", bytes_json(m.data.data(), m.data.size())}}));
    return true;
  });
  if (!r.problems().empty()) return "reader problems: " + r.problems().front();
  return first_difference(got, want);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    std::fprintf(stderr, "usage: marc_mcap_conformance DIR... (NAME.mcap + NAME.json pairs, searched recursively)\n");
    return 2;
  }
  std::vector<fs::path> files;
  for (int i = 1; i < argc; ++i) {
    if (!fs::is_directory(argv[i])) {
      std::fprintf(stderr, "marc_mcap_conformance: %s is not a directory\n", argv[i]);
      return 2;
    }
    for (const auto& e : fs::recursive_directory_iterator(argv[i])) {
      if (e.path().extension() == ".mcap" && fs::exists(fs::path(e.path()).replace_extension(".json"))) {
        files.push_back(e.path());
      }
    }
  }
  std::sort(files.begin(), files.end());
  int passed = 0, indexed_checked = 0;
  for (const auto& f : files) {
    std::string why;
    try {
      std::ifstream in(fs::path(f).replace_extension(".json"));
      const json want = json::parse(in).at("records");
      why = streamed(f, want);
      if (why.empty()) {
        bool checked = false;
        if (const auto i = indexed(f, want, checked); !i.empty()) why = "indexed: " + i;
        indexed_checked += checked ? 1 : 0;
      } else {
        why = "streamed: " + why;
      }
    } catch (const std::exception& e) {
      why = std::string("error: ") + e.what();
    }
    if (why.empty()) {
      ++passed;
    } else {
      std::printf("FAIL %s: %s\n", f.filename().c_str(), why.substr(0, 600).c_str());
    }
  }
  std::printf("indexed reads checked on %d files with a summary\n", indexed_checked);
  std::printf("passed %d of %zu\n", passed, files.size());
  return files.empty() || passed != static_cast<int>(files.size()) ? 1 : 0;
}
