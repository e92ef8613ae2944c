#pragma once
/// \file
/// \brief Meshes of a sequence loaded ahead of the play head on a worker thread and kept within a
/// byte budget, for playback.

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::viewer {

/// \brief Where a frame's mesh stands.
enum class FrameStatus {
  not_computed,  ///< no mesh file (yet)
  on_disk,       ///< the file exists and is not in memory (outside the prefetch window)
  queued,        ///< the file exists and will be loaded (inside the prefetch window)
  loading,       ///< being read by the worker
  ready,         ///< in memory
  failed,        ///< reading failed (see FrameState::error); retried when the file changes
};

/// \brief "not computed", "on disk", "queued", "loading", "ready" or "failed".
const char* status_name(FrameStatus status);

/// \brief One frame as the cache sees it.
struct FrameState {
  FrameStatus status = FrameStatus::not_computed;
  std::string error;        ///< why reading failed (failed frames)
  std::uint64_t bytes = 0;  ///< memory of the mesh in the cache (ready frames)
};

/// \brief Reads one mesh for display; `cancelled` turns true when the result is no longer wanted
/// (a loader may stop early then, by throwing). Exceptions become the frame's error.
using MeshLoader =
    std::function<std::shared_ptr<const TriangleMesh>(const std::filesystem::path& mesh, const std::atomic<bool>& cancelled)>;

/// \brief The loader of the viewer: io::read_mesh, quads split into triangles, vertex normals
/// computed where the file has none, attributes dropped (the renderer draws none of them).
std::shared_ptr<const TriangleMesh> read_mesh_for_display(const std::filesystem::path& mesh,
                                                          const std::atomic<bool>& cancelled);

/// \brief Memory of a mesh as the cache counts it: vertices, normals, triangles, quads, attributes.
std::uint64_t mesh_bytes(const TriangleMesh& mesh);

/// \brief How the cache loads and how much it keeps.
struct SequenceCacheOptions {
  std::uint64_t byte_limit = std::uint64_t(2) << 30;  ///< meshes kept in memory, bytes
  std::size_t prefetch = 16;                          ///< frames loaded ahead of the play head
  MeshLoader loader = read_mesh_for_display;          ///< tests inject their own
};

/// \brief Loads the meshes of a sequence on one worker thread, nearest to the play head first.
///
/// The prefetch window is the play head and the `prefetch` frames after it in the play direction
/// (wrapping around the ends when the sequence loops); it is shortened when the meshes already in
/// memory and the mean mesh size say the next one would not fit in the byte limit. After each load,
/// while the cache holds more than the limit, the ready mesh farthest from the play head in the
/// play direction is dropped (frames behind the head count as farther than any ahead, unless the
/// sequence loops); the play head's own mesh is never dropped. Every call returns at once; meshes
/// are handed out as shared pointers, so a mesh shown on screen stays valid after its eviction.
class SequenceCache {
 public:
  explicit SequenceCache(SequenceCacheOptions options = {});
  /// \brief Stops the worker (a load in progress is abandoned) and joins it.
  ~SequenceCache();
  SequenceCache(const SequenceCache&) = delete;
  SequenceCache& operator=(const SequenceCache&) = delete;

  /// \brief A new sequence (folder or configuration changed): drops every mesh, abandons the queued
  /// loads and the one in progress (its result is thrown away), checks which files exist and puts the
  /// play head on frame 0. An empty path is a frame that has no mesh file.
  void set_frames(std::vector<std::filesystem::path> meshes);
  /// \brief Number of frames.
  std::size_t frame_count() const;
  /// \brief Increases with every set_frames().
  std::uint64_t generation() const;

  /// \brief Moves the play head (frame index, clamped) and sets the play direction (+1 or -1) and
  /// whether the window wraps around the ends; the queue is re-ordered at once.
  void set_play_head(std::size_t index, int direction = 1, bool wrap = false);
  /// \brief The play head.
  std::size_t play_head() const;
  /// \brief Looks at the files again: new meshes become loadable, removed ones not computed, and a
  /// ready or failed mesh whose file changed (size or time) is read again.
  void rescan();
  /// \brief Puts a mesh computed in this process into the cache for frame `index` (as if loaded).
  void insert(std::size_t index, std::shared_ptr<const TriangleMesh> mesh);

  /// \brief Changes the byte limit (evicting at once if needed).
  void set_byte_limit(std::uint64_t bytes);
  /// \brief The byte limit.
  std::uint64_t byte_limit() const;
  /// \brief Changes the number of frames loaded ahead.
  void set_prefetch(std::size_t frames);
  /// \brief The number of frames loaded ahead.
  std::size_t prefetch() const;
  /// \brief Memory of the meshes held, bytes.
  std::uint64_t bytes_cached() const;

  /// \brief The state of frame `index` (not_computed when out of range).
  FrameState state(std::size_t index) const;
  /// \brief The status of every frame, in order (for the timeline).
  std::vector<FrameStatus> statuses() const;
  /// \brief The mesh of frame `index` when ready, else null.
  std::shared_ptr<const TriangleMesh> mesh(std::size_t index) const;

  /// \brief What the worker did since construction (tests and the playback panel read these).
  struct Counters {
    std::size_t loads = 0;      ///< meshes read and kept
    std::size_t failures = 0;   ///< reads that failed
    std::size_t evictions = 0;  ///< meshes dropped for the byte limit
    std::size_t discarded = 0;  ///< loads finished after their sequence was replaced, thrown away
    double read_seconds = 0;    ///< wall time spent in the loader, all reads
  };
  /// \brief The counters.
  Counters counters() const;
  /// \brief Blocks until nothing in the window is left to load (tests and screenshot mode only).
  /// \return false on timeout
  bool wait_idle(std::chrono::milliseconds timeout);

 private:
  struct Slot {
    std::filesystem::path path;
    FrameStatus status = FrameStatus::not_computed;  // never queued: that is computed from the window
    std::shared_ptr<const TriangleMesh> mesh;
    std::uint64_t bytes = 0;        // held in memory (ready frames)
    std::uint64_t known_bytes = 0;  // the size it had when last loaded (0: never loaded)
    std::string error;
    std::uintmax_t file_size = 0;                    // of the file last read (ready and failed frames)
    std::filesystem::file_time_type file_time{};
  };
  void worker();
  std::vector<std::size_t> window_locked() const;
  std::optional<std::size_t> next_to_load_locked() const;
  std::size_t distance_locked(std::size_t index) const;
  void evict_locked();
  void check_file_locked(Slot& slot);
  bool in_window_locked(std::size_t index) const;
  bool idle_locked() const;

  SequenceCacheOptions options_;
  mutable std::mutex mutex_;
  std::condition_variable wake_, changed_;
  std::vector<Slot> slots_;
  std::size_t head_ = 0;
  int direction_ = 1;
  bool wrap_ = false;
  std::uint64_t bytes_ = 0;
  std::uint64_t generation_ = 0;
  std::uint64_t loaded_bytes_total_ = 0;  // for the mean mesh size
  std::size_t loaded_meshes_total_ = 0;
  std::optional<std::size_t> loading_;
  std::shared_ptr<std::atomic<bool>> loading_cancelled_;
  Counters counters_;
  bool stopping_ = false;
  std::thread thread_;
};

}  // namespace surfrec::viewer
