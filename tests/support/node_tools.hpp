// Test support: tests/tools/mcap_node (the JavaScript registry's MCAP, omgidl and Foxglove
// WebSocket libraries) made ready in a build directory: its files copied, `npm ci` run once
// (the npm registry or a warm cache is needed). Returns "" when ready, else what went wrong.
#pragma once

#include <cstdlib>
#include <filesystem>
#include <string>
#include <vector>

#include "support/process.hpp"

namespace marc::test {

inline bool have_node() { return std::system("command -v node >/dev/null 2>&1") == 0; }

inline std::string prepare_node_tools(const std::string& src, const std::string& work,
                                      const std::vector<std::string>& scripts) {
  namespace fs = std::filesystem;
  fs::create_directories(work);
  std::vector<std::string> files{"package.json", "package-lock.json", "mcap_common.mjs"};
  files.insert(files.end(), scripts.begin(), scripts.end());
  for (const auto& f : files) fs::copy_file(src + "/" + f, work + "/" + f, fs::copy_options::overwrite_existing);
  // A node_modules of an older package.json lacks what a newer one added: the lock file decides.
  const bool current = fs::exists(work + "/node_modules/.package-lock.json") &&
                       fs::exists(work + "/node_modules/@foxglove/ws-protocol") &&
                       fs::exists(work + "/node_modules/@foxglove/schemas") &&
                       fs::exists(work + "/node_modules/@foxglove/omgidl-serialization");
  if (current) return {};
  const std::string npm = "cd '" + work + "' && npm ci --no-audit --no-fund --ignore-scripts > npm.log 2>&1";
  if (std::system(npm.c_str()) != 0) {
    return "npm ci failed (the npm registry or a warm cache is needed)\n" + slurp(work + "/npm.log");
  }
  return {};
}

}  // namespace marc::test
