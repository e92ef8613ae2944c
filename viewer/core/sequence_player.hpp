#pragma once
/// \file
/// \brief A mesh sequence being played: the frames' mesh files, their cache and the play head.

#include <cstddef>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include "core/mesh_sequence.hpp"
#include "core/playback.hpp"
#include "core/sequence_cache.hpp"
#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::viewer {

/// \brief Plays a MeshSequence: the cache loads around the play head, the head waits for frames
/// still loading and passes over frames that have no mesh (they are shown as not computed).
class SequencePlayer {
 public:
  /// \param clock time source of the playback
  /// \param cache loader, byte limit and prefetch of the cache
  explicit SequencePlayer(PlaybackClock clock = std::chrono::steady_clock::now, SequenceCacheOptions cache = {});

  /// \brief Plays `sequence` from its first frame (the loads of the previous one are abandoned).
  void open(MeshSequence sequence);
  /// \brief Forgets the sequence.
  void close();
  /// \brief True once a sequence with frames is open.
  bool is_open() const { return !sequence_.frames.empty(); }
  /// \brief The sequence.
  const MeshSequence& sequence() const { return sequence_; }
  /// \brief The cache of its meshes.
  SequenceCache& cache() { return cache_; }
  /// \brief The cache of its meshes.
  const SequenceCache& cache() const { return cache_; }
  /// \brief The play head.
  Playback& playback() { return playback_; }
  /// \brief The play head.
  const Playback& playback() const { return playback_; }

  /// \brief Index of the frame at the play head.
  std::size_t position() const { return playback_.position(); }
  /// \brief The frame at the play head (null when nothing is open).
  const MeshFrame* frame() const;
  /// \brief The cache's state of the frame at the play head.
  FrameState state() const { return cache_.state(position()); }
  /// \brief The mesh at the play head when it is in memory, else null.
  std::shared_ptr<const TriangleMesh> mesh() const { return cache_.mesh(position()); }
  /// \brief Index of the frame whose particle file is `particles`, if any.
  std::optional<std::size_t> index_of_particles(const std::filesystem::path& particles) const;
  /// \brief The frames that have a particle file and no mesh yet (what "compute missing" runs).
  std::vector<io::FrameFile> missing_frames() const;

  /// \brief Moves the head (scrubbing), playing on from there if playing.
  void seek(std::size_t index);
  /// \brief Advances the playback if a frame is due and tells the cache where the head is; call once
  /// per UI frame. \return true if the head moved
  bool update();
  /// \brief True if frame `index` can be shown now: in memory, or with nothing to wait for (no mesh, failed).
  bool showable(std::size_t index) const;

 private:
  MeshSequence sequence_;
  SequenceCache cache_;
  Playback playback_;
};

}  // namespace surfrec::viewer
