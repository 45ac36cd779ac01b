// The controller of `marc train --seed 3` (in-process, ~9 s of one core) that the system-level
// tests and benchmarks give their planners (the first controller, SPEC §6.4).
//
// Trained once per build of the libraries that make it, not once per test: ctest runs every case
// in a process of its own, and ~40 cases of the integration binaries each spent ~8 s of CPU
// training the same deterministic controller beside realtime missions. The file is kept in
// MARC_TEST_CACHE_DIR under a key made of the inode, size and modification time of each file in
// MARC_TEST_TRAINER_LIBS (libmarc_train, libmarc_plant, libmarc_brains_*: what the training runs;
// a change to any of them rebuilds it and so misses the cache); two cases starting together train once (flock). A
// binary not relinked after those libraries changed (a partial build) would read the newer libraries' controller: build
// everything before ctest, as scripts/test does. Without MARC_TEST_CACHE_DIR (a binary built outside marc_add_gtest)
// every call trains.
#pragma once

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <system_error>

#include <stdlib.h>

#include "marc/brains/controller.hpp"
#include "marc/train/train.hpp"

namespace marc::test {

inline marc::train::TrainReport train_seed3(const std::filesystem::path& out_dir = {}) {
  marc::train::TrainOptions t;
  t.seed = 3;
  t.out_dir = out_dir;
  t.evaluate_case1 = false;
  t.write_png = false;
  auto r = marc::train::train(t);
  if (!r.converged) throw std::runtime_error("marc train --seed 3 did not converge (" + out_dir.string() + ")");
  return r;
}

// The cached controller file of this build (trained on a miss).
inline std::filesystem::path cached_seed3_file() {
  namespace fs = std::filesystem;
#ifdef MARC_TEST_CACHE_DIR
  const fs::path dir = MARC_TEST_CACHE_DIR;
  const auto identity = [](const std::string& path) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) throw std::runtime_error("trained.hpp: cannot stat " + path);
    return std::to_string(st.st_ino) + "-" + std::to_string(st.st_size) + "-" + std::to_string(st.st_mtim.tv_sec) +
           "." + std::to_string(st.st_mtim.tv_nsec);
  };
  // Every binary that includes this header links the trainer, so marc_add_gtest gives it
  // MARC_TEST_TRAINER_LIBS beside MARC_TEST_CACHE_DIR.
  const std::string name = "libs";
  std::string ids;
  const std::string libs = MARC_TEST_TRAINER_LIBS;
  for (std::size_t from = 0; from <= libs.size();) {
    const std::size_t to = std::min(libs.find(':', from), libs.size());
    ids += identity(libs.substr(from, to - from)) + "_";
    from = to + 1;
  }
  const std::string key = name + "-" + std::to_string(std::hash<std::string>{}(ids));
  fs::path file = dir / ("seed3-" + key + ".json");
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw std::runtime_error("trained.hpp: cannot make the test cache " + dir.string() + ": " + ec.message());
  const fs::path lock = dir / (name + ".lock");
  const int fd = ::open(lock.c_str(), O_CREAT | O_RDWR | O_CLOEXEC, 0644);
  if (fd < 0 || ::flock(fd, LOCK_EX) != 0) throw std::runtime_error("trained.hpp: cannot lock " + lock.string());
  try {
    if (!fs::exists(file)) {
      // Older builds' files go first: one stays.
      for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string f = e.path().filename().string();
        if (f.rfind("seed3-" + name + "-", 0) == 0) fs::remove(e.path(), ec);
      }
      marc::brains::save_controller(train_seed3().controller, file);  // written to .tmp, renamed
    }
  } catch (...) {
    ::close(fd);
    throw;
  }
  ::close(fd);
  return file;
#else
  const fs::path dir = fs::temp_directory_path() / "marc_trained_seed3";
  return train_seed3(dir).controller_file;
#endif
}

// Its file, in dir/train.
inline std::filesystem::path train_controller(const std::filesystem::path& dir) {
  std::filesystem::path out = dir / "train" / marc::train::TrainOptions{}.controller_file;
  std::filesystem::create_directories(out.parent_path());
  std::filesystem::copy_file(cached_seed3_file(), out, std::filesystem::copy_options::overwrite_existing);
  return out;
}

// The controller itself (unit tests: no file). Equal to the trained one weight for weight (the
// JSON writes doubles so that they read back exactly; `TrainedCache.*` checks it).
inline marc::brains::Controller trained_controller() { return marc::brains::load_controller_file(cached_seed3_file()); }

// Where any fixed weights do (a sweep's structure, determinism): a 10-episode training of the
// same seed (~0.1 s, deterministic), made once per process.
inline const marc::brains::Controller& quick_controller() {
  static const marc::brains::Controller c = [] {
    marc::train::TrainOptions t;
    t.seed = 3;
    t.max_episodes = 10;
    t.evaluate_case1 = false;
    t.write_png = false;
    return marc::train::train(t).controller;
  }();
  return c;
}

// The variables the shipped agents* systems expand (${MARC_CASE} ...): one thesis case run of
// `marc launch` / `marc chaos` in directory `run` with `controller`.
inline void set_scenario_env(const std::string& thesis_case, int seed, const std::filesystem::path& run,
                             const std::filesystem::path& controller, int delay = 3) {
  ::setenv("MARC_CASE", thesis_case.c_str(), 1);
  ::setenv("MARC_SEED", std::to_string(seed).c_str(), 1);
  ::setenv("MARC_DELAY", std::to_string(delay).c_str(), 1);
  ::setenv("MARC_RUN_DIR", run.c_str(), 1);
  ::setenv("MARC_CONTROLLER", controller.c_str(), 1);
}

}  // namespace marc::test
