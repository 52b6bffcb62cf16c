#include "core/allocator.h"

#include <cstdlib>  // defines __GLIBC__ where the C library is glibc
#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace mocarc {

void keep_freed_memory() {
#if defined(__GLIBC__)
  constexpr int kMappedFromBytes = 32 << 20;  // the most glibc takes on 64-bit systems
  constexpr int kTrimmedPastBytes = 256 << 20;
  mallopt(M_MMAP_THRESHOLD, kMappedFromBytes);
  mallopt(M_TRIM_THRESHOLD, kTrimmedPastBytes);
#endif
}

}  // namespace mocarc
