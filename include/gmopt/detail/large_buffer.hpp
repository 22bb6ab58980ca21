#pragma once
// A zero-initialised, cache-line aligned array for the solvers' big state (messages, converted unaries, adjacency).
// Not API.
//
// Why not std::vector: buffers of several megabytes are touched first when they are zeroed, and on Linux every 4 KiB
// page costs a fault then (on the virtual machines we measure on, a 28 MB message array took 40-140 ms to zero) and
// a TLB entry later. From 4 MiB on, the buffer is aligned to 2 MiB and the kernel is asked for transparent huge
// pages (madvise(MADV_HUGEPAGE), which matters where THP is in "madvise" mode, the usual default): 512 times fewer
// faults and TLB entries. Elsewhere, or if the kernel says no, it is an ordinary aligned allocation.
// On Linux this header includes <sys/mman.h> (POSIX names such as mmap and MAP_* in the global namespace); define
// GMOPT_NO_HUGE_PAGES before including gmopt to leave it out and allocate normally.

#include <algorithm>
#include <cstddef>
#include <memory>
#include <new>

#include <type_traits>

#if defined(__linux__) && !defined(GMOPT_NO_HUGE_PAGES)
#include <sys/mman.h>
#define GMOPT_DETAIL_MADVISE_HUGEPAGE 1
#endif

namespace gmopt::detail {

template <class V>
class LargeBuffer {
  static_assert(std::is_trivially_copyable_v<V> && std::is_trivially_default_constructible_v<V>,
                "LargeBuffer holds plain data (numbers, structs of numbers): its storage is raw memory, zero-filled");

 public:
  /// n zeroed elements (the old contents are dropped); with zero = false their values are unspecified, for a
  /// caller that writes every element before it reads one (saves a pass over fresh memory).
  void reset(std::size_t n, bool zero = true) {
    data_.reset();
    size_ = n;
    if (n == 0) return;
    const std::size_t bytes = n * sizeof(V);
    const std::size_t align = bytes >= kHugeFrom ? kHugePage : 64;
    const std::size_t rounded = (bytes + align - 1) / align * align;
    V* p = static_cast<V*>(::operator new(rounded, std::align_val_t{align}));
    data_ = std::unique_ptr<V[], Free>(p, Free{align});
#if defined(GMOPT_DETAIL_MADVISE_HUGEPAGE) && defined(MADV_HUGEPAGE)
    if (align == kHugePage) (void)::madvise(p, rounded, MADV_HUGEPAGE);  // a hint: failure is harmless
#endif
    if (zero) std::fill_n(p, n, V{});
  }
  V* data() noexcept { return data_.get(); }
  const V* data() const noexcept { return data_.get(); }
  std::size_t size() const noexcept { return size_; }
  V& operator[](std::size_t i) noexcept { return data_[i]; }
  const V& operator[](std::size_t i) const noexcept { return data_[i]; }

 private:
  static constexpr std::size_t kHugePage = std::size_t{2} << 20;
  static constexpr std::size_t kHugeFrom = std::size_t{4} << 20;
  struct Free {
    std::size_t align = 64;
    void operator()(V* p) const noexcept { ::operator delete(p, std::align_val_t{align}); }
  };
  std::unique_ptr<V[], Free> data_{nullptr, Free{}};
  std::size_t size_ = 0;
};

}  // namespace gmopt::detail
