// Storage on whole 64-byte cache lines, for the kernels' caller-owned buffers.
#pragma once

#include <cstddef>
#include <cstdlib>
#include <new>
#include <vector>

namespace bsac::kernels {

// A buffer starts on a cache line and fills its last line alone: vector loads never split a
// line, and threads writing two different buffers never write the same line (at batch 1 the
// per-task buffers of a split forward are a few floats each; packed by malloc they would share
// lines between cores, and every write would move the line from one core to the other).
template <typename T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() = default;
  template <typename U>
  explicit CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) {
    const size_t bytes = (n * sizeof(T) + 63) / 64 * 64;
    void* p = std::aligned_alloc(64, bytes == 0 ? 64 : bytes);
    if (p == nullptr) throw std::bad_alloc();
    return static_cast<T*>(p);
  }
  void deallocate(T* p, size_t) { std::free(p); }
  bool operator==(const CacheLineAllocator&) const { return true; }
};

using AlignedFloats = std::vector<float, CacheLineAllocator<float>>;

}  // namespace bsac::kernels
