#include "console_progress.hpp"

#include <csignal>
#include <cstdio>

namespace surfrec::cli {

ConsoleProgress::ConsoleProgress(bool enabled)
    : enabled_(enabled), start_(std::chrono::steady_clock::now()), stage_start_(start_), last_draw_(start_) {}

ConsoleProgress::~ConsoleProgress() { finish(); }

void ConsoleProgress::begin_stage(std::string_view name, std::uint64_t total) {
  stage_ = std::string(name);
  total_ = total;
  done_ = 0;
  stage_start_ = std::chrono::steady_clock::now();
  draw(true);
}

void ConsoleProgress::advance(std::uint64_t done) {
  done_ += done;
  draw(false);
}

void ConsoleProgress::warn(std::string_view message) {
  std::lock_guard<std::mutex> lock(mutex_);
  warnings_.emplace_back(message);
}

std::vector<std::string> ConsoleProgress::warnings() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return warnings_;
}

void ConsoleProgress::draw(bool force) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (!force && now - last_draw_ < std::chrono::milliseconds(100)) return;
  last_draw_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  constexpr int width = 30;
  const double fraction = total_ > 0 ? std::min(1.0, static_cast<double>(done_) / static_cast<double>(total_)) : 0.0;
  const int filled = static_cast<int>(fraction * width);
  std::string bar(static_cast<std::size_t>(filled), '#');
  bar.resize(width, total_ > 0 ? '.' : ' ');
  std::string eta;
  const double stage_elapsed = std::chrono::duration<double>(now - stage_start_).count();
  if (fraction > 0.05 && fraction < 1.0) {
    char buffer[32];
    std::snprintf(buffer, sizeof buffer, "  ETA %.1fs", stage_elapsed * (1 - fraction) / fraction);
    eta = buffer;
  }
  std::fprintf(stderr, "\r\033[K%-16s [%s] %3d%%  %.1fs%s", stage_.c_str(), bar.c_str(), static_cast<int>(fraction * 100),
               elapsed, eta.c_str());
  std::fflush(stderr);
  drawn_ = true;
}

void ConsoleProgress::finish() {
  if (drawn_) {
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
    drawn_ = false;
  }
}

namespace {
Context* g_interrupt_target = nullptr;
volatile std::sig_atomic_t g_interrupts = 0;
extern "C" void on_interrupt(int) {
  g_interrupts = g_interrupts + 1;
  if (g_interrupts > 1) std::_Exit(130);
  if (g_interrupt_target) g_interrupt_target->request_cancel();
}
}  // namespace

void cancel_on_interrupt(Context& ctx) {
  g_interrupt_target = &ctx;
  std::signal(SIGINT, on_interrupt);
}

}  // namespace surfrec::cli
