#pragma once
/// \file
/// \brief A Context whose progress the UI thread can read while a worker thread reports it.

#include <atomic>
#include <cstdint>
#include <mutex>
#include <string>
#include <string_view>
#include <vector>

#include "surfrec/core/context.hpp"

namespace surfrec::viewer {

/// \brief What a running job is doing, copied out for display.
struct ProgressSnapshot {
  std::string stage;          ///< name of the current stage ("" before the first)
  std::uint64_t done = 0;     ///< items finished in the current stage
  std::uint64_t total = 0;    ///< items of the current stage (0: unknown)
  std::size_t stages_begun = 0;
  /// \brief done / total in [0, 1], or -1 when the stage has no known size.
  double fraction() const { return total == 0 ? -1.0 : static_cast<double>(done) / static_cast<double>(total); }
};

/// \brief Thread-safe Context: the worker calls begin_stage/advance/warn, the UI calls snapshot().
class ProgressContext : public Context {
 public:
  void begin_stage(std::string_view name, std::uint64_t total) override;
  void advance(std::uint64_t done) override;
  void warn(std::string_view message) override;
  /// \brief The current stage and its progress.
  ProgressSnapshot snapshot() const;
  /// \brief Warnings reported so far.
  std::vector<std::string> warnings() const;

 private:
  mutable std::mutex mutex_;
  std::string stage_;
  std::vector<std::string> warnings_;
  std::atomic<std::uint64_t> done_{0}, total_{0};
  std::atomic<std::size_t> stages_{0};
};

}  // namespace surfrec::viewer
