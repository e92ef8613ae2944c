#include "core/sequence_cache.hpp"

#include <algorithm>
#include <exception>
#include <system_error>

#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"

namespace surfrec::viewer {

namespace fs = std::filesystem;

namespace {

struct FileStamp {
  bool exists = false;
  std::uintmax_t size = 0;
  fs::file_time_type time{};
};

FileStamp stamp_of(const fs::path& path) {
  FileStamp s;
  if (path.empty()) return s;
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) return s;
  s.size = fs::file_size(path, ec);
  if (ec) return s;
  s.time = fs::last_write_time(path, ec);
  s.exists = !ec;
  return s;
}

}  // namespace

const char* status_name(FrameStatus status) {
  switch (status) {
    case FrameStatus::not_computed: return "not computed";
    case FrameStatus::on_disk: return "on disk";
    case FrameStatus::queued: return "queued";
    case FrameStatus::loading: return "loading";
    case FrameStatus::ready: return "ready";
    case FrameStatus::failed: return "failed";
  }
  return "?";
}

std::uint64_t mesh_bytes(const TriangleMesh& mesh) {
  std::uint64_t bytes = (mesh.vertices.size() + mesh.normals.size()) * sizeof(Vec3f) +
                        mesh.triangles.size() * sizeof(mesh.triangles[0]) + mesh.quads.size() * sizeof(mesh.quads[0]);
  for (const auto& a : mesh.attributes) bytes += a.floats.size() * sizeof(float) + a.ints.size() * sizeof(std::int32_t);
  return bytes;
}

std::shared_ptr<const TriangleMesh> read_mesh_for_display(const fs::path& mesh, const std::atomic<bool>& cancelled) {
  TriangleMesh m = io::read_mesh(mesh);
  if (cancelled) throw Cancelled();
  m.attributes.clear();
  split_quads(m);
  if (m.normals.size() != m.vertices.size()) compute_face_weighted_normals(m);
  return std::make_shared<const TriangleMesh>(std::move(m));
}

SequenceCache::SequenceCache(SequenceCacheOptions options) : options_(std::move(options)) {
  if (!options_.loader) options_.loader = read_mesh_for_display;
  thread_ = std::thread([this] { worker(); });
}

SequenceCache::~SequenceCache() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    if (loading_cancelled_) *loading_cancelled_ = true;
  }
  wake_.notify_all();
  thread_.join();
}

void SequenceCache::set_frames(std::vector<fs::path> meshes) {
  {
    std::lock_guard lock(mutex_);
    ++generation_;
    if (loading_cancelled_) *loading_cancelled_ = true;
    slots_.clear();
    slots_.resize(meshes.size());
    for (std::size_t i = 0; i < meshes.size(); ++i) {
      slots_[i].path = std::move(meshes[i]);
      check_file_locked(slots_[i]);
    }
    head_ = 0;
    bytes_ = 0;
    loaded_bytes_total_ = 0;
    loaded_meshes_total_ = 0;
  }
  wake_.notify_all();
  changed_.notify_all();
}

std::size_t SequenceCache::frame_count() const {
  std::lock_guard lock(mutex_);
  return slots_.size();
}

std::uint64_t SequenceCache::generation() const {
  std::lock_guard lock(mutex_);
  return generation_;
}

void SequenceCache::set_play_head(std::size_t index, int direction, bool wrap) {
  {
    std::lock_guard lock(mutex_);
    head_ = slots_.empty() ? 0 : std::min(index, slots_.size() - 1);
    direction_ = direction < 0 ? -1 : 1;
    wrap_ = wrap;
  }
  wake_.notify_all();
}

std::size_t SequenceCache::play_head() const {
  std::lock_guard lock(mutex_);
  return head_;
}

void SequenceCache::check_file_locked(Slot& slot) {
  const FileStamp now = stamp_of(slot.path);
  if (!now.exists) {
    bytes_ -= slot.bytes;
    slot.mesh.reset();
    slot.bytes = 0;
    slot.error.clear();
    slot.status = FrameStatus::not_computed;
    return;
  }
  const bool changed = now.size != slot.file_size || now.time != slot.file_time;
  switch (slot.status) {
    case FrameStatus::not_computed: slot.status = FrameStatus::on_disk; break;
    case FrameStatus::failed:
      if (changed) {
        slot.status = FrameStatus::on_disk;
        slot.error.clear();
      }
      break;
    case FrameStatus::ready:
      if (changed) {  // recomputed: read it again
        bytes_ -= slot.bytes;
        slot.mesh.reset();
        slot.bytes = slot.known_bytes = 0;
        slot.status = FrameStatus::on_disk;
      }
      break;
    default: break;
  }
}

void SequenceCache::rescan() {
  {
    std::lock_guard lock(mutex_);
    for (std::size_t i = 0; i < slots_.size(); ++i)
      if (!(loading_ && *loading_ == i)) check_file_locked(slots_[i]);
  }
  wake_.notify_all();
  changed_.notify_all();
}

void SequenceCache::insert(std::size_t index, std::shared_ptr<const TriangleMesh> mesh) {
  if (!mesh) return;
  {
    std::lock_guard lock(mutex_);
    if (index >= slots_.size()) return;
    Slot& s = slots_[index];
    bytes_ -= s.bytes;
    s.bytes = s.known_bytes = mesh_bytes(*mesh);
    s.mesh = std::move(mesh);
    s.status = FrameStatus::ready;
    s.error.clear();
    const FileStamp stamp = stamp_of(s.path);
    s.file_size = stamp.size;
    s.file_time = stamp.time;
    bytes_ += s.bytes;
    evict_locked();
  }
  changed_.notify_all();
}

void SequenceCache::set_byte_limit(std::uint64_t bytes) {
  {
    std::lock_guard lock(mutex_);
    options_.byte_limit = bytes;
    evict_locked();
  }
  wake_.notify_all();
}

std::uint64_t SequenceCache::byte_limit() const {
  std::lock_guard lock(mutex_);
  return options_.byte_limit;
}

void SequenceCache::set_prefetch(std::size_t frames) {
  {
    std::lock_guard lock(mutex_);
    options_.prefetch = frames;
  }
  wake_.notify_all();
}

std::size_t SequenceCache::prefetch() const {
  std::lock_guard lock(mutex_);
  return options_.prefetch;
}

std::uint64_t SequenceCache::bytes_cached() const {
  std::lock_guard lock(mutex_);
  return bytes_;
}

FrameState SequenceCache::state(std::size_t index) const {
  std::lock_guard lock(mutex_);
  if (index >= slots_.size()) return {};
  const Slot& s = slots_[index];
  FrameState out{s.status, s.error, s.bytes};
  if (s.status == FrameStatus::on_disk && in_window_locked(index)) out.status = FrameStatus::queued;
  return out;
}

std::vector<FrameStatus> SequenceCache::statuses() const {
  std::lock_guard lock(mutex_);
  std::vector<FrameStatus> out;
  out.reserve(slots_.size());
  for (const auto& s : slots_) out.push_back(s.status);
  for (const std::size_t i : window_locked())
    if (out[i] == FrameStatus::on_disk) out[i] = FrameStatus::queued;
  return out;
}

std::shared_ptr<const TriangleMesh> SequenceCache::mesh(std::size_t index) const {
  std::lock_guard lock(mutex_);
  return index < slots_.size() ? slots_[index].mesh : nullptr;
}

SequenceCache::Counters SequenceCache::counters() const {
  std::lock_guard lock(mutex_);
  return counters_;
}

bool SequenceCache::idle_locked() const { return !loading_ && !next_to_load_locked(); }

bool SequenceCache::wait_idle(std::chrono::milliseconds timeout) {
  std::unique_lock lock(mutex_);
  return changed_.wait_for(lock, timeout, [&] { return idle_locked(); });
}

std::size_t SequenceCache::distance_locked(std::size_t index) const {
  const auto n = static_cast<long long>(slots_.size());
  const long long d = (static_cast<long long>(index) - static_cast<long long>(head_)) * direction_;
  if (wrap_) return static_cast<std::size_t>(((d % n) + n) % n);
  return static_cast<std::size_t>(d >= 0 ? d : n - d);  // behind the head: farther than anything ahead
}

// The play head and up to `prefetch` frames after it in the play direction, as long as the meshes
// fit in the byte limit: a frame's size is known once it was loaded, else the mean size is assumed.
std::vector<std::size_t> SequenceCache::window_locked() const {
  std::vector<std::size_t> window;
  const auto n = static_cast<long long>(slots_.size());
  if (n == 0) return window;
  const std::uint64_t mean = loaded_meshes_total_ ? loaded_bytes_total_ / loaded_meshes_total_ : 0;
  std::uint64_t projected = 0;
  for (std::size_t k = 0; k <= options_.prefetch && static_cast<long long>(k) < n; ++k) {
    long long i = static_cast<long long>(head_) + static_cast<long long>(k) * direction_;
    if (wrap_) i = ((i % n) + n) % n;
    if (i < 0 || i >= n) break;
    const Slot& s = slots_[static_cast<std::size_t>(i)];
    if (s.status == FrameStatus::on_disk || s.status == FrameStatus::loading || s.status == FrameStatus::ready) {
      projected += s.status == FrameStatus::ready ? s.bytes : std::max(s.known_bytes, mean);
      if (k > 0 && projected > options_.byte_limit) break;
    }
    window.push_back(static_cast<std::size_t>(i));
  }
  return window;
}

bool SequenceCache::in_window_locked(std::size_t index) const {
  const auto w = window_locked();
  return std::find(w.begin(), w.end(), index) != w.end();
}

std::optional<std::size_t> SequenceCache::next_to_load_locked() const {
  if (loading_) return std::nullopt;
  for (const std::size_t i : window_locked())
    if (slots_[i].status == FrameStatus::on_disk) return i;
  return std::nullopt;
}

void SequenceCache::evict_locked() {
  while (bytes_ > options_.byte_limit) {
    std::optional<std::size_t> farthest;
    for (std::size_t i = 0; i < slots_.size(); ++i) {
      if (slots_[i].status != FrameStatus::ready || i == head_) continue;
      if (!farthest || distance_locked(i) > distance_locked(*farthest)) farthest = i;
    }
    if (!farthest) return;
    Slot& s = slots_[*farthest];
    bytes_ -= s.bytes;
    s.bytes = 0;  // known_bytes stays, for the window
    s.mesh.reset();
    s.status = FrameStatus::on_disk;
    ++counters_.evictions;
  }
}

void SequenceCache::worker() {
  std::unique_lock lock(mutex_);
  for (;;) {
    wake_.wait(lock, [&] { return stopping_ || next_to_load_locked().has_value(); });
    if (stopping_) return;
    const std::size_t index = *next_to_load_locked();
    const std::uint64_t generation = generation_;
    const fs::path path = slots_[index].path;
    slots_[index].status = FrameStatus::loading;
    loading_ = index;
    auto cancelled = std::make_shared<std::atomic<bool>>(false);
    loading_cancelled_ = cancelled;
    changed_.notify_all();
    lock.unlock();

    const FileStamp stamp = stamp_of(path);
    const auto read_start = std::chrono::steady_clock::now();
    std::shared_ptr<const TriangleMesh> mesh;
    std::string error;
    try {
      mesh = options_.loader(path, *cancelled);
      if (!mesh) error = io::display(path) + ": the mesh could not be read";
    } catch (const std::exception& e) {
      error = e.what();
    } catch (...) {
      error = io::display(path) + ": unknown error while reading the mesh";
    }

    const double read_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - read_start).count();
    lock.lock();
    counters_.read_seconds += read_seconds;
    loading_.reset();
    loading_cancelled_.reset();
    if (generation != generation_ || stopping_ || slots_[index].status != FrameStatus::loading) {
      ++counters_.discarded;  // the sequence was replaced, or the frame inserted meanwhile
      changed_.notify_all();
      continue;
    }
    Slot& s = slots_[index];
    s.file_size = stamp.size;
    s.file_time = stamp.time;
    if (!error.empty()) {
      s.status = FrameStatus::failed;
      s.error = std::move(error);
      ++counters_.failures;
    } else {
      s.status = FrameStatus::ready;
      s.bytes = s.known_bytes = mesh_bytes(*mesh);
      s.mesh = std::move(mesh);
      bytes_ += s.bytes;
      loaded_bytes_total_ += s.bytes;
      ++loaded_meshes_total_;
      ++counters_.loads;
      evict_locked();
    }
    changed_.notify_all();
  }
}

}  // namespace surfrec::viewer
