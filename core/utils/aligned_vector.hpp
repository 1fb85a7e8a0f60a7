/// @file std::vector with cache-line (64 byte) alignment for SIMD arrays.
/// Large arrays (the lattice fields) also ask for transparent huge pages.
#pragma once

#include <sys/mman.h>

#include <cstddef>
#include <new>
#include <vector>

namespace cellflow {

/// Arrays from this size on are aligned to 2 MiB and advised to use huge
/// pages (where the kernel leaves THP to madvise, as Debian does). The
/// coupling reads the 19 populations of scattered nodes, 19 arrays apart:
/// with 4 KiB pages nearly every read missed the TLB.
constexpr std::size_t huge_page_bytes = std::size_t{2} << 20;

template <typename T> struct CacheAlignedAllocator {
  using value_type = T;
  static constexpr std::align_val_t alignment{64};
  static constexpr std::align_val_t huge_alignment{huge_page_bytes};
  CacheAlignedAllocator() = default;
  template <typename U> CacheAlignedAllocator(CacheAlignedAllocator<U> const &) noexcept {}
  T *allocate(std::size_t n) {
    std::size_t const bytes = n * sizeof(T);
    if (bytes < 2 * huge_page_bytes)
      return static_cast<T *>(::operator new(bytes, alignment));
    void *const p = ::operator new(bytes, huge_alignment);
#ifdef MADV_HUGEPAGE
    ::madvise(p, bytes, MADV_HUGEPAGE); // a hint: failure leaves 4 KiB pages
#endif
    return static_cast<T *>(p);
  }
  void deallocate(T *p, std::size_t n) noexcept {
    if (n * sizeof(T) < 2 * huge_page_bytes)
      ::operator delete(p, alignment);
    else
      ::operator delete(p, huge_alignment);
  }
  template <typename U> bool operator==(CacheAlignedAllocator<U> const &) const {
    return true;
  }
  template <typename U> bool operator!=(CacheAlignedAllocator<U> const &) const {
    return false;
  }
};

template <typename T> using aligned_vector = std::vector<T, CacheAlignedAllocator<T>>;

} // namespace cellflow
