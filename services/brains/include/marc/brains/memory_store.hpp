// Persistent planner memories: resource memory M_r and solution memory M_s in one SQLite
// database (WAL journal, synchronous=FULL). Every write is one transaction, so a crash or a
// SIGKILL at any instant leaves the old or the new state, never a mix. A monotonically
// increasing `revision` in the meta table is bumped inside each transaction.
// Start-up failures (cannot open / wrong schema) throw std::runtime_error naming the file;
// later writes return a [[nodiscard]] StoreStatus.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "marc/base/status.hpp"
#include "marc/brains/controller.hpp"
#include "marc/brains/planner.hpp"

struct sqlite3;

namespace marc::brains {

// What a store operation gives back: the project's one Status (marc/base/status.hpp).
using StoreStatus = marc::Status;

// Why and where a planner stopped (issue 23 §4): appended as it exits, read at the next start,
// so a mission ended by the loss of its launcher is on record. `time` UTC, ISO 8601.
struct StopRecord {
  std::string time;
  std::string launch;  // MARC_LAUNCH_ID ("" without one)
  std::uint64_t step = 0;
  std::string mode;   // the planner's mode then (idle, running, learning, shutdown; standby)
  std::string cause;  // e.g. "signal 15 (Terminated); its launcher is gone (parent 4711 -> 1)"
};
inline constexpr std::size_t kStopsKept = 100;  // the journal's oldest rows beyond go

class MemoryStore {
 public:
  explicit MemoryStore(const std::filesystem::path& file);
  ~MemoryStore();
  MemoryStore(const MemoryStore&) = delete;
  MemoryStore& operator=(const MemoryStore&) = delete;
  MemoryStore(MemoryStore&& other) noexcept;
  MemoryStore& operator=(MemoryStore&&) = delete;

  // Atomically: write M_r, optionally add/replace one controller, bump the revision.
  [[nodiscard]] StoreStatus commit(const ResourceMemory& resources, const Controller* controller = nullptr) {
    return write(&resources, controller, nullptr);
  }
  // Atomically, each part when given: M_r, one controller, the planner's mode record.
  [[nodiscard]] StoreStatus commit(const ResourceMemory* resources, const Controller* controller,
                                   const ModeRecord* mode) {
    return write(resources, controller, mode);
  }
  [[nodiscard]] StoreStatus save_resources(const ResourceMemory& r) { return write(&r, nullptr, nullptr); }
  // Add/replace one controller and bump the revision; M_r is left as it is.
  [[nodiscard]] StoreStatus put_controller(const Controller& c) { return write(nullptr, &c, nullptr); }
  [[nodiscard]] StoreStatus save_mode(const ModeRecord& m) { return write(nullptr, nullptr, &m); }
  // The planner's mode record; nullopt when never written. A row that does not read back (an
  // unknown mode, a bad signature: edited by hand) throws std::runtime_error naming the file,
  // the column and the fix; nothing is changed.
  std::optional<ModeRecord> load_mode() const;

  // Appends to the journal of stops (the newest kStopsKept are kept); the revision stays.
  [[nodiscard]] StoreStatus record_stop(const StopRecord& stop);
  // The last `n` stops, oldest first.
  std::vector<StopRecord> stops(std::size_t n = kStopsKept) const;

  ResourceMemory load_resources() const;  // defaults when never written
  std::optional<Controller> get_controller(const std::string& id) const;
  std::vector<ControllerSummary> list_controllers() const;  // insertion order
  std::int64_t revision() const;
  // PRAGMA integrity_check == "ok"
  bool integrity_ok() const;
  const std::filesystem::path& path() const { return path_; }

 private:
  // One transaction: M_r, the controller, the mode record (each when given), revision + 1.
  StoreStatus write(const ResourceMemory* resources, const Controller* controller, const ModeRecord* mode);
  // `body` in one IMMEDIATE transaction, rolled back when it throws; the status names the file
  // and what `failed`.
  StoreStatus transaction(const std::function<void()>& body, const char* failed);
  void exec(const char* sql) const;
  std::filesystem::path path_;
  sqlite3* db_ = nullptr;
};

}  // namespace marc::brains
