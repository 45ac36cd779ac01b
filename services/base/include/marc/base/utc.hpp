// The current time as ISO 8601 UTC to the second ("2026-12-24T08:40:00Z"): the creation time of
// a controller file, the time of a planner's stop record.
#pragma once

#include <array>
#include <ctime>
#include <string>

namespace marc {

inline std::string utc_now() {
  const std::time_t t = std::time(nullptr);
  std::tm tm{};
  gmtime_r(&t, &tm);
  std::array<char, 32> buf{};
  (void)std::strftime(buf.data(), buf.size(), "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf.data();
}

}  // namespace marc
