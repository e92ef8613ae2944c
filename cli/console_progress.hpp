#pragma once
// A Context that draws a throttled progress bar on stderr when it is a terminal, and collects
// warnings for printing afterwards.

#include <chrono>
#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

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

/// Installs SIGINT handling that requests cancellation of `ctx` (a second Ctrl-C exits at once).
void cancel_on_interrupt(Context& ctx);

}  // namespace surfrec::cli
