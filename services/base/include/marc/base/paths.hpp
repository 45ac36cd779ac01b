// Where a marc binary finds its data (issue 21): an installed marc keeps it in <prefix>/share/marc
// beside <prefix>/bin (GNUInstallDirs), so it is looked up relative to the running executable;
// a build tree has no share/ and falls back to the source tree the binary was built from.
// Header-only.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>

namespace marc {

// The directory of the running executable ("." when /proc/self/exe cannot be read).
inline std::string self_exe_dir() {
  char buf[4096];
  const ssize_t n = ::readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return ".";
  return std::filesystem::path(std::string(buf, static_cast<std::size_t>(n))).parent_path().string();
}

// <exe dir>/../share/marc/<rel> when it exists (an installed marc), else nothing.
inline std::optional<std::string> installed_data(std::string_view rel) {
  const auto p = std::filesystem::path(self_exe_dir()).parent_path() / "share" / "marc" / rel;
  std::error_code ec;
  if (std::filesystem::exists(p, ec)) return p.lexically_normal().string();
  return std::nullopt;
}

}  // namespace marc
