// marc::record::Recorder — DDS topics of a domain into MCAP files, behind `marc record`
// (docs/recording.md). The CLI parses and prints; this is the transport part:
//
//   - one reader per topic: made at once for the system's topics (topics::all(), Cyclone DDS),
//     on discovery for the others, or again when the writers offer less than it asks (the
//     weakest policies every discovered writer offers, bus::weakest_offered);
//   - every sample re-serialised to XCDR1 with its TypeEntry and written with its reception and
//     source times; a type's schema is its own IDL (TypeEntry::schema_idl), each channel's
//     metadata says the recorder's reader QoS, what the writers offered and the layout hash;
//   - per topic: messages, the vendors' lost / rejected counts, the stamp.step gaps of a
//     strided stream, and what is missing from the file (also the file's marc.lost_samples).
//
//   marc::record::Recorder rec(*part, opts, &waker);
//   while (!stop()) waker.wait_until(rec.poll());
//   const marc::record::RecordSummary s = rec.finish();
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <regex>
#include <string>
#include <vector>

#include "marc/bus/bus.hpp"
#include "marc/record/writer.hpp"

namespace marc::record {

/// A channel as the recorder made it: what a live consumer (marc bridge) advertises.
struct TapChannel {
  std::uint16_t id = 0;     ///< the MCAP channel id (without a file: the recorder's own count from 1)
  std::string topic, type;  ///< type: the schema's name
  std::string schema;       ///< a topic's: the type's own IDL, as in the file
  StringMap metadata;       ///< a topic's: QoS, writers, vendors, layout hash
  std::string encoding = "cdr", schema_encoding = "omgidl";
  bool derived = false;  ///< one of RecorderOptions::derived's channels (its spec's encodings)
};

/// What the recorder hands a live consumer, on the thread that calls poll() / finish(): every
/// channel once when it is made, then every message with its reception time (ns since the epoch)
/// and the bytes the file gets: a topic's XCDR1 with the encapsulation header, a derived
/// channel's payload.
struct RecorderTap {
  std::function<void(const TapChannel&)> on_channel;
  std::function<void(std::uint16_t channel, std::uint64_t log_ns, const std::vector<std::uint8_t>& cdr)> on_message;
};

/// Channels derived from recorded topics and written beside them (`marc record --foxglove`: the
/// pose, path and GPS fix in Foxglove's well-known schemas). The recorder knows nothing of what
/// they mean: `channels` are made in the file when the first topic in `sources` gets its
/// channel, and `derive` is called with every message of a source topic (its decoded sample, its
/// reception time) and returns what to write: (index into `channels`, payload).
struct DerivedChannelSpec {
  std::string topic, schema_name, schema_encoding, schema, message_encoding;
};
struct RecorderDerived {
  std::vector<std::string> sources;
  std::vector<DerivedChannelSpec> channels;
  std::function<std::vector<std::pair<std::size_t, std::string>>(const std::string& topic, const void* sample,
                                                                 std::uint64_t log_ns)>
      derive;
};

struct RecorderOptions {
  std::string out = "marc.mcap";      ///< the file (with splitting: the parts' base name); empty: no file
  std::optional<std::regex> include;  ///< record only topics this matches (searched)
  std::optional<std::regex> exclude;  ///< and not those this matches
  WriterOptions writer;               ///< compression, chunk size
  SplitOptions split;                 ///< a new file after so many bytes / ns (0: never)
  std::string command;                ///< the marc.recorder metadata's "command"
  /// Progress and warnings, one line each without the newline (`marc record` prints them on
  /// stderr): a channel made, its first message, an unknown type, incompatible QoS. Called from
  /// poll() / finish(), and for incompatible QoS from the vendor's listener thread.
  std::function<void(const std::string&)> say;
  RecorderTap tap;          ///< optional: channels and messages to a live consumer beside (or instead of) the file
  RecorderDerived derived;  ///< optional: channels made from recorded topics, in the file too
};

struct RecordedTopic {
  std::string topic, type;
  std::uint64_t messages = 0;
  std::int64_t lost = 0;     ///< the readers' SAMPLE_LOST + SAMPLE_REJECTED
  std::uint64_t gaps = 0;    ///< stamp.step gaps (a strided stream)
  std::int64_t missing = 0;  ///< what the file lacks (marc.lost_samples)
  std::uint64_t unserialisable = 0, invalid = 0;
};

struct RecordSummary {
  std::vector<RecordedTopic> topics;  ///< the topics with a channel, by name
  std::uint64_t messages = 0;
  std::vector<std::string> files;
};

class Recorder {
 public:
  using Clock = std::chrono::steady_clock;
  /// Opens the file(s) (none when options.out is empty) and makes the up-front readers. `waker` (may be null) is
  /// notified on every sample and match. Throws record::Error when the file cannot be written.
  Recorder(bus::Participant& part, RecorderOptions options, bus::Waker* waker);
  ~Recorder();
  Recorder(const Recorder&) = delete;
  Recorder& operator=(const Recorder&) = delete;

  /// One pass: discovery when due (every 200 ms, at once after a match), then every reader's
  /// samples into the file. Returns when the next pass is due at the latest.
  Clock::time_point poll();
  /// The last discovery and pass, then the files finished (summary, metadata). Once.
  RecordSummary finish();

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace marc::record
