#pragma once
/// \file
/// \brief The memory budget of one reconstruction: large allocations are reserved before they are made.

#include <atomic>
#include <cstdint>
#include <string>
#include <string_view>

namespace surfrec {

/// \brief Counts the bytes of a reconstruction's large allocations (particle copies, densities,
/// level-set tiles, the mesh) against a limit.
///
/// Every stage reserves what it is about to allocate, from cheap counts, before allocating it; a
/// reservation that would exceed the limit throws InvalidInput naming what was asked for, the
/// estimate, the budget and the parameter to change, so that an impossible frame fails at once
/// instead of exhausting the machine. The running peak of reserved bytes is the reconstruction's
/// own working-set peak (the input particles are the caller's and are not counted). Thread-safe.
/// \ingroup core
class MemoryBudget {
 public:
  /// \brief A reservation; released when destroyed (or by release()).
  class Reservation {
   public:
    Reservation() = default;
    Reservation(Reservation&& other) noexcept;
    Reservation& operator=(Reservation&& other) noexcept;
    Reservation(const Reservation&) = delete;
    Reservation& operator=(const Reservation&) = delete;
    ~Reservation() { release(); }
    /// \brief Gives the bytes back to the budget.
    void release();
    std::uint64_t bytes() const { return bytes_; }

   private:
    friend class MemoryBudget;
    Reservation(MemoryBudget* owner, std::uint64_t bytes) : owner_(owner), bytes_(bytes) {}
    MemoryBudget* owner_ = nullptr;
    std::uint64_t bytes_ = 0;
  };

  /// \brief No limit.
  static constexpr std::uint64_t unlimited = ~std::uint64_t{0};

  explicit MemoryBudget(std::uint64_t limit_bytes = unlimited) : limit_(limit_bytes) {}
  MemoryBudget(const MemoryBudget&) = delete;
  MemoryBudget& operator=(const MemoryBudget&) = delete;

  /// \brief Reserves `bytes` for `what` (e.g. "the particle densities").
  /// \param bytes the size about to be allocated
  /// \param what  what it is for, named in the message
  /// \param hint  what the user can change, e.g. "use a larger cube_size or raise memory_budget_mb"
  /// \throw InvalidInput if the reserved total would exceed the limit.
  Reservation reserve(std::uint64_t bytes, std::string_view what, std::string_view hint);
  /// \brief Throws like reserve() if `bytes` more would not fit, without reserving them.
  void check(std::uint64_t bytes, std::string_view what, std::string_view hint) const;

  std::uint64_t limit() const { return limit_; }
  /// \brief Bytes reserved now.
  std::uint64_t in_use() const { return in_use_.load(std::memory_order_relaxed); }
  /// \brief Largest total reserved at any time.
  std::uint64_t peak() const { return peak_.load(std::memory_order_relaxed); }

  /// \brief "12.3 MB", for messages.
  static std::string format_bytes(std::uint64_t bytes);

 private:
  void give_back(std::uint64_t bytes) { in_use_.fetch_sub(bytes, std::memory_order_relaxed); }
  std::uint64_t limit_;
  std::atomic<std::uint64_t> in_use_{0}, peak_{0};
};

}  // namespace surfrec
