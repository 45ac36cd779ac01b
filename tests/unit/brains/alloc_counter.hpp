// Allocation counting for the zero-allocation tests: the test binary replaces the global
// operator new; counting is on only inside an AllocationScope.
#pragma once

#include <cstddef>

namespace marc::brains::test {

// Number of operator-new calls made while a scope was active.
std::size_t allocation_count();

class AllocationScope {
 public:
  AllocationScope();
  ~AllocationScope();
  AllocationScope(const AllocationScope&) = delete;
  AllocationScope& operator=(const AllocationScope&) = delete;
  std::size_t allocations() const;

 private:
  std::size_t start_;
};

}  // namespace marc::brains::test
