// marc record | bag info | play: DDS traffic to MCAP files and back (docs/recording.md). The
// options are parsed and the tables printed here; the recording and the playing are
// marc::record::Recorder and Player (services/record/live), the files marc::record.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <regex>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.hpp"
#include "marc/base/cli.hpp"
#include "marc/base/text_file.hpp"
#include "marc/bridge/well_known.hpp"
#include "marc/bus/roles.hpp"
#include "marc/record/info.hpp"
#include "marc/record/player.hpp"
#include "marc/record/reader.hpp"
#include "marc/record/recorder.hpp"

namespace marc::cli {

namespace {

using namespace std::chrono_literals;
using Clock = std::chrono::steady_clock;

std::string command_line() {
  std::string s, all;
  if (FILE* f = std::fopen("/proc/self/cmdline", "rb")) {
    char buf[4096];
    const std::size_t n = std::fread(buf, 1, sizeof buf, f);
    std::fclose(f);
    all.assign(buf, n);
  }
  for (char c : all) s += c == '\0' ? ' ' : c;
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}

// ================================================================= record
struct RecordArgs {
  std::string out = "marc.mcap";
  std::string json;  // --json FILE: the final table
  std::string topics, exclude;
  std::string compression = "zstd";
  std::size_t chunk_size = 1024 * 1024;
  double split_size_mb = 0, split_duration_s = 0, duration_s = 0;
  bool foxglove = false;
  std::vector<double> origin;
};

int cmd_record(BusOptions& o, const RecordArgs& a) {
  const auto compression = record::parse_compression(a.compression);
  if (!compression) {
    throw bus::ConfigError("--compression '" + a.compression + "': not one of zstd | lz4 | none");
  }
  record::RecorderOptions ro;
  ro.include = topic_regex(a.topics, "--topics");
  ro.exclude = topic_regex(a.exclude, "--exclude");
  ro.out = a.out;
  ro.writer.compression = *compression;
  ro.writer.chunk_size = a.chunk_size;
  ro.split.max_bytes = static_cast<std::uint64_t>(a.split_size_mb * 1024.0 * 1024.0);
  ro.split.max_duration_ns = static_cast<std::uint64_t>(a.split_duration_s * 1e9);
  ro.command = command_line();
  if (a.foxglove) {
    const auto [lat, lon] = parse_origin(a.origin);
    ro.derived = bridge::recorder_derived(lat, lon);
  }
  ro.say = [](const std::string& line) { std::fprintf(stderr, "marc record: %s\n", line.c_str()); };

  service::StopSignal::install();  // before the participant: DDS threads inherit the mask
  auto part = o.connect("marc-record", std::string(bus::kObserverRole));
  bus::Waker waker;
  service::StopSignal::Scoped stop_wakes(&waker);
  record::Recorder recorder(*part, std::move(ro), &waker);

  const auto start = Clock::now();
  const auto end = a.duration_s > 0 ? start + std::chrono::milliseconds(static_cast<long>(a.duration_s * 1000))
                                    : Clock::time_point::max();
  std::fprintf(stderr, "marc record: domain %d (%s) -> %s\n", part->domain(),
               std::string(bus::to_string(part->vendor())).c_str(), a.out.c_str());
  while (!service::StopSignal::requested() && Clock::now() < end) {
    const auto next = recorder.poll();
    waker.wait_until(std::min(end, next));
  }
  const record::RecordSummary sum = recorder.finish();

  nlohmann::json rows = nlohmann::json::array();  // --json
  // LOST: the readers' SAMPLE_LOST + SAMPLE_REJECTED; GAPS: stamp.step gaps; MISSING: what
  // marc.lost_samples says.
  std::printf("%-32s %-34s %9s %6s %6s %7s\n", "TOPIC", "TYPE", "MESSAGES", "LOST", "GAPS", "MISSING");
  for (const auto& r : sum.topics) {
    rows.push_back({{"topic", r.topic},
                    {"type", r.type},
                    {"messages", r.messages},
                    {"lost", r.lost},
                    {"gaps", r.gaps},
                    {"missing", r.missing},
                    {"unserialisable", r.unserialisable},
                    {"invalid", r.invalid}});
    std::printf("%-32s %-34s %9llu %6lld %6llu %7lld\n", r.topic.c_str(), r.type.c_str(),
                static_cast<unsigned long long>(r.messages), static_cast<long long>(r.lost),
                static_cast<unsigned long long>(r.gaps), static_cast<long long>(r.missing));
    if (r.unserialisable)
      std::printf("  %llu samples could not be serialised\n", static_cast<unsigned long long>(r.unserialisable));
    if (r.invalid)
      std::printf("  %llu samples failed validation (recorded anyway)\n", static_cast<unsigned long long>(r.invalid));
  }
  const double secs = std::chrono::duration<double>(Clock::now() - start).count();
  std::printf("recorded %llu messages of %zu topics in %.1f s into", static_cast<unsigned long long>(sum.messages),
              sum.topics.size(), secs);
  for (const auto& f : sum.files) std::printf(" %s", f.c_str());
  std::printf("%s\n", service::StopSignal::requested() ? " (stopped by a signal)" : "");
  write_text(a.json,
             nlohmann::json{{"domain", part->domain()},
                            {"files", sum.files},
                            {"messages", sum.messages},
                            {"seconds", secs},
                            {"stopped_by_signal", service::StopSignal::requested()},
                            {"topics", rows}}
                 .dump(2),
             "record --json");
  if (sum.messages == 0) {  // the job's own failure (exit-code table): the file holds nothing asked for
    std::fprintf(stderr,
                 "marc record: nothing recorded: no sample of the selected topics on domain %d in %.1f s (`marc "
                 "topic list --domain %d` shows what is there; --topics / --exclude select)\n",
                 part->domain(), secs, part->domain());
    return kExitFailed;
  }
  return kExitOk;
}

// ================================================================= bag info
// `marc bag info --json`: what the text says, one object per file and line.
nlohmann::json info_json(const record::BagInfo& b) {
  nlohmann::json topics = nlohmann::json::array();
  for (const auto& t : b.topics) {
    topics.push_back({{"topic", t.topic},
                      {"type", t.type},
                      {"encoding", t.message_encoding},
                      {"messages", t.message_count},
                      {"rate_hz", t.rate_hz},
                      {"metadata", t.metadata}});
  }
  nlohmann::json metadata = nlohmann::json::object();
  for (const auto& m : b.metadata) metadata[m.name] = m.entries;
  return {{"path", b.path.string()},
          {"size_bytes", b.file_size},
          {"profile", b.profile},
          {"library", b.library},
          {"messages", b.message_count},
          {"start_ns", b.start_time},
          {"end_ns", b.end_time},
          {"duration_s", b.duration_s},
          {"topics", topics},
          {"chunks", b.chunk_count},
          {"chunks_by_compression", b.chunks_by_compression},
          {"compressed_bytes", b.compressed_bytes},
          {"uncompressed_bytes", b.uncompressed_bytes},
          {"compression_ratio", b.compression_ratio},
          {"metadata", metadata},
          {"summary", b.has_summary},
          {"truncated", b.truncated},
          {"truncation", b.truncation},
          {"problems", b.problems}};
}

int cmd_bag_info(const std::vector<std::string>& files, bool json) {
  for (const auto& f : files) {
    try {
      const auto b = record::info(f);
      if (json) {
        std::printf("%s\n", info_json(b).dump().c_str());
      } else {
        std::fputs(record::render_info(b).c_str(), stdout);
      }
    } catch (const record::Error& e) {
      throw bus::ConfigError(e.what());  // exit 2: not a file we can read
    }
  }
  return 0;
}

// ================================================================= play
struct PlayArgs {
  std::string file;
  double rate = 1.0;
  std::string topics;
  double start_s = 0, end_s = 0;
  bool loop = false;
  double wait_readers_s = 5.0;
  std::string json;  // --json FILE: the final table
};

int cmd_play(BusOptions& o, const PlayArgs& a) {
  record::PlayerOptions po;
  po.include = topic_regex(a.topics, "--topics");
  po.file = a.file;
  po.rate = a.rate;
  po.start_s = a.start_s;
  po.end_s = a.end_s;
  po.loop = a.loop;
  po.wait_readers_s = a.wait_readers_s;
  po.say = [](const std::string& line) { std::fprintf(stderr, "marc play: %s\n", line.c_str()); };
  po.stop = [] { return service::StopSignal::requested(); };
  record::Player player(std::move(po));  // the file is read before any DDS
  service::StopSignal::install();
  auto part = o.connect("marc-play");
  bus::Waker waker;
  service::StopSignal::Scoped stop_wakes(&waker);
  const record::PlaySummary s = player.play(*part, waker);

  std::printf("%-32s %9s %11s %8s\n", "TOPIC", "PLAYED", "UNDECODABLE", "REFUSED");
  nlohmann::json rows = nlohmann::json::array();
  for (const auto& t : s.topics) {
    std::printf("%-32s %9llu %11llu %8llu\n", t.topic.c_str(), static_cast<unsigned long long>(t.played),
                static_cast<unsigned long long>(t.undecodable), static_cast<unsigned long long>(t.refused));
    rows.push_back({{"topic", t.topic}, {"played", t.played}, {"undecodable", t.undecodable}, {"refused", t.refused}});
  }
  std::printf("played %llu messages of %s (%d round%s)\n", static_cast<unsigned long long>(s.played), a.file.c_str(),
              s.rounds, s.rounds == 1 ? "" : "s");
  write_text(a.json,
             nlohmann::json{{"file", a.file},
                            {"played", s.played},
                            {"rounds", s.rounds},
                            {"topics", rows},
                            {"problems", s.problems},
                            {"truncated", s.truncated}}
                 .dump(2),
             "play --json");
  for (const auto& pr : s.problems) std::printf("skipped: %s\n", pr.c_str());
  if (s.truncated)
    std::printf("skipped: everything after byte %llu (%s)\n", static_cast<unsigned long long>(s.truncated_at),
                s.truncation.c_str());
  if (s.played == 0 && s.undecodable > 0) {
    std::fprintf(stderr, "marc play: nothing played: none of the %llu samples selected decodes with this build\n",
                 static_cast<unsigned long long>(s.undecodable));
    return 1;
  }
  return 0;
}

}  // namespace

void add_record_commands(CLI::App& app, BusOptions& opts, int& exit_code) {
  auto ra = std::make_shared<RecordArgs>();
  auto* rec = app.add_subcommand("record", "record DDS topics of the domain into an MCAP file");
  rec->add_option("--out,-o", ra->out, "the MCAP file (with --split-*: base name of the parts)");
  rec->add_option("--topics", ra->topics, "record only topics matching this regex (searched)");
  rec->add_option("--exclude", ra->exclude, "do not record topics matching this regex");
  rec->add_option("--compression", ra->compression, "chunk compression: zstd | lz4 | none")
      ->check(CLI::IsMember({"zstd", "lz4", "none"}));
  rec->add_option("--chunk-size", ra->chunk_size, "bytes of messages per chunk")->check(CLI::Range(1024, 1 << 30));
  rec->add_option("--split-size", ra->split_size_mb, "start a new file after MB")->check(CLI::NonNegativeNumber);
  rec->add_option("--split-duration", ra->split_duration_s, "start a new file after S seconds")
      ->check(CLI::NonNegativeNumber);
  rec->add_option("--json", ra->json, "also write the final table (per topic: messages, lost, gaps, missing) to FILE");
  rec->add_option("--duration", ra->duration_s, "stop after S seconds (0: on SIGINT/SIGTERM)")
      ->check(CLI::NonNegativeNumber);
  add_foxglove_options(*rec, "record", ra->foxglove, ra->origin);
  opts.add_to(*rec);
  rec->callback([&opts, &exit_code, ra] { exit_code = cmd_record(opts, *ra); });

  auto files = std::make_shared<std::vector<std::string>>();
  auto* bag = app.add_subcommand("bag", "inspect MCAP recordings");
  bag->require_subcommand(1);
  auto* info = bag->add_subcommand("info", "duration, topics, types, counts, rates, lost samples, compression");
  info->add_option("FILE", *files, "MCAP file(s)")->required();
  auto info_json_flag = std::make_shared<bool>(false);
  info->add_flag("--json", *info_json_flag, "one JSON object per file and line (the same facts as the text)");
  info->callback([&exit_code, files, info_json_flag] { exit_code = cmd_bag_info(*files, *info_json_flag); });

  auto pa = std::make_shared<PlayArgs>();
  auto* play = app.add_subcommand("play", "republish a recording on its topics with the recorded QoS");
  play->add_option("FILE", pa->file, "MCAP file")->required();
  play->add_option("--rate", pa->rate, "speed factor on the recorded timing (2: twice as fast)");
  play->add_option("--topics", pa->topics, "play only topics matching this regex (searched)");
  play->add_option("--start", pa->start_s, "skip the first S seconds of the recording")->check(CLI::NonNegativeNumber);
  play->add_option("--end", pa->end_s, "stop at S seconds into the recording (0: its end)")
      ->check(CLI::NonNegativeNumber);
  play->add_flag("--loop", pa->loop, "play again from the start until stopped");
  play->add_option("--json", pa->json, "also write the final table (per topic: played, undecodable, refused) to FILE");
  play->add_option("--wait-readers", pa->wait_readers_s, "seconds to wait for every topic to have a reader")
      ->check(CLI::NonNegativeNumber);
  opts.add_to(*play);
  play->callback([&opts, &exit_code, pa] { exit_code = cmd_play(opts, *pa); });
}

}  // namespace marc::cli
