#pragma once
/// \file
/// \brief Running library work off the Python thread: the GIL is released, the work runs on a
/// worker thread, and the calling thread wakes every 50 ms to report progress to a Python callback
/// and to notice Ctrl-C; either can cancel the work through its Context.

#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <vector>

#include <pybind11/pybind11.h>

#include "surfrec/core/context.hpp"

namespace surfrec::python {

/// \brief A Context whose stage and progress the Python thread reads while the work runs.
class PollingContext : public Context {
 public:
  void begin_stage(std::string_view name, std::uint64_t total) override;
  void advance(std::uint64_t done) override;
  void warn(std::string_view message) override;
  /// \brief Sets the stage and its fraction directly (for work that counts itself, e.g. frames).
  void report(const std::string& stage, double fraction);
  /// \brief The current stage and its finished fraction in [0, 1], or -1 if its size is unknown.
  std::pair<std::string, double> snapshot() const;
  /// \brief The warnings received so far.
  std::vector<std::string> warnings() const;

 private:
  mutable std::mutex mutex_;
  std::string stage_ = "starting";
  std::uint64_t total_ = 0, done_ = 0;
  double fraction_ = -1;
  std::vector<std::string> warnings_;
};

/// \brief Runs `work(ctx)` on a worker thread with `threads` OpenMP threads (0: the default)
/// while the calling thread, which must hold the GIL, releases it. Every 50 ms it calls
/// `progress(stage, fraction)` if that is not None (a return value of False cancels) and checks for
/// Ctrl-C (which cancels, then raises KeyboardInterrupt). Exceptions of the work are rethrown here
/// (surfrec::Cancelled as surfrec.Cancelled when the callback cancelled).
void run_with_progress(const std::function<void(PollingContext&)>& work, const pybind11::object& progress,
                       int threads);

}  // namespace surfrec::python
