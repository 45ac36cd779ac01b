#include "marc/brains/memory_store.hpp"

#include <gtest/gtest.h>
#include <signal.h>
#include <sqlite3.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <random>
#include <thread>

#include "fresh_db.hpp"

namespace marc::brains {
namespace {

// "c<n>" (built by append: `"c" + std::to_string(n)` trips GCC 12's -O3 -Wrestrict false
// positive in Release builds)
std::string controller_id(std::int64_t n) {
  std::string id = "c";
  id += std::to_string(n);
  return id;
}

using test::fresh_db;

Controller make_controller(const std::string& id, double w) {
  Controller c;
  c.id = id;
  c.weights.assign(100, w);
  c.provenance.fault_signature = {1, 1, 1, 1, 2, 1, 2};
  return c;
}

TEST(MemoryStore, RoundTripAndReopen) {
  const auto file = fresh_db("roundtrip");
  {
    MemoryStore s(file);
    EXPECT_TRUE(s.integrity_ok());
    EXPECT_EQ(s.revision(), 0);
    EXPECT_EQ(s.load_resources(), ResourceMemory{});
    ResourceMemory r;
    r.excluded[4] = true;
    r.r[4] = ResourceMemory::kExcludedR;
    const Controller c = make_controller("c1", 0.125);
    ASSERT_TRUE(s.commit(r, &c));
    ASSERT_TRUE(s.put_controller(make_controller("c2", -1.0 / 3.0)));
    EXPECT_EQ(s.revision(), 2);
  }
  MemoryStore s(file);
  EXPECT_TRUE(s.load_resources().excluded[4]);
  EXPECT_EQ(s.load_resources().r[4], ResourceMemory::kExcludedR);
  const auto list = s.list_controllers();
  ASSERT_EQ(list.size(), 2u);
  EXPECT_EQ(list[0].id, "c1");
  EXPECT_EQ(list[1].fault_signature, (FaultSignature{1, 1, 1, 1, 2, 1, 2}));
  EXPECT_EQ(*s.get_controller("c2"), make_controller("c2", -1.0 / 3.0));
  EXPECT_FALSE(s.get_controller("nope").has_value());
  std::filesystem::remove_all(file.parent_path());
}

// The planner's mode record: a round trip of every field, written in one transaction with a
// controller, and a row edited to nonsense is refused by name without being changed.
TEST(MemoryStore, TheModeRecordRoundTripsAndABadRowIsNamed) {
  const auto file = fresh_db("mode");
  {
    MemoryStore s(file);
    EXPECT_FALSE(s.load_mode().has_value());
    ModeRecord m;
    m.mode = PlannerMode::kLearning;
    m.faults = {1, 1, 1, 1, 2, 1, 2};
    m.active_controller = "3";
    m.learning_attempts = 1;
    m.relearns = 2;
    m.windows_on_learned = -1;
    m.order_seq = 1797000000123456ull;  // microseconds since 1970, as the planner numbers commands
    m.order_step = 4242;
    m.order_budget = 37.5;
    m.launch = "agents-123-1797000000.5";
    const Controller c = make_controller("4", 0.5);
    ASSERT_TRUE(s.commit(nullptr, &c, &m));
    EXPECT_EQ(s.revision(), 1);
    ASSERT_TRUE(s.load_mode().has_value());
    EXPECT_EQ(*s.load_mode(), m);
    m.mode = PlannerMode::kShutdown;
    ASSERT_TRUE(s.save_mode(m));
  }
  MemoryStore s(file);
  ASSERT_TRUE(s.load_mode().has_value());
  EXPECT_EQ(s.load_mode()->mode, PlannerMode::kShutdown);
  EXPECT_EQ(s.load_mode()->order_seq, 1797000000123456ull);
  EXPECT_TRUE(s.get_controller("4").has_value());
  EXPECT_EQ(s.revision(), 2);
  // Hand-edited rows.
  for (const char* edit :
       {"UPDATE planner_mode SET mode = 'dancing';", "UPDATE planner_mode SET faults = '1,2';",
        "UPDATE planner_mode SET faults = '1,1,1,x,1,1,1';", "UPDATE planner_mode SET relearns = -4;"}) {
    {
      sqlite3* db = nullptr;
      ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
      ASSERT_EQ(sqlite3_exec(db, "UPDATE planner_mode SET mode = 'shutdown', faults = '1,1,1,1,2,1,2', relearns = 2;",
                             nullptr, nullptr, nullptr),
                SQLITE_OK);
      ASSERT_EQ(sqlite3_exec(db, edit, nullptr, nullptr, nullptr), SQLITE_OK);
      sqlite3_close(db);
    }
    try {
      (void)s.load_mode();
      ADD_FAILURE() << edit << ": no error";
    } catch (const std::runtime_error& e) {
      const std::string what = e.what();
      EXPECT_NE(what.find(file.string()), std::string::npos) << what;
      EXPECT_NE(what.find("planner_mode"), std::string::npos) << what;
      EXPECT_NE(what.find("DELETE FROM planner_mode"), std::string::npos) << what;
    }
    EXPECT_EQ(s.revision(), 2) << "a refused row changes nothing";
  }
  std::filesystem::remove_all(file.parent_path());
}

// Hand-edited or foreign rows are refused with the file, the table, the row and the fix — not
// used without a word (r = 'abc' read as 0, -5, 1e300) or ended in "planner error stoi" (a bad
// fault signature) or "no such column: id" without the file's name (another schema).
TEST(MemoryStore, BadResourceAndControllerRowsAndAForeignSchemaAreNamed) {
  const auto file = fresh_db("rows");
  {
    MemoryStore s(file);
    ResourceMemory res;
    res.r[4] = 10.0;
    const Controller c = make_controller("7", 0.25);
    ASSERT_TRUE(s.commit(&res, &c, nullptr));
    EXPECT_EQ(s.load_resources(), res);
    ASSERT_EQ(s.list_controllers().size(), 1u);
    EXPECT_EQ(s.list_controllers()[0].fault_signature, (FaultSignature{1, 1, 1, 1, 2, 1, 2}));
  }
  const auto edit = [&](const char* sql) {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(file.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, sql, nullptr, nullptr, nullptr), SQLITE_OK) << sql;
    sqlite3_close(db);
  };
  const auto error_of = [&](const std::function<void(MemoryStore&)>& read) {
    MemoryStore s(file);
    try {
      read(s);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  for (const char* v : {"'abc'", "-5", "1e300", "0"}) {
    const std::string sql = std::string("UPDATE resources SET r = ") + v + " WHERE module = 0;";
    edit(sql.c_str());
    const auto e = error_of([](MemoryStore& s) { (void)s.load_resources(); });
    EXPECT_NE(e.find(file.string() + ": table resources, module 0: r "), std::string::npos) << v << ": " << e;
    EXPECT_NE(e.find("DELETE FROM resources"), std::string::npos) << e;
  }
  edit("UPDATE resources SET r = 2.0 WHERE module = 0;");
  EXPECT_EQ(error_of([](MemoryStore& s) { (void)s.load_resources(); }), "no error");
  for (const char* sig : {"1,1,x", "1,1,1,1,1,1", "1,1,1,1,1,1,1,1", "1,1,1,1,1,1,999", "-1,1,1,1,1,1,1", ""}) {
    edit((std::string("UPDATE controllers SET fault_signature = '") + sig + "' WHERE id = '7';").c_str());
    const auto e = error_of([](MemoryStore& s) { (void)s.list_controllers(); });
    EXPECT_NE(e.find(file.string() + ": table controllers, id '7': fault_signature '" + sig + "'"), std::string::npos)
        << sig << ": " << e;
    EXPECT_NE(e.find("DELETE FROM controllers WHERE id = '7';"), std::string::npos) << e;
  }
  // Another program's database under the planner's file name.
  const auto foreign = file.parent_path() / "foreign.db";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE controllers (seq INTEGER, name TEXT);", nullptr, nullptr, nullptr),
              SQLITE_OK);
    sqlite3_close(db);
  }
  try {
    MemoryStore s(foreign);
    ADD_FAILURE() << "a foreign schema was opened";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(foreign.string()), std::string::npos) << what;
    EXPECT_NE(what.find("table controllers is not the one of a marc planner memory (nothing was changed)"),
              std::string::npos)
        << what;
    EXPECT_NE(what.find("delete or move the file"), std::string::npos) << what;
  }
  // Nothing was changed: still one table, no WAL mode.
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
    sqlite3_stmt* q = nullptr;
    ASSERT_EQ(sqlite3_prepare_v2(db, "SELECT count(*) FROM sqlite_master;", -1, &q, nullptr), SQLITE_OK);
    ASSERT_EQ(sqlite3_step(q), SQLITE_ROW);
    EXPECT_EQ(sqlite3_column_int(q, 0), 1);
    sqlite3_finalize(q);
    sqlite3_close(db);
  }
  EXPECT_FALSE(std::filesystem::exists(foreign.string() + "-wal"));
  std::filesystem::remove_all(file.parent_path());
}

// The journal of stops (issue 23 §4): oldest first, the newest kStopsKept kept, the revision
// untouched, and across a reopen; a foreign `stops` table is refused like the others.
TEST(MemoryStore, TheJournalOfStopsKeepsTheNewestAndSurvivesAReopen) {
  const auto file = fresh_db("stops");
  std::int64_t revision = 0;
  {
    MemoryStore s(file);
    EXPECT_TRUE(s.stops().empty());
    revision = s.revision();
    for (std::uint64_t i = 0; i < kStopsKept + 5; ++i) {
      StopRecord r{"2026-12-24T08:00:00Z", "sys-" + std::to_string(i), i * 10, "running", "signal 15 (Terminated)"};
      ASSERT_TRUE(s.record_stop(r).ok);
    }
    EXPECT_EQ(s.revision(), revision);
  }
  MemoryStore s(file);
  const auto all = s.stops();
  ASSERT_EQ(all.size(), kStopsKept);
  EXPECT_EQ(all.front().launch, "sys-5");  // the first 5 are gone
  EXPECT_EQ(all.back().launch, "sys-" + std::to_string(kStopsKept + 4));
  EXPECT_EQ(all.back().step, (kStopsKept + 4) * 10);
  EXPECT_EQ(all.back().mode, "running");
  EXPECT_EQ(all.back().cause, "signal 15 (Terminated)");
  const auto last = s.stops(1);
  ASSERT_EQ(last.size(), 1u);
  EXPECT_EQ(last[0].launch, all.back().launch);

  const auto foreign = file.parent_path() / "foreign.db";
  {
    sqlite3* db = nullptr;
    ASSERT_EQ(sqlite3_open(foreign.c_str(), &db), SQLITE_OK);
    ASSERT_EQ(sqlite3_exec(db, "CREATE TABLE stops (id INTEGER, what TEXT);", nullptr, nullptr, nullptr), SQLITE_OK);
    sqlite3_close(db);
  }
  try {
    MemoryStore f(foreign);
    ADD_FAILURE() << "a foreign stops table was opened";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("table stops is not the one of a marc planner memory"), std::string::npos)
        << e.what();
  }
  std::filesystem::remove_all(file.parent_path());
}

TEST(MemoryStore, OpenFailureNamesTheFile) {
  try {
    MemoryStore s("/nonexistent_dir_marc/planner.db");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent_dir_marc/planner.db"), std::string::npos);
  }
}

// The WAL journal the crash safety relies on is checked, not assumed: where SQLite cannot use
// it (an in-memory database keeps journal mode "memory" without an error) opening fails.
TEST(MemoryStore, RefusesADatabaseWhereWalDoesNotTakeEffect) {
  try {
    MemoryStore s(":memory:");
    FAIL() << "an in-memory database (no WAL) was accepted";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("planner memory :memory:"), std::string::npos) << what;
    EXPECT_NE(what.find("journal_mode=WAL did not take effect: the journal mode is 'memory'"), std::string::npos)
        << what;
  }
  // A file database is in WAL mode: its -wal file is there while the store is open.
  const auto file = fresh_db("wal");
  {
    MemoryStore s(file);
    ASSERT_TRUE(s.save_resources(ResourceMemory{}));
    EXPECT_TRUE(std::filesystem::exists(file.string() + "-wal"));
  }
  std::filesystem::remove_all(file.parent_path());
}

// Child: transaction n writes r[i] = n for all modules, excluded = n % 2, controller "c<n>",
// revision n. The parent SIGKILLs it at random instants and checks that the database opens,
// passes integrity_check and shows exactly one whole transaction's state.
[[noreturn]] void writer_child(const std::filesystem::path& file) {
  try {
    MemoryStore s(file);
    std::int64_t n = s.revision();
    for (;;) {
      ++n;
      ResourceMemory r;
      for (std::size_t i = 0; i < kNumSensorModules; ++i) {
        r.r[i] = static_cast<double>(n);
        r.excluded[i] = (n % 2) == 1;
      }
      const Controller c =
          make_controller(controller_id(n), 1e-3 * static_cast<double>(n));  // within kMaxControllerWeight
      if (!s.commit(r, &c)) _exit(3);
    }
  } catch (...) {
    _exit(2);
  }
}

TEST(MemoryStore, SurvivesSigkillAtRandomPoints) {
  const auto file = fresh_db("kill");
  { MemoryStore init(file); }
  std::mt19937 gen(2013);
  std::uniform_int_distribution<int> delay_us(1000, 60000);
  std::int64_t last_rev = 0;
  int progressed = 0;
  for (int kill = 0; kill < 30; ++kill) {
    const pid_t pid = ::fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) writer_child(file);
    std::this_thread::sleep_for(std::chrono::microseconds(delay_us(gen)));
    ASSERT_EQ(::kill(pid, SIGKILL), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFSIGNALED(status)) << "child exited early with " << WEXITSTATUS(status);

    MemoryStore s(file);
    ASSERT_TRUE(s.integrity_ok()) << "kill " << kill;
    const std::int64_t rev = s.revision();
    ASSERT_GE(rev, last_rev) << "a committed transaction was lost";
    if (rev > last_rev) ++progressed;
    last_rev = rev;
    const ResourceMemory r = s.load_resources();
    for (std::size_t i = 0; i < kNumSensorModules; ++i) {
      if (rev == 0) break;
      ASSERT_EQ(r.r[i], static_cast<double>(rev)) << "torn write at kill " << kill;
      ASSERT_EQ(r.excluded[i], (rev % 2) == 1);
    }
    const auto list = s.list_controllers();
    ASSERT_EQ(static_cast<std::int64_t>(list.size()), rev);
    if (rev > 0) {
      ASSERT_EQ(list.back().id, controller_id(rev));
      const auto c = s.get_controller(list.back().id);
      ASSERT_TRUE(c.has_value());
      ASSERT_EQ(c->weights.front(), 1e-3 * static_cast<double>(rev));
    }
  }
  EXPECT_GT(progressed, 5) << "the writer hardly ever committed";
  std::printf("[kill] 30 kills, %d advanced the revision, final revision %lld\n", progressed,
              static_cast<long long>(last_rev));
  std::filesystem::remove_all(file.parent_path());
}

}  // namespace
}  // namespace marc::brains
