#pragma once
/// \file
/// \brief Progress reporting, cancellation and warnings for long-running work.

#include <atomic>
#include <cstdint>
#include <functional>
#include <string>
#include <string_view>

namespace surfrec {

/// \brief Passed to every pipeline stage: receives progress and warnings, answers "cancelled?".
///
/// The default implementation does nothing and never cancels. Front ends derive from it
/// (a console bar, the viewer's atomics). `cancelled()` is polled from worker threads and
/// must be thread-safe; `begin_stage` and `advance` are called from the thread that drives
/// the stage only, `advance` with the number of items finished since the last call.
/// \ingroup core
class Context {
 public:
  virtual ~Context() = default;
  /// \brief A new named stage with `total` work items begins (total may be 0 if unknown).
  virtual void begin_stage(std::string_view /*name*/, std::uint64_t /*total*/) {}
  /// \brief `done` more work items of the current stage have finished.
  virtual void advance(std::uint64_t /*done*/) {}
  /// \brief A non-fatal problem worth telling the user about.
  virtual void warn(std::string_view /*message*/) {}
  /// \brief True once cancellation was requested. Thread-safe.
  virtual bool cancelled() const { return cancel_requested_.load(std::memory_order_relaxed); }
  /// \brief Ask running work to stop at its next check; it then throws surfrec::Cancelled.
  void request_cancel() { cancel_requested_.store(true, std::memory_order_relaxed); }
  /// \brief Throws surfrec::Cancelled if cancellation was requested.
  void throw_if_cancelled() const;

 private:
  std::atomic<bool> cancel_requested_{false};
};

/// \brief A shared do-nothing context for callers that do not care.
Context& null_context();

}  // namespace surfrec
