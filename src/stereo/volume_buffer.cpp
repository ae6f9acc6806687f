#include "diastereo/stereo/volume_buffer.hpp"

#include <sys/mman.h>

#include <cstdlib>

#include "diastereo/core/error.hpp"

namespace diastereo::stereo::detail {

namespace {
constexpr std::size_t kHugePage = std::size_t{2} << 20;
}

void* allocate_volume(std::size_t bytes) {
  const bool large = bytes >= 4 * kHugePage;
  const std::size_t alignment = large ? kHugePage : 64;
  const std::size_t rounded = (bytes + alignment - 1) / alignment * alignment;
  void* p = std::aligned_alloc(alignment, rounded == 0 ? alignment : rounded);
  if (!p)
    throw_resource_error("out of memory allocating ", bytes >> 20,
                         " MiB for the matching volumes: lower --memory-limit-mb to what the "
                         "machine has, tile smaller or narrow the disparity range");
#ifdef MADV_HUGEPAGE
  if (large) madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure changes nothing
#endif
  return p;
}

void free_volume(void* p) noexcept {
  std::free(p);
}

}  // namespace diastereo::stereo::detail
