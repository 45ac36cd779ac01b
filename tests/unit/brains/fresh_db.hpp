// A planner database file of its own for one test: <TMPDIR>/marc_brains_<name>_<pid>/planner.db,
// the directory emptied first.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <string>

namespace marc::brains::test {

inline std::filesystem::path fresh_db(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("marc_brains_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir / "planner.db";
}

}  // namespace marc::brains::test
