#pragma once
// Global allocation counter (replaces operator new/delete in the binary that links
// alloc_counter.cpp). Used to prove the control step allocates nothing.
#include <cstdint>

namespace marc::test {
/// Number of operator new calls since program start.
std::uint64_t allocation_count();
}  // namespace marc::test
