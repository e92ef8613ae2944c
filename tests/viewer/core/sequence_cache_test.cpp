#include <doctest/doctest.h>

#include <condition_variable>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "core/sequence_cache.hpp"
#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/io/mesh_io.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using surfrec::TriangleMesh;
using surfrec::viewer::FrameStatus;
using surfrec::viewer::SequenceCache;
using surfrec::viewer::SequenceCacheOptions;

namespace {

// A loader the test holds back: each load waits for a permit; it records which files it was asked for,
// and builds a mesh of `vertices_per_frame` vertices and as many triangles (24 bytes per vertex).
class GatedLoader {
 public:
  std::size_t vertices_per_frame = 100;
  std::map<std::string, std::size_t> vertices;  // per file name, overriding vertices_per_frame

  surfrec::viewer::MeshLoader function() {
    return [this](const fs::path& path, const std::atomic<bool>& cancelled) {
      std::unique_lock lock(mutex_);
      order_.push_back(path.filename().string());
      cv_.notify_all();
      cv_.wait(lock, [&] { return open_ || permits_ > 0; });
      if (!open_) --permits_;
      saw_cancel_.push_back(cancelled.load());
      const auto it = vertices.find(path.filename().string());
      const std::size_t n = it != vertices.end() ? it->second : vertices_per_frame;
      auto mesh = std::make_shared<TriangleMesh>();
      mesh->vertices.resize(n);
      mesh->triangles.resize(n, {0, 0, 0});
      return std::shared_ptr<const TriangleMesh>(std::move(mesh));
    };
  }
  void open() {
    std::lock_guard lock(mutex_);
    open_ = true;
    cv_.notify_all();
  }
  void permit(int n = 1) {
    std::lock_guard lock(mutex_);
    permits_ += n;
    cv_.notify_all();
  }
  bool wait_requests(std::size_t n) {
    std::unique_lock lock(mutex_);
    return cv_.wait_for(lock, 30s, [&] { return order_.size() >= n; });
  }
  std::vector<std::string> order() const {
    std::lock_guard lock(mutex_);
    return order_;
  }
  std::vector<bool> saw_cancel() const {
    std::lock_guard lock(mutex_);
    return saw_cancel_;
  }

 private:
  mutable std::mutex mutex_;
  std::condition_variable cv_;
  std::vector<std::string> order_;
  std::vector<bool> saw_cancel_;
  int permits_ = 0;
  bool open_ = false;
};

// Opens the gate when a test ends early, so that the cache's destructor can join its worker.
struct OpenOnExit {
  GatedLoader& loader;
  ~OpenOnExit() { loader.open(); }
};

// `count` files frame_<i>.vtk (empty: the gated loader does not read them); names in `skip` are left out.
std::vector<fs::path> empty_files(const std::string& name, std::size_t count, std::vector<std::size_t> skip = {}) {
  const fs::path dir = surfrec::test::scratch_dir(name);
  std::vector<fs::path> paths;
  for (std::size_t i = 0; i < count; ++i) {
    paths.push_back(dir / ("frame_" + std::to_string(i) + ".vtk"));
    if (std::find(skip.begin(), skip.end(), i) == skip.end()) std::ofstream(paths.back()) << "x";
  }
  return paths;
}

std::vector<std::string> names(std::initializer_list<int> indices) {
  std::vector<std::string> out;
  for (int i : indices) out.push_back("frame_" + std::to_string(i) + ".vtk");
  return out;
}

std::vector<std::size_t> ready_frames(const SequenceCache& cache) {
  std::vector<std::size_t> out;
  const auto s = cache.statuses();
  for (std::size_t i = 0; i < s.size(); ++i)
    if (s[i] == FrameStatus::ready) out.push_back(i);
  return out;
}

}  // namespace

TEST_CASE("sequence cache: loads the play head first, then the frames after it in the play direction") {
  GatedLoader loader;
  SequenceCache cache({std::uint64_t(1) << 30, 3, loader.function()});
  OpenOnExit guard{loader};
  cache.set_frames(empty_files("viewer_cache_order", 10));
  REQUIRE(loader.wait_requests(1));  // frame 0 (the head after set_frames) is in flight
  CHECK(cache.state(0).status == FrameStatus::loading);
  CHECK(cache.state(1).status == FrameStatus::queued);
  CHECK(cache.state(3).status == FrameStatus::queued);
  CHECK(cache.state(4).status == FrameStatus::on_disk);  // outside the window of 3 ahead

  cache.set_play_head(4, 1, false);  // the queue follows the head at once
  CHECK(cache.state(7).status == FrameStatus::queued);
  CHECK(cache.state(1).status == FrameStatus::on_disk);
  loader.open();
  REQUIRE(cache.wait_idle(30s));
  CHECK(loader.order() == names({0, 4, 5, 6, 7}));
  CHECK(ready_frames(cache) == std::vector<std::size_t>{0, 4, 5, 6, 7});

  // Backward with wrapping: 1, then 0 (ready already), 9, 8.
  cache.set_play_head(1, -1, true);
  REQUIRE(cache.wait_idle(30s));
  CHECK(loader.order() == names({0, 4, 5, 6, 7, 1, 9, 8}));
  // Without wrapping, the window stops at the first frame.
  cache.set_play_head(2, -1, false);
  REQUIRE(cache.wait_idle(30s));
  CHECK(loader.order() == names({0, 4, 5, 6, 7, 1, 9, 8, 2}));
  CHECK(cache.counters().loads == 9);
  CHECK(cache.mesh(9));
  CHECK_FALSE(cache.mesh(3));
}

TEST_CASE("sequence cache: a frame without a file is not computed and is not loaded") {
  GatedLoader loader;
  loader.open();
  SequenceCache cache({std::uint64_t(1) << 30, 4, loader.function()});
  OpenOnExit guard{loader};
  auto paths = empty_files("viewer_cache_missing", 4, {2});
  paths.push_back({});  // a frame with no mesh path at all
  cache.set_frames(paths);
  REQUIRE(cache.wait_idle(30s));
  CHECK(cache.state(2).status == FrameStatus::not_computed);
  CHECK(cache.state(4).status == FrameStatus::not_computed);
  CHECK(loader.order() == names({0, 1, 3}));

  // The frame gets computed: a rescan finds it and it is loaded.
  std::ofstream(paths[2]) << "x";
  cache.rescan();
  REQUIRE(cache.wait_idle(30s));
  CHECK(cache.state(2).status == FrameStatus::ready);
  // Its file removed: not computed again, memory released.
  const auto before = cache.bytes_cached();
  fs::remove(paths[3]);
  cache.rescan();
  CHECK(cache.state(3).status == FrameStatus::not_computed);
  CHECK(cache.bytes_cached() == before - surfrec::viewer::mesh_bytes(*cache.mesh(0)));
}

TEST_CASE("sequence cache: the byte limit bounds the memory; frames farthest from the play head go first") {
  GatedLoader loader;
  loader.vertices_per_frame = 1000;  // 24000 bytes per frame
  loader.open();
  const std::uint64_t frame_bytes = 24000;
  SequenceCache cache({frame_bytes * 7 / 2, 10, loader.function()});  // room for 3.5 frames
  OpenOnExit guard{loader};
  cache.set_frames(empty_files("viewer_cache_limit", 12));
  REQUIRE(cache.wait_idle(30s));
  // The window shrinks to what fits: 3 frames, none loaded only to be dropped.
  CHECK(ready_frames(cache) == std::vector<std::size_t>{0, 1, 2});
  CHECK(cache.bytes_cached() == 3 * frame_bytes);
  CHECK(cache.counters().evictions == 0);
  CHECK(cache.state(3).status == FrameStatus::on_disk);

  // The head jumps ahead: the frames behind it are dropped, the farthest first.
  cache.set_play_head(6, 1, false);
  REQUIRE(cache.wait_idle(30s));
  CHECK(ready_frames(cache) == std::vector<std::size_t>{6, 7, 8});
  CHECK(cache.counters().evictions == 3);
  CHECK(cache.bytes_cached() <= cache.byte_limit());
  CHECK(loader.order() == names({0, 1, 2, 6, 7, 8}));

  // Looping near the end: the window wraps to frame 0; 8, 7 and 6 are now the farthest ahead and are dropped.
  cache.set_play_head(10, 1, true);
  REQUIRE(cache.wait_idle(30s));
  CHECK(ready_frames(cache) == std::vector<std::size_t>{0, 10, 11});
  CHECK(cache.bytes_cached() <= cache.byte_limit());

  // A lower limit evicts at once, keeping what is nearest to the head; the head stays even alone over the limit.
  cache.set_byte_limit(frame_bytes * 3 / 2);
  CHECK(ready_frames(cache) == std::vector<std::size_t>{10});
  cache.set_byte_limit(100);
  CHECK(ready_frames(cache) == std::vector<std::size_t>{10});
  CHECK(cache.mesh(10));
}

TEST_CASE("sequence cache: a shown mesh stays valid after its eviction") {
  GatedLoader loader;
  loader.open();
  SequenceCache cache({24000, 2, loader.function()});  // 100 vertices = 2400 bytes per frame
  OpenOnExit guard{loader};
  cache.set_frames(empty_files("viewer_cache_shared", 20));
  REQUIRE(cache.wait_idle(30s));
  const auto shown = cache.mesh(0);
  REQUIRE(shown);
  cache.set_byte_limit(2400);
  cache.set_play_head(10, 1, false);
  REQUIRE(cache.wait_idle(30s));
  CHECK_FALSE(cache.mesh(0));
  CHECK(shown->vertices.size() == 100);  // still held by the viewer
}

TEST_CASE("sequence cache: a new sequence abandons the queued loads and throws away the one in flight") {
  GatedLoader loader;
  SequenceCache cache({std::uint64_t(1) << 30, 4, loader.function()});
  OpenOnExit guard{loader};
  const auto first = empty_files("viewer_cache_cancel_a", 6);
  cache.set_frames(first);
  REQUIRE(loader.wait_requests(1));  // frame 0 of the first folder is being read

  const fs::path dir = surfrec::test::scratch_dir("viewer_cache_cancel_b");
  std::vector<fs::path> second;
  for (int i = 0; i < 3; ++i) {
    second.push_back(dir / ("other_" + std::to_string(i) + ".vtk"));
    std::ofstream(second.back()) << "x";
  }
  cache.set_frames(second);
  CHECK(cache.frame_count() == 3);
  CHECK(cache.state(0).status == FrameStatus::queued);  // the new frame 0, not loaded yet
  loader.open();
  REQUIRE(cache.wait_idle(30s));
  const auto order = loader.order();
  REQUIRE(order.size() == 4);
  CHECK(order[0] == "frame_0.vtk");  // the first folder's frames 1-4 were never read
  CHECK(order[1] == "other_0.vtk");
  CHECK(order[3] == "other_2.vtk");
  CHECK(loader.saw_cancel().front());  // the loader in flight was told
  CHECK(cache.counters().discarded == 1);
  CHECK(cache.counters().loads == 3);
  CHECK(ready_frames(cache) == std::vector<std::size_t>{0, 1, 2});
  CHECK(cache.generation() == 2);
}

TEST_CASE("sequence cache: a corrupt mesh fails with a message naming it, the others load; fixed, it loads") {
  const fs::path dir = surfrec::test::scratch_dir("viewer_cache_corrupt");
  const TriangleMesh good = surfrec::test::octahedron();
  surfrec::io::write_mesh(good, dir / "frame_1.vtk");
  {
    std::ofstream bad(dir / "frame_2.vtk", std::ios::binary);
    bad << "# vtk DataFile Version 3.0\nnot a mesh\nBINARY\nDATASET POLYDATA\nPOINTS 1000 float\n\x01\x02";
  }
  TriangleMesh without_normals = good;
  without_normals.normals.clear();
  surfrec::io::write_mesh(without_normals, dir / "frame_3.ply");
  SequenceCache cache;  // the viewer's own loader (io::read_mesh)
  cache.set_frames({dir / "frame_1.vtk", dir / "frame_2.vtk", dir / "frame_3.ply", dir / "frame_4.vtk"});
  REQUIRE(cache.wait_idle(30s));
  CHECK(cache.state(0).status == FrameStatus::ready);
  const auto failed = cache.state(1);
  CHECK(failed.status == FrameStatus::failed);
  CHECK(failed.error.find("frame_2.vtk") != std::string::npos);
  CHECK(cache.state(2).status == FrameStatus::ready);
  CHECK(cache.state(3).status == FrameStatus::not_computed);
  REQUIRE(cache.mesh(2));
  CHECK(cache.mesh(2)->triangle_count() == good.triangle_count());
  CHECK(cache.mesh(2)->normals.size() == good.vertices.size());  // computed for display
  CHECK(cache.counters().failures == 1);

  // Not retried while the file stays the same; read again once it is rewritten.
  cache.rescan();
  REQUIRE(cache.wait_idle(30s));
  CHECK(cache.counters().failures == 1);
  surfrec::io::write_mesh(good, dir / "frame_2.vtk");
  cache.rescan();
  REQUIRE(cache.wait_idle(30s));
  CHECK(cache.state(1).status == FrameStatus::ready);
  CHECK(cache.state(1).error.empty());
}

TEST_CASE("sequence cache: a mesh computed in the process is inserted as ready") {
  GatedLoader loader;
  SequenceCache cache({std::uint64_t(1) << 30, 0, loader.function()});
  OpenOnExit guard{loader};
  const auto paths = empty_files("viewer_cache_insert", 3, {1});
  cache.set_frames(paths);
  REQUIRE(loader.wait_requests(1));
  auto mesh = std::make_shared<const TriangleMesh>(surfrec::test::octahedron());
  std::ofstream(paths[1]) << "x";  // written by the reconstruction
  cache.insert(1, mesh);
  CHECK(cache.state(1).status == FrameStatus::ready);
  CHECK(cache.mesh(1) == mesh);
  cache.rescan();  // the file written with it is not a change
  CHECK(cache.mesh(1) == mesh);
  loader.open();
  REQUIRE(cache.wait_idle(30s));
}
