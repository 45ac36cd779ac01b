#include "marc/brains/memory_store.hpp"

#include <sqlite3.h>

#include <sstream>
#include <stdexcept>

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
)sql";

std::string signature_text(const FaultSignature& f) {
  std::string s;
  for (std::size_t i = 0; i < f.size(); ++i) {
    if (i > 0) s += ',';  // (not `"," + to_string`: GCC 12 -O3 -Wrestrict false positive)
    s += std::to_string(f[i]);
  }
  return s;
}

FaultSignature parse_signature(const std::string& s) {
  FaultSignature f = kNoFaults;
  std::stringstream ss(s);
  std::string tok;
  for (std::size_t i = 0; i < f.size() && std::getline(ss, tok, ','); ++i) f[i] = std::stoi(tok);
  return f;
}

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
  if (sqlite3_open_v2(file.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string msg = db_ ? sqlite3_errmsg(db_) : "out of memory";
    sqlite3_close(db_);
    db_ = nullptr;
    throw std::runtime_error("planner memory " + file.string() + ": cannot open: " + msg);
  }
  try {
    sqlite3_busy_timeout(db_, 5000);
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

MemoryStore::MemoryStore(MemoryStore&& other) noexcept
    : path_(std::move(other.path_)), db_(other.db_) {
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

StoreStatus MemoryStore::write(const ResourceMemory* res, const Controller* controller) {
  try {
    exec("BEGIN IMMEDIATE;");
    try {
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
        Stmt ins(db_, "INSERT INTO controllers(id, fault_signature, json) VALUES (?1, ?2, ?3) "
                      "ON CONFLICT(id) DO UPDATE SET fault_signature = ?2, json = ?3;");
        const std::string sig = signature_text(controller->provenance.fault_signature);
        const std::string json = to_json(*controller);
        sqlite3_bind_text(ins.get(), 1, controller->id.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(ins.get(), 2, sig.c_str(), -1, SQLITE_TRANSIENT);
        sqlite3_bind_text(ins.get(), 3, json.c_str(), -1, SQLITE_TRANSIENT);
        if (sqlite3_step(ins.get()) != SQLITE_DONE) throw std::runtime_error(sqlite3_errmsg(db_));
      }
      exec("UPDATE meta SET value = value + 1 WHERE key = 'revision';");
      exec("COMMIT;");
    } catch (...) {
      sqlite3_exec(db_, "ROLLBACK;", nullptr, nullptr, nullptr);
      throw;
    }
  } catch (const std::exception& e) {
    return {false, path_.string() + ": commit failed: " + e.what()};
  }
  return {};
}

ResourceMemory MemoryStore::load_resources() const {
  ResourceMemory r;
  Stmt q(db_, "SELECT module, r, r_nominal, excluded FROM resources;");
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    const int m = sqlite3_column_int(q.get(), 0);
    if (m < 0 || m >= static_cast<int>(kNumSensorModules)) continue;
    const auto i = static_cast<std::size_t>(m);
    r.r[i] = sqlite3_column_double(q.get(), 1);
    r.r_nominal[i] = sqlite3_column_double(q.get(), 2);
    r.excluded[i] = sqlite3_column_int(q.get(), 3) != 0;
  }
  return r;
}

std::optional<Controller> MemoryStore::get_controller(const std::string& id) const {
  Stmt q(db_, "SELECT json FROM controllers WHERE id = ?1;");
  sqlite3_bind_text(q.get(), 1, id.c_str(), -1, SQLITE_TRANSIENT);
  if (sqlite3_step(q.get()) != SQLITE_ROW) return std::nullopt;
  const auto* text = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
  return controller_from_json(text ? text : "");
}

std::vector<ControllerSummary> MemoryStore::list_controllers() const {
  std::vector<ControllerSummary> out;
  Stmt q(db_, "SELECT id, fault_signature FROM controllers ORDER BY seq;");
  while (sqlite3_step(q.get()) == SQLITE_ROW) {
    const auto* id = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
    const auto* sig = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 1));
    out.push_back({id ? id : "", parse_signature(sig ? sig : "")});
  }
  return out;
}

std::int64_t MemoryStore::revision() const {
  Stmt q(db_, "SELECT value FROM meta WHERE key = 'revision';");
  return sqlite3_step(q.get()) == SQLITE_ROW ? sqlite3_column_int64(q.get(), 0) : -1;
}

bool MemoryStore::integrity_ok() const {
  Stmt q(db_, "PRAGMA integrity_check;");
  if (sqlite3_step(q.get()) != SQLITE_ROW) return false;
  const auto* t = reinterpret_cast<const char*>(sqlite3_column_text(q.get(), 0));
  return t && std::string(t) == "ok";
}

}  // namespace marc::brains
