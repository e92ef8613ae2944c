#include "console_progress.hpp"

#include <csignal>
#include <cstdio>

#include "surfrec/io/file_util.hpp"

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

FileProgress::FileProgress(bool terminal, bool quiet)
    : terminal_(terminal && !quiet), quiet_(quiet), start_(std::chrono::steady_clock::now()) {}

void FileProgress::operator()(const batch::FrameResult& r, std::size_t finished, std::size_t total) {
  using Status = batch::FrameResult::Status;
  std::lock_guard lock(mutex_);
  if (r.status == Status::failed) ++failures_;
  const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  if (terminal_) {
    const int width = 30, filled = static_cast<int>(width * finished / total);
    const double eta = finished > 0 ? elapsed * static_cast<double>(total - finished) / static_cast<double>(finished) : 0;
    if (r.status == Status::failed) std::printf("\r\033[Kframe %lld failed: %s\n", r.number, r.message.c_str());
    std::printf("\r\033[Kframes %zu/%zu [%s%s] %zu failed  %.1fs  ETA %.1fs", finished, total,
                std::string(static_cast<std::size_t>(filled), '#').c_str(),
                std::string(static_cast<std::size_t>(width - filled), '.').c_str(), failures_, elapsed, eta);
  } else if (!quiet_) {
    std::printf("[%zu/%zu] frame %lld %s %.2fs %s\n", finished, total, r.number, batch::status_name(r.status), r.seconds,
                r.status == Status::failed ? r.message.c_str() : io::display(r.mesh.filename()).c_str());
  }
  std::fflush(stdout);
}

void FileProgress::print_line(const std::string& line) {
  if (quiet_) return;
  std::lock_guard lock(mutex_);
  std::printf("%s%s\n", terminal_ ? "\r\033[K" : "", line.c_str());
  std::fflush(stdout);
}

void FileProgress::finish() {
  std::lock_guard lock(mutex_);
  if (terminal_) std::printf("\r\033[K");
  std::fflush(stdout);
}

int exit_code(const std::vector<batch::FrameResult>& results) {
  bool failed = false, cancelled = false;
  for (const auto& r : results) {
    failed = failed || r.status == batch::FrameResult::Status::failed;
    cancelled = cancelled || r.status == batch::FrameResult::Status::cancelled;
  }
  return cancelled ? 130 : (failed ? 3 : 0);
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
