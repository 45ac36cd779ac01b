// MARC_CHECK(cond): an invariant that stays checked in every build (assert() is compiled out in
// RelWithDebInfo, the build CI and the demo run). A broken invariant is a bug, not bad input:
// the process says where and what, and aborts (a core for the post-mortem; the supervisor
// restarts the process). Bad input is a marc::Status (marc/base/status.hpp) or an exception.
#pragma once

#include <cstdio>
#include <cstdlib>

namespace marc::detail {
[[noreturn]] inline void check_failed(const char* expr, const char* file, int line) {
  std::fprintf(stderr, "marc: invariant broken at %s:%d: %s\n", file, line, expr);
  std::fflush(stderr);
  std::abort();
}
}  // namespace marc::detail

#define MARC_CHECK(cond) ((cond) ? static_cast<void>(0) : ::marc::detail::check_failed(#cond, __FILE__, __LINE__))
