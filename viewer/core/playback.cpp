#include "core/playback.hpp"

#include <algorithm>

namespace surfrec::viewer {

Playback::Playback(PlaybackClock clock) : clock_(std::move(clock)) {}

std::chrono::steady_clock::duration Playback::period() const {
  return std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / fps_));
}

void Playback::set_frame_count(std::size_t frames) {
  frames_ = frames;
  position_ = frames == 0 ? 0 : std::min(position_, frames - 1);
  if (frames < 2) pause();
}

std::optional<std::size_t> Playback::next_index() const {
  if (frames_ < 2) return std::nullopt;
  const long long next = static_cast<long long>(position_) + direction_;
  const long long last = static_cast<long long>(frames_) - 1;
  if (next >= 0 && next <= last) return static_cast<std::size_t>(next);
  if (!loop_) return std::nullopt;
  return static_cast<std::size_t>(next < 0 ? last : 0);
}

void Playback::play() {
  if (frames_ < 2) return;
  if (!next_index()) position_ = direction_ > 0 ? 0 : frames_ - 1;  // at the end: from the start again
  playing_ = true;
  waiting_ = false;
  due_ = clock_() + period();
  advances_.clear();
}

void Playback::pause() {
  playing_ = false;
  waiting_ = false;
}

void Playback::toggle() {
  if (playing_) pause();
  else play();
}

void Playback::set_fps(double fps) {
  fps_ = std::clamp(fps, 0.1, 1000.0);
  if (playing_) due_ = std::min(due_, clock_() + period());
}

void Playback::step(int delta) {
  pause();
  if (frames_ == 0) return;
  const auto n = static_cast<long long>(frames_);
  long long target = static_cast<long long>(position_) + delta;
  target = loop_ ? ((target % n) + n) % n : std::clamp(target, 0LL, n - 1);
  position_ = static_cast<std::size_t>(target);
}

void Playback::seek(std::size_t index) {
  if (frames_ == 0) return;
  position_ = std::min(index, frames_ - 1);
  waiting_ = false;
  if (playing_) due_ = clock_() + period();  // the new frame is shown for a whole period
}

bool Playback::update(const std::function<bool(std::size_t)>& ready) {
  if (!playing_) return false;
  const auto now = clock_();
  if (now < due_) return false;
  const auto next = next_index();
  if (!next) {  // the last frame was shown for its period
    pause();
    return false;
  }
  if (ready && !ready(*next)) {
    if (!waiting_) ++stalls_;
    waiting_ = true;
    return false;
  }
  waiting_ = false;
  position_ = *next;
  ++frames_played_;
  // Keep the rhythm while on time; after a wait or a slow frame, time the next period from now.
  due_ += period();
  if (due_ <= now) due_ = now + period();
  advances_.push_back(now);
  while (advances_.size() > 2 && advances_.back() - advances_.front() > std::chrono::seconds(1)) advances_.pop_front();
  return true;
}

double Playback::measured_fps() const {
  if (advances_.size() < 2) return 0;
  const double seconds = std::chrono::duration<double>(advances_.back() - advances_.front()).count();
  return seconds > 0 ? static_cast<double>(advances_.size() - 1) / seconds : 0;
}

}  // namespace surfrec::viewer
