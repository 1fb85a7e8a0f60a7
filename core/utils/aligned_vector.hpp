/// @file std::vector with cache-line (64 byte) alignment for SIMD arrays.
#pragma once

#include <cstddef>
#include <new>
#include <vector>

namespace cellflow {

template <typename T> struct CacheAlignedAllocator {
  using value_type = T;
  static constexpr std::align_val_t alignment{64};
  CacheAlignedAllocator() = default;
  template <typename U> CacheAlignedAllocator(CacheAlignedAllocator<U> const &) noexcept {}
  T *allocate(std::size_t n) { return static_cast<T *>(::operator new(n * sizeof(T), alignment)); }
  void deallocate(T *p, std::size_t) noexcept { ::operator delete(p, alignment); }
  template <typename U> bool operator==(CacheAlignedAllocator<U> const &) const { return true; }
  template <typename U> bool operator!=(CacheAlignedAllocator<U> const &) const { return false; }
};

template <typename T> using aligned_vector = std::vector<T, CacheAlignedAllocator<T>>;

} // namespace cellflow
