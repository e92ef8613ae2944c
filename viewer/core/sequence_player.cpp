#include "core/sequence_player.hpp"

#include <system_error>

namespace surfrec::viewer {

namespace fs = std::filesystem;

SequencePlayer::SequencePlayer(PlaybackClock clock, SequenceCacheOptions cache)
    : cache_(std::move(cache)), playback_(std::move(clock)) {}

void SequencePlayer::open(MeshSequence sequence) {
  sequence_ = std::move(sequence);
  std::vector<fs::path> meshes;
  meshes.reserve(sequence_.frames.size());
  for (const auto& f : sequence_.frames) meshes.push_back(f.mesh);
  cache_.set_frames(std::move(meshes));
  playback_.pause();
  playback_.set_frame_count(sequence_.frames.size());
  playback_.seek(0);
  cache_.set_play_head(0, playback_.direction(), playback_.loop());
}

void SequencePlayer::close() { open({}); }

const MeshFrame* SequencePlayer::frame() const {
  return position() < sequence_.frames.size() ? &sequence_.frames[position()] : nullptr;
}

std::optional<std::size_t> SequencePlayer::index_of_particles(const fs::path& particles) const {
  for (std::size_t i = 0; i < sequence_.frames.size(); ++i) {
    const fs::path& p = sequence_.frames[i].particles;
    if (p.empty()) continue;
    std::error_code ec;
    if (p == particles || fs::equivalent(p, particles, ec)) return i;
  }
  return std::nullopt;
}

std::vector<io::FrameFile> SequencePlayer::missing_frames() const {
  std::vector<io::FrameFile> missing;
  const auto statuses = cache_.statuses();
  for (std::size_t i = 0; i < sequence_.frames.size() && i < statuses.size(); ++i)
    if (statuses[i] == FrameStatus::not_computed && !sequence_.frames[i].particles.empty())
      missing.push_back({sequence_.frames[i].number, sequence_.frames[i].particles});
  return missing;
}

bool SequencePlayer::showable(std::size_t index) const {
  switch (cache_.state(index).status) {
    case FrameStatus::ready:
    case FrameStatus::not_computed:
    case FrameStatus::failed: return true;
    default: return false;
  }
}

void SequencePlayer::seek(std::size_t index) {
  playback_.seek(index);
  cache_.set_play_head(playback_.position(), playback_.direction(), playback_.loop());
}

bool SequencePlayer::update() {
  const bool moved = playback_.update([this](std::size_t i) { return showable(i); });
  cache_.set_play_head(playback_.position(), playback_.direction(), playback_.loop());
  return moved;
}

}  // namespace surfrec::viewer
