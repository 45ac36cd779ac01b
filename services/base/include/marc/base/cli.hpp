// What every marc command line shares (issue 21): one exit-code table and one way out of a
// parse error. Header-only over CLI11 (Debian's libcli11-dev).
#pragma once

#include <CLI/CLI.hpp>

namespace marc {

// Every binary's exit status (marc --help's footer, docs/services.md "Exit status").
inline constexpr int kExitOk = 0;       // done: the goal reached, the file written, ...
inline constexpr int kExitFailed = 1;   // the job's own failure: goal not reached, an invariant
                                        // failed, nothing recorded, no answer
inline constexpr int kExitUsage = 2;    // usage or configuration error (nothing was started)
inline constexpr int kExitRefused = 3;  // the system refused or fell short: an injection the
                                        // plant refused, a goal reached degraded

inline constexpr const char* kExitTable =
    "Exit status: 0 done; 1 the job failed (goal not reached, invariant failed, nothing recorded, no answer); "
    "2 usage or configuration error; 3 refused or degraded (an injection the plant refused, a goal reached "
    "without a process the supervisor gave up on).";

// Every option made from now on on `app` and its subcommands shows its default in --help
// (CLI11 shows one only where asked: `marc record --help` said nothing of zstd or 1 MiB chunks).
inline void show_defaults(CLI::App& app) { app.option_defaults()->always_capture_default(); }

// --help and --version print and give 0; every other parse error (CLI11's own codes 105, 106,
// 109, ...) prints CLI11's message and gives kExitUsage.
inline int exit_of(const CLI::App& app, const CLI::ParseError& e) { return app.exit(e) == 0 ? kExitOk : kExitUsage; }

}  // namespace marc
