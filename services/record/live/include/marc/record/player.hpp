// marc::record::Player — an MCAP recording republished on its topics, behind `marc play`
// (docs/recording.md): every playable channel gets a writer with what the recorded writers offered
// (older recordings: the recorder's reader QoS, at least the system profile's) and the recorded
// history depth; messages go out with their log-time spacing divided by `rate`. A channel whose
// layout (its `layout_hash`; older files: its schema's struct against this build's IDL,
// types::idl_text()) is not this build's is named: its samples will not decode.
//
//   marc::record::Player player(opts);           // opens and checks the file (no DDS yet)
//   auto part = bus_options.connect("marc-play");
//   const marc::record::PlaySummary s = player.play(*part, waker);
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

namespace marc::record {

struct PlayerOptions {
  std::string file;
  double rate = 1.0;                               ///< speed factor on the recorded timing (> 0)
  std::optional<std::regex> include;               ///< play only topics this matches (searched)
  double start_s = 0, end_s = 0;                   ///< the span of the recording (end 0: to its end)
  bool loop = false;                               ///< again from the start until stop()
  double wait_readers_s = 5.0;                     ///< bounded wait for every writer to have a reader
  std::function<void(const std::string&)> say;     ///< warnings and the progress line (stderr)
  std::chrono::milliseconds progress_every{5000};  ///< wall time between two progress lines
  std::function<bool()> stop;                      ///< asked between messages (null: never)
};

struct PlayedTopic {
  std::string topic;
  std::uint64_t played = 0, undecodable = 0, refused = 0;
};

struct PlaySummary {
  std::vector<PlayedTopic> topics;  ///< by name
  std::uint64_t played = 0, undecodable = 0;
  int rounds = 0;
  std::vector<std::string> problems;  ///< the reader's: what it skipped
  bool truncated = false;
  std::uint64_t truncated_at = 0;  ///< byte offset
  std::string truncation;          ///< why
};

class Player {
 public:
  /// Opens the recording. Throws bus::ConfigError when it cannot be read or `rate` is not > 0.
  explicit Player(PlayerOptions options);
  ~Player();
  Player(const Player&) = delete;
  Player& operator=(const Player&) = delete;

  /// Plays the recording on `part` (its writers notify `waker`, which the pacing waits on).
  /// Throws bus::ConfigError when no channel is playable by this build.
  PlaySummary play(bus::Participant& part, bus::Waker& waker);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// A layout hash as the channel metadata writes it: 16 lower-case hex digits.
std::string layout_hash_text(std::uint64_t hash);

}  // namespace marc::record
