#pragma once
// A fixed-size array of trivially copyable values, uninitialized, whose memory can be given back
// page by page while the array lives (discard()): for large buffers read once front to back, such
// as a frame's sorted particles behind the streamed extraction. The storage comes from the C++
// allocator, so small buffers reuse the heap from frame to frame (fresh pages cost a fault each)
// and large ones are mappings of their own that go back to the system when freed.
// Private to the library.

#include <cstddef>
#include <new>
#include <type_traits>
#include <utility>

#include "surfrec/core/platform.hpp"

namespace surfrec::detail {

template <class T>
class PageBuffer {
  static_assert(std::is_trivially_copyable_v<T> && std::is_trivially_destructible_v<T>);

 public:
  PageBuffer() = default;
  /// `count` values, not initialized.
  explicit PageBuffer(std::size_t count)
      : data_(count ? static_cast<T*>(::operator new(count * sizeof(T), std::align_val_t{kAlignment})) : nullptr),
        count_(count) {}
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
  /// Gives back the memory of the whole pages within values [first, last); those values are
  /// unspecified afterwards and may be written again. Const: for buffers
  /// whose owner promises that nobody reads them again.
  void discard(std::size_t first, std::size_t last) const {
    if (first < last && last <= count_) platform::discard_pages(data_ + first, (last - first) * sizeof(T));
  }
  /// Bytes below which a discard is not worth its cost: each one is a system call that interrupts
  /// the process's other threads (a TLB flush), and the pages are faulted in again when the memory
  /// is reused (the next frame of a batch). Callers gather smaller ranges until they reach it.
  static constexpr std::size_t kWorthDiscarding = std::size_t{1} << 20;

 private:
  static constexpr std::size_t kAlignment = 64;
  void release() {
    if (data_) ::operator delete(data_, std::align_val_t{kAlignment});
    data_ = nullptr;
    count_ = 0;
  }
  T* data_ = nullptr;
  std::size_t count_ = 0;
};

}  // namespace surfrec::detail
