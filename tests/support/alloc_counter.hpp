#pragma once
// Global allocation counter: a binary that links marc_test_alloc (tests/CMakeLists.txt) has every
// operator new replaced by a counting one. Used to prove per-step paths allocate nothing.
// (Eigen's dynamic matrices call malloc directly and are not seen; the code under test uses
// fixed-size ones.)
#include <cstdint>

namespace marc::test {

/// Number of operator new calls since program start.
std::uint64_t allocation_count();

/// Allocations made while the scope is alive (by any thread).
class AllocationScope {
 public:
  AllocationScope() : start_(allocation_count()) {}
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  std::uint64_t allocations() const { return allocation_count() - start_; }

 private:
  std::uint64_t start_;
};

}  // namespace marc::test
