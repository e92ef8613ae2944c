#pragma once
// A Context that draws a throttled progress bar on stderr when it is a terminal, and collects
// warnings for printing afterwards.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/context.hpp"

namespace surfrec::cli {

class ConsoleProgress : public Context {
 public:
  explicit ConsoleProgress(bool enabled);
  ~ConsoleProgress() override;
  void begin_stage(std::string_view name, std::uint64_t total) override;
  void advance(std::uint64_t done) override;
  void warn(std::string_view message) override;
  /// Erases the bar (before printing results).
  void finish();
  std::vector<std::string> warnings() const;

 private:
  void draw(bool force);
  bool enabled_;
  std::string stage_;
  std::uint64_t total_ = 0, done_ = 0;
  std::chrono::steady_clock::time_point start_, stage_start_, last_draw_;
  bool drawn_ = false;
  mutable std::mutex mutex_;
  std::vector<std::string> warnings_;
};

/// Per-file progress of `surfrec batch` and `surfrec post`: on a terminal one line redrawn in place,
/// "frames 3/20 [#####.....] 0 failed  1.2s  ETA 6.8s", failures printed above it; otherwise one
/// line per file ("[3/20] frame 12 done 0.41s <mesh>"); nothing when quiet. Thread-safe.
class FileProgress {
 public:
  FileProgress(bool terminal, bool quiet);
  void operator()(const batch::FrameResult& result, std::size_t finished, std::size_t total);
  /// Prints a line above the bar (keeping the bar below it).
  void print_line(const std::string& line);
  /// Erases the bar.
  void finish();

 private:
  bool terminal_, quiet_;
  std::size_t failures_ = 0;
  std::chrono::steady_clock::time_point start_;
  std::mutex mutex_;
};

/// 130 if a result was cancelled, 3 if one failed, else 0.
int exit_code(const std::vector<batch::FrameResult>& results);

/// Installs SIGINT handling that requests cancellation of `ctx` (a second Ctrl-C exits at once).
void cancel_on_interrupt(Context& ctx);

}  // namespace surfrec::cli
