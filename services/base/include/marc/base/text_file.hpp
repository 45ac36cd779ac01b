// A whole text file written at once, for the tools' --json / --report outputs. Header-only.
#pragma once

#include <fstream>
#include <stdexcept>
#include <string>

namespace marc {

// `text` and a newline into `path` (nothing when no path was given). Throws std::runtime_error
// naming `what` (the option) and the path when the file cannot be opened or written.
inline void write_text(const std::string& path, const std::string& text, const char* what) {
  if (path.empty()) return;
  std::ofstream f(path);
  if (!f) throw std::runtime_error(std::string(what) + ": cannot write " + path);
  f << text << "\n";
  if (!f.flush()) throw std::runtime_error(std::string(what) + ": writing " + path + " failed");
}

}  // namespace marc
