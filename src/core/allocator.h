// Process-wide allocator settings, made once at start by a program's main (mocarc, and the decode
// benchmark that measures it).
#pragma once

namespace mocarc {

// glibc's malloc gives the free top of its heaps back to the kernel past a threshold that it
// adapts as it goes, and maps blocks past another one with mmap, to unmap them when freed. A
// decode's frames (hundreds of kilobytes to megabytes) then fault their pages in again on every
// call, and which way a block goes flips with the allocation history: the same decode took one
// or three times as long from one run to the next (docs/architecture.md, "Memory"). This keeps
// blocks below 32 MB on the heap and freed memory in the process until 256 MB of it is free,
// and asks the kernel to back the first 30 MB of the heap with 2 MB pages where it offers
// transparent huge pages on request: a decode of a few thousand frames touches megabytes once,
// and faulting them in 4 kB at a time was a third of a short command's time
// (docs/architecture.md, "Memory").
void keep_freed_memory();

// For a short command whose few threads each allocate megabytes once (extract's decode
// workers): every thread allocates from the main heap, which keep_freed_memory() put on huge
// pages, instead of from an arena of its own that faults its 4 kB pages in one by one. Call it
// before the threads start. Threads then share malloc's lock, which threads that decode and
// format between allocations barely meet.
void share_main_heap();

}  // namespace mocarc
