#pragma once
// A fixed-size array of trivially copyable values in pages of its own (platform::allocate_pages):
// its memory goes back to the system when it is destroyed, not to the C allocator's heap, where a
// freed buffer stays resident until whatever lies above it is freed too. For large buffers that
// live for part of a stage. Private to the library.

#include <cstddef>
#include <type_traits>
#include <utility>

#include "surfrec/core/platform.hpp"

namespace surfrec::detail {

template <class T>
class PageBuffer {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  PageBuffer() = default;
  /// `count` zero-filled values.
  explicit PageBuffer(std::size_t count)
      : data_(count ? static_cast<T*>(platform::allocate_pages(count * sizeof(T))) : nullptr), count_(count) {}
  PageBuffer(PageBuffer&& other) noexcept
      : data_(std::exchange(other.data_, nullptr)), count_(std::exchange(other.count_, 0)) {}
  PageBuffer& operator=(PageBuffer&& other) noexcept {
    if (this != &other) {
      release();
      data_ = std::exchange(other.data_, nullptr);
      count_ = std::exchange(other.count_, 0);
    }
    return *this;
  }
  PageBuffer(const PageBuffer&) = delete;
  PageBuffer& operator=(const PageBuffer&) = delete;
  ~PageBuffer() { release(); }

  T* data() { return data_; }
  const T* data() const { return data_; }
  std::size_t size() const { return count_; }
  bool empty() const { return count_ == 0; }
  T& operator[](std::size_t i) { return data_[i]; }
  const T& operator[](std::size_t i) const { return data_[i]; }
  /// Gives back the memory of values [first, last) (whole pages only); they read as zeros after.
  /// Const: for buffers whose owner promises that nobody reads those values again.
  void discard(std::size_t first, std::size_t last) const {
    if (first < last && last <= count_) platform::discard_pages(data_ + first, (last - first) * sizeof(T));
  }

 private:
  void release() {
    platform::release_pages(data_, count_ * sizeof(T));
    data_ = nullptr;
    count_ = 0;
  }
  T* data_ = nullptr;
  std::size_t count_ = 0;
};

}  // namespace surfrec::detail
