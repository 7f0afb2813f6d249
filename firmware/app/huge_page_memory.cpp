#include "huge_page_memory.h"

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <new>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace mien {

namespace {

constexpr size_t kDefaultHugePageBytes = size_t{2} << 20;

size_t roundUp(size_t n, size_t to) {
  return (n + to - 1) / to * to;
}

}  // namespace

HugePageMemory::HugePageMemory() : hugePageBytes_(kDefaultHugePageBytes) {
  std::ifstream in("/sys/kernel/mm/transparent_hugepage/hpage_pmd_size");
  size_t bytes = 0;
  // A power of two of at least 64 KB, or the file is not what we think.
  if (in >> bytes && bytes >= (size_t{64} << 10) && (bytes & (bytes - 1)) == 0)
    hugePageBytes_ = bytes;
}

void* HugePageMemory::do_allocate(size_t bytes, size_t alignment) {
  const bool huge = bytes >= hugePageBytes_;
  const size_t size = huge ? roundUp(bytes, hugePageBytes_) : std::max<size_t>(bytes, 1);
  alignment = std::max(alignment, huge ? hugePageBytes_ : sizeof(void*));
  void* p = nullptr;
  if (posix_memalign(&p, alignment, size) != 0) throw std::bad_alloc();
  if (huge) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    lastAdviceTaken_ = madvise(p, size, MADV_HUGEPAGE) == 0;
#else
    lastAdviceTaken_ = false;
#endif
  }
  return p;
}

void HugePageMemory::do_deallocate(void* p, size_t /*bytes*/, size_t /*alignment*/) {
  std::free(p);  // posix_memalign's blocks, advised or not
}

HugePageMemory* hugePageMemory() {
  static HugePageMemory memory;
  return &memory;
}

}  // namespace mien
