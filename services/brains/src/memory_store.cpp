#include "marc/brains/memory_store.hpp"

#include <sqlite3.h>

#include <cmath>
#include <optional>
#include <stdexcept>
#include <utility>

namespace marc::brains {
namespace {

constexpr const char* kSchema = R"sql(
CREATE TABLE IF NOT EXISTS meta (key TEXT PRIMARY KEY, value INTEGER NOT NULL);
INSERT OR IGNORE INTO meta(key, value) VALUES ('schema', 1), ('revision', 0);
CREATE TABLE IF NOT EXISTS resources (
  module INTEGER PRIMARY KEY CHECK (module >= 0 AND module < 6),
  r REAL NOT NULL, r_nominal REAL NOT NULL, excluded INTEGER NOT NULL CHECK (excluded IN (0, 1)));
CREATE TABLE IF NOT EXISTS controllers (
  seq INTEGER PRIMARY KEY AUTOINCREMENT, id TEXT UNIQUE NOT NULL,
  fault_signature TEXT NOT NULL, json TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS planner_mode (
  id INTEGER PRIMARY KEY CHECK (id = 1), mode TEXT NOT NULL, faults TEXT NOT NULL,
  active_controller TEXT NOT NULL, learning_attempts INTEGER NOT NULL, relearns INTEGER NOT NULL,
  windows_on_learned INTEGER NOT NULL, order_seq INTEGER NOT NULL, order_step INTEGER NOT NULL,
  order_budget REAL NOT NULL, launch TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS stops (
  seq INTEGER PRIMARY KEY AUTOINCREMENT, time TEXT NOT NULL, launch TEXT NOT NULL,
  step INTEGER NOT NULL CHECK (step >= 0), mode TEXT NOT NULL, cause TEXT NOT NULL);
)sql";

std::optional<PlannerMode> mode_of_text(const std::string& s) {
  for (const auto m : {PlannerMode::kIdle, PlannerMode::kRunning, PlannerMode::kLearning, PlannerMode::kShutdown}) {
    if (s == to_string(m)) return m;
  }
  return std::nullopt;
}

std::string signature_text(const FaultSignature& f) {
  std::string s;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (i > 0) s += ',';  // (not `"," + to_string`: GCC 12 -O3 -Wrestrict false positive)
    s += std::to_string(f[i]);
  }
  return s;
}

// Exactly 7 comma-separated integers 0..255 (a fault vector's categories); nothing else: a
// hand-edited "1,1,x" ended in "planner error stoi" (issue 23 §2).
std::optional<FaultSignature> parse_signature(const std::string& s) {
  FaultSignature f = kNoFaults;
  std::size_t i = 0, at = 0;
  for (; i < f.size(); ++i) {
    const auto comma = s.find(',', at);
    const std::string tok = s.substr(at, comma == std::string::npos ? std::string::npos : comma - at);
    if (tok.empty() || tok.size() > 3 || tok.find_first_not_of("0123456789") != std::string::npos) return std::nullopt;
    f[i] = std::stoi(tok);
    if (f[i] > 255) return std::nullopt;
    if (comma == std::string::npos) break;
    at = comma + 1;
  }
  if (i != f.size() - 1 || s.find(',', at) != std::string::npos) return std::nullopt;
  return f;
}

// The queries that read the memories; at open, each is prepared against a table of ours that
// already exists (MemoryStore's constructor).
constexpr const char* kSelectResources = "SELECT module, r, r_nominal, excluded FROM resources;";
constexpr const char* kSelectController = "SELECT json FROM controllers WHERE id = ?1;";
constexpr const char* kListControllers = "SELECT id, fault_signature FROM controllers ORDER BY seq;";
constexpr const char* kSelectMode =
    "SELECT mode, faults, active_controller, learning_attempts, relearns, windows_on_learned, order_seq, "
    "order_step, order_budget, launch FROM planner_mode WHERE id = 1;";
constexpr const char* kSelectRevision = "SELECT value FROM meta WHERE key = 'revision';";
constexpr const char* kSelectStops =
    "SELECT time, launch, step, mode, cause FROM (SELECT * FROM stops ORDER BY seq DESC LIMIT ?1) ORDER BY seq;";

// RAII prepared statement.
class Stmt {
 public:
  Stmt(sqlite3* db, const char* sql) {
    if (sqlite3_prepare_v2(db, sql, -1, &s_, nullptr) != SQLITE_OK) {
      throw std::runtime_error(std::string("sqlite prepare: ") + sqlite3_errmsg(db));
    }
  }
  ~Stmt() { sqlite3_finalize(s_); }
  Stmt(const Stmt&) = delete;
  Stmt& operator=(const Stmt&) = delete;
  sqlite3_stmt* get() const { return s_; }

 private:
  sqlite3_stmt* s_ = nullptr;
};

}  // namespace

MemoryStore::MemoryStore(const std::filesystem::path& file) : path_(file) {
  if (sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) != SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error("planner memory " + file.string() + ": cannot open: " + msg);
  }
  try {
    sqlite3_busy_timeout(db_, 5000);
    // Before anything is written to the file: a table of one of our names must have our columns
    // (another program's database under the planner's file name ended in "no such column: id"
    // without the file's name, after the schema and WAL mode had been added to it). A missing
    // table is made below (an older memory gains the planner's mode table).
    const std::pair<const char*, const char*> ours[] = {{"resources", kSelectResources},
                                                        {"controllers", kListControllers},
                                                        {"planner_mode", kSelectMode},
                                                        {"meta", kSelectRevision},
                                                        {"stops", kSelectStops}};
    for (const auto& [table, sql] : ours) {
      Stmt exists(db_, "SELECT 1 FROM sqlite_master WHERE type = 'table' AND name = ?1;");
      sqlite3_bind_text(exists.get(), 1, table, -1, SQLITE_STATIC);
      if (sqlite3_step(exists.get()) != SQLITE_ROW) continue;
      try {
        Stmt probe(db_, sql);
      } catch (const std::exception& e) {
        throw std::runtime_error(std::string(e.what()) + ": table " + table +
                                 " is not the one of a marc planner memory (nothing was changed)");
      }
    }
    // The pragma answers with the journal mode now in force. Where WAL is impossible (":memory:",
    // a VFS without shared memory) SQLite keeps the old mode without an error; the crash safety
    // (docs/brains.md §3) is argued for WAL, so anything else is refused.
    {
      Stmt wal(db_, "PRAGMA journal_mode=WAL;");
      if (sqlite3_step(wal.get()) != SQLITE_ROW) {
        throw std::runtime_error(std::string("PRAGMA journal_mode=WAL failed: ") + sqlite3_errmsg(db_));
      }
      const unsigned char* mode = sqlite3_column_text(wal.get(), 0);
      const std::string got = mode ? reinterpret_cast<const char*>(mode) : "(null)";
      if (got != "wal") {
        throw std::runtime_error("PRAGMA journal_mode=WAL did not take effect: the journal mode is '" + got +
                                 "', and the memories are only crash-safe with WAL");
      }
    }
    exec("PRAGMA synchronous=FULL;");
    exec(kSchema);
  } catch (const std::exception& e) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error("planner memory " + file.string() + ": " + e.what() +
                             " (delete or move the file to start with empty memories)");
  }
}

MemoryStore::~MemoryStore() {
  if (db_) sqlite3_close(db_);
}

MemoryStore::MemoryStore(MemoryStore&& other) noexcept : path_(std::move(other.path_)), db_(other.db_) {
  other.db_ = nullptr;
}

void MemoryStore::exec(const char* sql) const {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    std::string msg = err ? err : "unknown error";
    sqlite3_free(err);
    throw std::runtime_error("sqlite: " + msg);
  }
}

StoreStatus MemoryStore::transaction(const std::function<void()>& body, const char* failed) {
  try {
    exec("BEGIN IMMEDIATE;");
    try {
      body();
      exec("COMMIT;");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK;", nullptr, nullptr, nullptr);
      throw;
    }
  } catch (const std::exception& e) {
    return {false, path_.string() + ": " + failed + ": " + e.what()};
  }
  return {};
}

StoreStatus MemoryStore::write(const ResourceMemory* res, const Controller* controller, const ModeRecord* mode) {
  return transaction(
      [&] {
        if (res) {
          Stmt up(db_,
                  "INSERT INTO resources(module, r, r_nominal, excluded) VALUES (?1, ?2, ?3, ?4) "
                  "ON CONFLICT(module) DO UPDATE SET r = ?2, r_nominal = ?3, excluded = ?4;");
          for (std::size_t i = 0; i < kNumSensorModules; ++i) {
            sqlite3_reset(up.get());
            sqlite3_bind_int(up.get(), 1, static_cast<int>(i));
            sqlite3_bind_double(up.get(), 2, res->r[i]);
            sqlite3_bind_double(up.get(), 3, res->r_nominal[i]);
            sqlite3_bind_int(up.get(), 4, res->excluded[i] ? 1 : 0);
            if (sqlite3_step(up.get()) != SQLITE_DONE) throw std::runtime_error(sqlite3_errmsg(db_));
          }
        }
        if (controller) {
          Stmt ins(db_,
                   "INSERT INTO controllers(id, fault_signature, json) VALUES (?1, ?2, ?3) "
                   "ON CONFLICT(id) DO UPDATE SET fault_signature = ?2, json = ?3;");
          const std::string sig = signature_text(controller->provenance.fault_signature);
          const std::string json = to_json(*controller);
          sqlite3_bind_text(ins.get(), 1, controller->id.c_str(), -1, SQLITE_TRANSIENT);
          sqlite3_bind_text(ins.get(), 2, sig.c_str(), -1, SQLITE_TRANSIENT);
          sqlite3_bind_text(ins.get(), 3, json.c_str(), -1, SQLITE_TRANSIENT);
          if (sqlite3_step(ins.get()) != SQLITE_DONE) throw std::runtime_error(sqlite3_errmsg(db_));
        }
        if (mode) {
          Stmt up(
              db_,
              "INSERT INTO planner_mode(id, mode, faults, active_controller, learning_attempts, relearns, "
              "windows_on_learned, order_seq, order_step, order_budget, launch) "
              "VALUES (1, ?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10) ON CONFLICT(id) DO UPDATE SET mode = ?1, "
              "faults = ?2, active_controller = ?3, learning_attempts = ?4, relearns = ?5, windows_on_learned = ?6, "
              "order_seq = ?7, order_step = ?8, order_budget = ?9, launch = ?10;");
          const std::string faults = signature_text(mode->faults);
          sqlite3_bind_text(up.get(), 1, to_string(mode->mode), -1, SQLITE_STATIC);
          sqlite3_bind_text(up.get(), 2, faults.c_str(), -1, SQLITE_TRANSIENT);
          sqlite3_bind_text(up.get(), 3, mode->active_controller.c_str(), -1, SQLITE_TRANSIENT);
          sqlite3_bind_int(up.get(), 4, mode->learning_attempts);
          sqlite3_bind_int(up.get(), 5, mode->relearns);
          sqlite3_bind_int(up.get(), 6, mode->windows_on_learned);
          // Sequence numbers are microseconds since 1970 (< 2^63 until the year 292277).
          sqlite3_bind_int64(up.get(), 7, static_cast<sqlite3_int64>(mode->order_seq));
          sqlite3_bind_int64(up.get(), 8, static_cast<sqlite3_int64>(mode->order_step));
          sqlite3_bind_double(up.get(), 9, mode->order_budget);
          sqlite3_bind_text(up.get(), 10, mode->launch.c_str(), -1, SQLITE_TRANSIENT);
          if (sqlite3_step(up.get()) != SQLITE_DONE) throw std::runtime_error(sqlite3_errmsg(db_));
        }
        exec("UPDATE meta SET value = value + 1 WHERE key = 'revision';");
      },
      "commit failed");
}

StoreStatus MemoryStore::record_stop(const StopRecord& stop) {
  return transaction(
      [&] {
        Stmt ins(db_, "INSERT INTO stops(time, launch, step, mode, cause) VALUES (?1, ?2, ?3, ?4, ?5);");
        sqlite3_bind_text(ins.get(), 1, stop.time.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(ins.get(), 2, stop.launch.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_int64(ins.get(), 3, static_cast<sqlite3_int64>(stop.step));
        sqlite3_bind_text(ins.get(), 4, stop.mode.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(ins.get(), 5, stop.cause.c_str(), -1, SQLITE_TRANSIENT);
        if (sqlite3_step(ins.get()) != SQLITE_DONE) throw std::runtime_error(sqlite3_errmsg(db_));
        Stmt trim(db_, "DELETE FROM stops WHERE seq <= (SELECT MAX(seq) FROM stops) - ?1;");
        sqlite3_bind_int64(trim.get(), 1, static_cast<sqlite3_int64>(kStopsKept));
        if (sqlite3_step(trim.get()) != SQLITE_DONE) throw std::runtime_error(sqlite3_errmsg(db_));
      },
      "the stop was not recorded");
}

std::vector<StopRecord> MemoryStore::stops(std::size_t n) const {
  Stmt q(db_, kSelectStops);
  sqlite3_bind_int64(q.get(), 1, static_cast<sqlite3_int64>(n));
  std::vector<StopRecord> out;
  const auto text = [&](int col) {
    const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), col));
    return std::string(t ? t : "");
  };
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    StopRecord r;
    r.time = text(0);
    r.launch = text(1);
    const sqlite3_int64 step = sqlite3_column_int64(q.get(), 2);
    r.step = step > 0 ? static_cast<std::uint64_t>(step) : 0;
    r.mode = text(3);
    r.cause = text(4);
    out.push_back(std::move(r));
  }
  return out;
}

ResourceMemory MemoryStore::load_resources() const {
  ResourceMemory r;
  Stmt q(db_, kSelectResources);
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    const int m = sqlite3_column_int(q.get(), 0);
    // A noise variance is a number in (0, kExcludedR]: SQLite gave 'abc' as 0 and kept -5 and
    // 1e300, which the estimator then used without a word (issue 23 §2).
    const auto variance = [&](int col, const char* name) {
      const int type = sqlite3_column_type(q.get(), col);
      const double v = sqlite3_column_double(q.get(), col);
      if ((type != SQLITE_FLOAT && type != SQLITE_INTEGER) || !std::isfinite(v) || v <= 0.0 ||
          v > ResourceMemory::kExcludedR) {
        const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), col));
        throw std::runtime_error("planner memory " + path_.string() + ": table resources, module " + std::to_string(m) +
                                 ": " + name + " '" + (t ? t : "NULL") +
                                 "' is not a noise variance in (0, 1e8]; fix the row or delete the table's "
                                 "rows (DELETE FROM resources;) to start from the nominal values");
      }
      return v;
    };
    if (m < 0 || m >= static_cast<int>(kNumSensorModules)) continue;  // the schema's CHECK refuses these
    const auto i = static_cast<std::size_t>(m);
    r.r[i] = variance(1, "r");
    r.r_nominal[i] = variance(2, "r_nominal");
    r.excluded[i] = sqlite3_column_int(q.get(), 3) != 0;
  }
  return r;
}

std::optional<Controller> MemoryStore::get_controller(const std::string& id) const {
  Stmt q(db_, kSelectController);
  sqlite3_bind_text(q.get(), 1, id.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(q.get()) != SQLITE_ROW) return std::nullopt;
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
  return controller_from_json(text ? text : "");
}

std::vector<ControllerSummary> MemoryStore::list_controllers() const {
  std::vector<ControllerSummary> out;
  Stmt q(db_, kListControllers);
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    const auto* id = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
    const auto* sig = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 1));
    const std::string name = id ? id : "";
    const auto f = parse_signature(sig ? sig : "");
    if (!f) {
      throw std::runtime_error("planner memory " + path_.string() + ": table controllers, id '" + name +
                               "': fault_signature '" + (sig ? sig : "NULL") +
                               "' is not 7 comma-separated integers 0..255; fix the row or delete it (DELETE FROM "
                               "controllers WHERE id = '" +
                               name + "';)");
    }
    out.push_back({name, *f});
  }
  return out;
}

std::optional<ModeRecord> MemoryStore::load_mode() const {
  Stmt q(db_, kSelectMode);
  if (sqlite3_step(q.get()) != SQLITE_ROW) return std::nullopt;
  const auto text = [&](int col) {
    const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), col));
    return std::string(t ? t : "");
  };
  const auto bad = [&](const std::string& what) {
    return std::runtime_error("planner memory " + path_.string() + ": table planner_mode: " + what +
                              "; fix the row or delete it (DELETE FROM planner_mode;) to start as on a first boot");
  };
  ModeRecord r;
  const auto m = mode_of_text(text(0));
  if (!m) throw bad("mode '" + text(0) + "' is none of idle, running, learning, shutdown");
  r.mode = *m;
  const std::string faults = text(1);
  const auto f = parse_signature(faults);
  if (!f) throw bad("faults '" + faults + "' is not 7 comma-separated integers");
  r.faults = *f;
  r.active_controller = text(2);
  r.learning_attempts = sqlite3_column_int(q.get(), 3);
  r.relearns = sqlite3_column_int(q.get(), 4);
  r.windows_on_learned = sqlite3_column_int(q.get(), 5);
  const sqlite3_int64 seq = sqlite3_column_int64(q.get(), 6), step = sqlite3_column_int64(q.get(), 7);
  r.order_budget = sqlite3_column_double(q.get(), 8);
  if (r.learning_attempts < 0 || r.relearns < 0 || r.windows_on_learned < -1 || seq < 0 || step < 0 ||
      !std::isfinite(r.order_budget) || r.order_budget < 0.0) {
    throw bad("a count, sequence number, step or budget is negative or not finite");
  }
  r.order_seq = static_cast<std::uint64_t>(seq);
  r.order_step = static_cast<std::uint64_t>(step);
  r.launch = text(9);
  return r;
}

std::int64_t MemoryStore::revision() const {
  Stmt q(db_, kSelectRevision);
  return sqlite3_step(q.get()) == SQLITE_ROW ? sqlite3_column_int64(q.get(), 0) : -1;
}

bool MemoryStore::integrity_ok() const {
  Stmt q(db_, "PRAGMA integrity_check;");
  if (sqlite3_step(q.get()) != SQLITE_ROW) return false;
  const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
  return t && std::string(t) == "ok";
}

}  // namespace marc::brains
