#pragma once
// Storage for the large per-pixel-and-disparity arrays. Unlike std::vector it does not fill
// the memory first (every element is written by its producer, and a fill is one more pass over
// hundreds of MB), it asks Linux for transparent huge pages (a volume would otherwise cost one
// page fault per 4 KiB on first touch), a freed large block is kept for the next match of the
// same size (tiles follow each other with the same volumes: no page faults and no kernel
// clearing of the pages again), and a failed allocation is an Error(Resource), not a crash.

#include <cstddef>
#include <cstdint>
#include <memory>

namespace diastereo::stereo {

namespace detail {
void* allocate_volume(std::size_t bytes);  // 64-byte aligned, 2 MiB aligned when large
void free_volume(void* p) noexcept;
std::size_t kept_volume_bytes();  // freed large blocks kept for the next match of their size
}  // namespace detail

template <class T>
class VolumeBuffer {
 public:
  VolumeBuffer() = default;
  explicit VolumeBuffer(std::size_t count)
      : data_(static_cast<T*>(detail::allocate_volume(count * sizeof(T)))), size_(count) {}

  T* data() { return data_.get(); }
  const T* data() const { return data_.get(); }
  std::size_t size() const { return size_; }
  T& operator[](std::size_t i) { return data_.get()[i]; }
  const T& operator[](std::size_t i) const { return data_.get()[i]; }

 private:
  struct Free {
    void operator()(T* p) const noexcept { detail::free_volume(p); }
  };
  std::unique_ptr<T, Free> data_;
  std::size_t size_ = 0;
};

}  // namespace diastereo::stereo
