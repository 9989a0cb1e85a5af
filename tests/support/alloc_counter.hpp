#pragma once
/// Counts heap allocations made by the current thread, so tests can prove a hot path allocates nothing after
/// warm-up. The global operator new of every test executable is replaced (alloc_counter.cpp).
#include <cstddef>

namespace duet::test {

/// Number of operator-new calls made by this thread since it started.
std::size_t allocationCount();

/// RAII scope: allocations() is the number of heap allocations made by this thread inside the scope.
class AllocationScope {
 public:
  AllocationScope() : start_(allocationCount()) {}
  [[nodiscard]] std::size_t allocations() const { return allocationCount() - start_; }

 private:
  std::size_t start_;
};

}  // namespace duet::test
