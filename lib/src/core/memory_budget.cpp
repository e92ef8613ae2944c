#include "surfrec/core/memory_budget.hpp"

#include <cstdio>

#include "surfrec/core/error.hpp"

namespace surfrec {

MemoryBudget::Reservation::Reservation(Reservation&& other) noexcept : owner_(other.owner_), bytes_(other.bytes_) {
  other.owner_ = nullptr;
  other.bytes_ = 0;
}

MemoryBudget::Reservation& MemoryBudget::Reservation::operator=(Reservation&& other) noexcept {
  if (this != &other) {
    release();
    owner_ = other.owner_;
    bytes_ = other.bytes_;
    other.owner_ = nullptr;
    other.bytes_ = 0;
  }
  return *this;
}

void MemoryBudget::Reservation::release() {
  if (owner_) owner_->give_back(bytes_);
  owner_ = nullptr;
  bytes_ = 0;
}

std::string MemoryBudget::format_bytes(std::uint64_t bytes) {
  char text[32];
  const double mb = static_cast<double>(bytes) / (1024.0 * 1024.0);
  if (mb >= 10240)
    std::snprintf(text, sizeof text, "%.1f GB", mb / 1024.0);
  else
    std::snprintf(text, sizeof text, "%.1f MB", mb);
  return text;
}

void MemoryBudget::check(std::uint64_t bytes, std::string_view what, std::string_view hint) const {
  const std::uint64_t used = in_use();
  if (limit_ == unlimited || (bytes <= limit_ && used <= limit_ - bytes)) return;
  throw InvalidInput(std::string(what) + " would need " + format_bytes(bytes) + " (" + format_bytes(used) +
                     " already in use), more than the memory budget of " + format_bytes(limit_) + "; " +
                     std::string(hint));
}

MemoryBudget::Reservation MemoryBudget::reserve(std::uint64_t bytes, std::string_view what, std::string_view hint) {
  std::uint64_t used = in_use_.load(std::memory_order_relaxed);
  for (;;) {
    if (limit_ != unlimited && (bytes > limit_ || used > limit_ - bytes)) check(bytes, what, hint);
    if (in_use_.compare_exchange_weak(used, used + bytes, std::memory_order_relaxed)) break;
  }
  std::uint64_t peak = peak_.load(std::memory_order_relaxed);
  while (used + bytes > peak && !peak_.compare_exchange_weak(peak, used + bytes, std::memory_order_relaxed)) {
  }
  return Reservation(this, bytes);
}

}  // namespace surfrec
