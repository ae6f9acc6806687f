#include "diastereo/stereo/volume_buffer.hpp"

#include <sys/mman.h>

#include <cstdlib>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "diastereo/core/error.hpp"

namespace diastereo::stereo::detail {

namespace {

constexpr std::size_t kHugePage = std::size_t{2} << 20;

// The large blocks of the last match, kept for the next one. A pipeline matches tile after
// tile with the same volume sizes; freeing a block returns it to the kernel, and the next
// tile's first touch of each page then costs a fault and the kernel's clearing of the page
// (~8 % of a 300-px tile's matching, more on a fresh process). A block is taken again only by
// a request of its own size, and an allocation that finds none releases every kept block
// first, so the peak never exceeds what one match needs. A kept block is advised MADV_FREE:
// its pages stay in place, and are rewritten without a fault, unless memory runs short, when
// the kernel (or a Slurm job's cgroup) takes them back instead of swapping or killing.
class BlockCache {
 public:
  void* take(std::size_t rounded) {
    std::vector<void*> released;
    void* found = nullptr;
    {
      std::lock_guard lock(mutex_);
      for (std::size_t i = 0; i < idle_.size(); ++i)
        if (idle_[i].bytes == rounded) {
          live_[idle_[i].p] = rounded;  // first: if it throws, the block stays kept
          found = idle_[i].p;
          idle_.erase(idle_.begin() + static_cast<std::ptrdiff_t>(i));
          break;
        }
      if (!found) {
        for (const Block& b : idle_) released.push_back(b.p);
        idle_.clear();
      }
    }
    for (void* p : released) std::free(p);
    return found;
  }

  void track(void* p, std::size_t rounded) {
    std::lock_guard lock(mutex_);
    live_[p] = rounded;
  }

  // False when p is not a large block, or cannot be kept: the caller frees it.
  bool keep(void* p) noexcept {
    std::size_t bytes = 0;
    try {
      std::lock_guard lock(mutex_);
      const auto it = live_.find(p);
      if (it == live_.end()) return false;
      bytes = it->second;
      live_.erase(it);
      idle_.push_back({p, bytes});
    } catch (...) {
      return false;
    }
#ifdef MADV_FREE
    madvise(p, bytes, MADV_FREE);
#endif
    return true;
  }

  std::size_t idle_bytes() {
    std::lock_guard lock(mutex_);
    std::size_t sum = 0;
    for (const Block& b : idle_) sum += b.bytes;
    return sum;
  }

  ~BlockCache() {
    for (const Block& b : idle_) std::free(b.p);
  }

 private:
  struct Block {
    void* p;
    std::size_t bytes;
  };
  std::mutex mutex_;
  std::unordered_map<void*, std::size_t> live_;
  std::vector<Block> idle_;
};

BlockCache& cache() {
  static BlockCache c;
  return c;
}

}  // namespace

void* allocate_volume(std::size_t bytes) {
  const bool large = bytes >= 4 * kHugePage;
  const std::size_t alignment = large ? kHugePage : 64;
  const std::size_t rounded = (bytes + alignment - 1) / alignment * alignment;
  if (large)
    if (void* p = cache().take(rounded)) return p;
  void* p = std::aligned_alloc(alignment, rounded == 0 ? alignment : rounded);
  if (!p)
    throw_resource_error("out of memory allocating ", bytes >> 20,
                         " MiB for the matching volumes: lower memory_limit_mb to what the "
                         "machine has, tile smaller or narrow the disparity range");
  if (large) {
#ifdef MADV_HUGEPAGE
    madvise(p, rounded, MADV_HUGEPAGE);  // advice only: failure changes nothing
#endif
    try {
      cache().track(p, rounded);
    } catch (...) {
      std::free(p);
      throw;
    }
  }
  return p;
}

std::size_t kept_volume_bytes() {
  return cache().idle_bytes();
}

void free_volume(void* p) noexcept {
  if (p && cache().keep(p)) return;
  std::free(p);
}

}  // namespace diastereo::stereo::detail
