#pragma once
// Memory for the landmark model's leaf array backed by transparent huge pages.
// The predictor reads one leaf of every tree per frame (7500 trees of dlib's
// model), each on a different 4 KB page of the 32 MB array: with 4 KB pages
// nearly every read is a TLB miss, with 2 MB pages the array needs 16 TLB
// entries. THP is usually in `madvise` mode (Debian, Raspberry Pi OS), so the
// process must ask, before the memory is first written: the loader fills the
// array straight after allocating it from this resource.

#include <cstddef>
#include <memory_resource>

namespace mien {

class HugePageMemory : public std::pmr::memory_resource {
 public:
  // Reads the kernel's THP size (2 MiB on x86-64 and on arm64 with 4 KB
  // pages, 32 MiB with the Pi 5's 16 KB pages); 2 MiB where it cannot tell.
  HugePageMemory();

  size_t hugePageBytes() const { return hugePageBytes_; }
  // Whether the last block of at least a huge page was advised (madvise
  // succeeded); false where THP is off or absent: its pages are then normal.
  bool lastAdviceTaken() const { return lastAdviceTaken_; }

 private:
  // Blocks of at least one huge page are aligned to it, rounded up to whole
  // huge pages (the tail would otherwise stay on small pages) and advised
  // MADV_HUGEPAGE; a failing madvise is ignored. Smaller blocks are plain.
  void* do_allocate(size_t bytes, size_t alignment) override;
  void do_deallocate(void* p, size_t bytes, size_t alignment) override;
  bool do_is_equal(const std::pmr::memory_resource& other) const noexcept override {
    return this == &other;
  }

  size_t hugePageBytes_;
  bool lastAdviceTaken_ = false;
};

// The process's one instance (lives until exit, so any model may use it).
HugePageMemory* hugePageMemory();

}  // namespace mien
