#include "core/allocator.h"

#include <cstdlib>  // defines __GLIBC__ where the C library is glibc
#if defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdint>
#endif

namespace mocarc {

#if defined(__GLIBC__)
namespace {

// The heap grows with brk, so a block taken and freed at once leaves that much of it mapped (the
// trim threshold keeps it) for the allocations that follow. Advice on it is a hint: where the
// kernel has no transparent huge pages, or the block came from mmap, nothing changes.
void advise_huge_pages_for_heap(std::size_t bytes) {
  constexpr std::uintptr_t kHugePage = std::uintptr_t{2} << 20;
  const auto break_before = reinterpret_cast<std::uintptr_t>(sbrk(0));
  void* block = std::malloc(bytes);
  if (block == nullptr) return;
  const auto start = reinterpret_cast<std::uintptr_t>(block);
  const auto break_after = reinterpret_cast<std::uintptr_t>(sbrk(0));
  std::free(block);
  // On the brk heap, and grown for it: the block ends past the old break, within the new one.
  if (start + bytes <= break_before || start + bytes > break_after) return;
  const std::uintptr_t first = (start + kHugePage - 1) & ~(kHugePage - 1);
  const std::uintptr_t last = (start + bytes) & ~(kHugePage - 1);
  if (last > first) madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);
}

}  // namespace
#endif

void keep_freed_memory() {
#if defined(__GLIBC__)
  constexpr int kMappedFromBytes = 32 << 20;  // the most glibc takes on 64-bit systems
  constexpr int kTrimmedPastBytes = 256 << 20;
  constexpr std::size_t kHugePageHeapBytes = std::size_t{30} << 20;  // below kMappedFromBytes
  mallopt(M_MMAP_THRESHOLD, kMappedFromBytes);
  mallopt(M_TRIM_THRESHOLD, kTrimmedPastBytes);
  advise_huge_pages_for_heap(kHugePageHeapBytes);
#endif
}

void share_main_heap() {
#if defined(__GLIBC__)
  mallopt(M_ARENA_MAX, 1);
#endif
}

}  // namespace mocarc
