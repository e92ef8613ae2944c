#pragma once
/// \file
/// \brief The play head of a frame sequence: play/pause, frame rate, loop, direction, step and
/// scrub, advanced by an injectable clock.

#include <chrono>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <functional>
#include <optional>

namespace surfrec::viewer {

/// \brief Time source of the playback (tests inject a fake clock).
using PlaybackClock = std::function<std::chrono::steady_clock::time_point()>;

/// \brief Which frame of a sequence is shown, and when the next one is due.
///
/// While playing, update() moves the head one frame each 1/fps seconds, never skipping a frame:
/// if the next frame is not ready (its mesh still loading) the head waits on the current one and
/// moves as soon as it is, and if the caller is slower than the frame rate the sequence plays
/// slower. At the end of the sequence it wraps around when looping, else playback pauses there.
class Playback {
 public:
  explicit Playback(PlaybackClock clock = std::chrono::steady_clock::now);

  /// \brief Sets the number of frames (the head is clamped; 0 or 1 frame pause playback).
  void set_frame_count(std::size_t frames);
  /// \brief Number of frames.
  std::size_t frame_count() const { return frames_; }
  /// \brief Index of the frame shown.
  std::size_t position() const { return position_; }

  /// \brief Starts playing from the head (from the first frame in the play direction when the
  /// head is at the end and the sequence does not loop).
  void play();
  /// \brief Stops at the frame shown.
  void pause();
  /// \brief play() or pause().
  void toggle();
  /// \brief True while playing.
  bool playing() const { return playing_; }

  /// \brief Frames per second, clamped to [0.1, 1000].
  void set_fps(double fps);
  /// \brief Frames per second.
  double fps() const { return fps_; }
  /// \brief Whether playback wraps around at the ends.
  void set_loop(bool loop) { loop_ = loop; }
  /// \brief Whether playback wraps around at the ends.
  bool loop() const { return loop_; }
  /// \brief +1 plays forward, -1 backward.
  void set_direction(int direction) { direction_ = direction < 0 ? -1 : 1; }
  /// \brief +1 forward, -1 backward.
  int direction() const { return direction_; }

  /// \brief Pauses and moves the head by `delta` frames (wrapping when looping, else clamped).
  void step(int delta);
  /// \brief Moves the head to `index` (clamped), playing on from there if playing (scrubbing).
  void seek(std::size_t index);

  /// \brief Advances the head if a frame is due and `ready(next index)` says the next frame can be
  /// shown (null: always). Call once per UI frame. \return true if the head moved
  bool update(const std::function<bool(std::size_t)>& ready = {});

  /// \brief Frame changes per second over the last second or so of playing (0 when unknown).
  double measured_fps() const;
  /// \brief Frames the head moved while playing since construction.
  std::uint64_t frames_played() const { return frames_played_; }
  /// \brief How often playback waited for a frame that was not ready.
  std::uint64_t stalls() const { return stalls_; }
  /// \brief True while the head waits for the next frame to become ready.
  bool waiting() const { return waiting_; }

 private:
  std::optional<std::size_t> next_index() const;
  std::chrono::steady_clock::duration period() const;

  PlaybackClock clock_;
  std::size_t frames_ = 0, position_ = 0;
  bool playing_ = false, loop_ = true, waiting_ = false;
  int direction_ = 1;
  double fps_ = 24;
  std::chrono::steady_clock::time_point due_{};
  std::deque<std::chrono::steady_clock::time_point> advances_;
  std::uint64_t frames_played_ = 0, stalls_ = 0;
};

}  // namespace surfrec::viewer
