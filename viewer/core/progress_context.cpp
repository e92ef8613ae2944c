#include "core/progress_context.hpp"

namespace surfrec::viewer {

void ProgressContext::begin_stage(std::string_view name, std::uint64_t total) {
  std::lock_guard lock(mutex_);
  stage_ = std::string(name);
  done_.store(0, std::memory_order_relaxed);
  total_.store(total, std::memory_order_relaxed);
  stages_.fetch_add(1, std::memory_order_relaxed);
}

void ProgressContext::advance(std::uint64_t done) { done_.fetch_add(done, std::memory_order_relaxed); }

void ProgressContext::warn(std::string_view message) {
  std::lock_guard lock(mutex_);
  warnings_.emplace_back(message);
}

ProgressSnapshot ProgressContext::snapshot() const {
  ProgressSnapshot s;
  {
    std::lock_guard lock(mutex_);
    s.stage = stage_;
  }
  s.done = done_.load(std::memory_order_relaxed);
  s.total = total_.load(std::memory_order_relaxed);
  if (s.total > 0 && s.done > s.total) s.done = s.total;
  s.stages_begun = stages_.load(std::memory_order_relaxed);
  return s;
}

std::vector<std::string> ProgressContext::warnings() const {
  std::lock_guard lock(mutex_);
  return warnings_;
}

}  // namespace surfrec::viewer
