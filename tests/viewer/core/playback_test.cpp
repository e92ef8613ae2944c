#include <doctest/doctest.h>

#include <fstream>
#include <set>

#include "core/mesh_sequence.hpp"
#include "core/playback.hpp"
#include "core/sequence_player.hpp"
#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "viewer/core/fake_clock.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using surfrec::viewer::Playback;

TEST_CASE("playback: one frame per period at the frame rate, never skipping a frame") {
  surfrec::test::FakeClock clock;
  Playback p(clock.function());
  p.set_frame_count(5);
  p.set_fps(10);
  p.play();
  CHECK(p.playing());
  clock.advance(99ms);
  CHECK_FALSE(p.update());
  CHECK(p.position() == 0);
  clock.advance(1ms);
  CHECK(p.update());
  CHECK(p.position() == 1);
  CHECK_FALSE(p.update());  // nothing more due at the same time
  clock.advance(350ms);     // a slow UI frame: one frame on, not three
  CHECK(p.update());
  CHECK(p.position() == 2);
  CHECK_FALSE(p.update());
  clock.advance(99ms);  // timed from the late frame
  CHECK_FALSE(p.update());
  clock.advance(1ms);
  CHECK(p.update());
  CHECK(p.position() == 3);
  CHECK(p.frames_played() == 3);
}

TEST_CASE("playback: keeps the rhythm when on time; the measured rate is the frame rate") {
  surfrec::test::FakeClock clock;
  Playback p(clock.function());
  p.set_frame_count(100);
  p.set_fps(25);
  p.play();
  for (int i = 0; i < 50; ++i) {
    clock.advance(10ms);  // a 100 Hz display
    p.update();
  }
  CHECK(p.position() == 12);  // 500 ms at 25 frames/s (40, 80, ... 480 ms)
  CHECK(p.measured_fps() == doctest::Approx(25).epsilon(0.1));
}

TEST_CASE("playback: waits on a frame that is not ready, then goes on") {
  surfrec::test::FakeClock clock;
  Playback p(clock.function());
  p.set_frame_count(4);
  p.set_fps(10);
  p.play();
  bool frame2_ready = false;
  const auto ready = [&](std::size_t i) { return i != 2 || frame2_ready; };
  clock.advance(100ms);
  CHECK(p.update(ready));
  CHECK(p.position() == 1);
  clock.advance(100ms);
  CHECK_FALSE(p.update(ready));
  CHECK(p.waiting());
  clock.advance(300ms);
  CHECK_FALSE(p.update(ready));
  CHECK(p.stalls() == 1);  // one wait, however long
  frame2_ready = true;
  CHECK(p.update(ready));  // at once, not a period later
  CHECK(p.position() == 2);
  CHECK_FALSE(p.waiting());
}

TEST_CASE("playback: loops or stops at the end; backward; play at the end starts over") {
  surfrec::test::FakeClock clock;
  Playback p(clock.function());
  p.set_frame_count(3);
  p.set_fps(10);
  p.set_loop(false);
  p.play();
  for (int i = 0; i < 10; ++i) {
    clock.advance(100ms);
    p.update();
  }
  CHECK(p.position() == 2);
  CHECK_FALSE(p.playing());  // stopped on the last frame
  p.play();
  CHECK(p.position() == 0);
  CHECK(p.playing());

  p.set_loop(true);
  std::vector<std::size_t> seen;
  for (int i = 0; i < 4; ++i) {
    clock.advance(100ms);
    p.update();
    seen.push_back(p.position());
  }
  CHECK(seen == std::vector<std::size_t>{1, 2, 0, 1});
  p.set_direction(-1);
  clock.advance(100ms);
  p.update();
  clock.advance(100ms);
  p.update();
  CHECK(p.position() == 2);  // 1, 0, then around to the last
}

TEST_CASE("playback: step pauses and moves; seek scrubs while playing; frame count and rate are clamped") {
  surfrec::test::FakeClock clock;
  Playback p(clock.function());
  p.set_frame_count(5);
  p.set_fps(10);
  p.play();
  p.step(1);
  CHECK_FALSE(p.playing());
  CHECK(p.position() == 1);
  p.step(-3);  // looping: wraps
  CHECK(p.position() == 3);
  p.set_loop(false);
  p.step(10);
  CHECK(p.position() == 4);
  p.step(-10);
  CHECK(p.position() == 0);

  p.play();
  clock.advance(50ms);
  p.seek(3);  // the scrubbed frame is shown for a whole period
  clock.advance(60ms);
  CHECK_FALSE(p.update());
  clock.advance(40ms);
  CHECK(p.update());
  CHECK(p.position() == 4);
  p.seek(99);
  CHECK(p.position() == 4);

  p.set_frame_count(2);
  CHECK(p.position() == 1);
  p.set_frame_count(1);
  CHECK_FALSE(p.playing());
  p.play();
  CHECK_FALSE(p.playing());  // nothing to play
  p.set_fps(0);
  CHECK(p.fps() == doctest::Approx(0.1));
  p.set_fps(1e9);
  CHECK(p.fps() == doctest::Approx(1000));
}

TEST_CASE("mesh sequence: surfrec's mesh names for the frames; a mesh folder picks the configuration's hash") {
  const fs::path dir = surfrec::test::scratch_dir("viewer_mesh_sequence");
  const std::vector<surfrec::io::FrameFile> frames = {{2, dir / "fluid_2.bgeo"}, {10, dir / "fluid_10.bgeo"}};
  const auto seq = surfrec::viewer::meshes_of_frames(frames, "0badcafe", "ply");
  REQUIRE(seq.frames.size() == 2);
  CHECK(seq.frames[1].mesh == surfrec::batch::mesh_path_for(frames[1].path, "", "0badcafe", "ply"));
  CHECK(seq.frames[1].particles == frames[1].path);
  CHECK(seq.frames[1].number == 10);

  const auto mesh = surfrec::test::octahedron();
  for (int k : {1, 2, 10}) surfrec::io::write_mesh(mesh, dir / ("fluid_" + std::to_string(k) + "_surface_aaaaaaaa.vtk"));
  for (int k : {1, 2}) surfrec::io::write_mesh(mesh, dir / ("fluid_" + std::to_string(k) + "_surface_bbbbbbbb.vtk"));
  std::ofstream(dir / "fluid_1_surface_bbbbbbbb.json") << "{}";  // sidecars are not meshes
  std::ofstream(dir / "notes_7.txt") << "x";

  const auto b = surfrec::viewer::find_mesh_sequence(dir, "bbbbbbbb");
  CHECK(b.config_hash == "bbbbbbbb");
  CHECK(b.frames.size() == 2);
  const auto other = surfrec::viewer::find_mesh_sequence(dir, "12345678");  // not there: the hash with the most meshes
  CHECK(other.config_hash == "aaaaaaaa");
  REQUIRE(other.frames.size() == 3);
  CHECK(other.frames[0].number == 1);
  CHECK(other.frames[1].number == 2);  // numeric order: 2 before 10
  CHECK(other.frames[2].number == 10);
  CHECK(other.frames[2].particles.empty());

  const fs::path plain = surfrec::test::scratch_dir("viewer_mesh_sequence_plain");
  for (int k : {3, 1, 2}) surfrec::io::write_mesh(mesh, plain / ("wave_" + std::to_string(k) + ".ply"));
  const auto waves = surfrec::viewer::find_mesh_sequence(plain, "aaaaaaaa");
  CHECK(waves.config_hash.empty());
  REQUIRE(waves.frames.size() == 3);
  CHECK(waves.frames[0].mesh.filename() == "wave_1.ply");

  const auto one = surfrec::viewer::single_mesh(dir / "fluid_10_surface_aaaaaaaa.vtk");
  REQUIRE(one.frames.size() == 1);
  CHECK(one.frames[0].number == 10);
  CHECK(one.config_hash == "aaaaaaaa");
  CHECK_THROWS_AS(surfrec::viewer::find_mesh_sequence(surfrec::test::scratch_dir("viewer_mesh_sequence_empty"), ""),
                  surfrec::IoError);
  CHECK_THROWS_AS(surfrec::viewer::single_mesh(dir / "missing.vtk"), surfrec::IoError);
}

TEST_CASE("sequence player: plays over frames without a mesh, waits for one still loading") {
  const fs::path dir = surfrec::test::scratch_dir("viewer_player");
  const auto mesh = surfrec::test::octahedron();
  surfrec::viewer::MeshSequence seq;
  for (int k = 1; k <= 4; ++k) {
    const fs::path file = dir / ("f_" + std::to_string(k) + ".vtk");
    if (k != 3) surfrec::io::write_mesh(mesh, file);
    seq.frames.push_back({k, file, {}});
  }
  surfrec::test::FakeClock clock;
  surfrec::viewer::SequencePlayer player(clock.function());
  player.open(seq);
  REQUIRE(player.cache().wait_idle(30s));
  CHECK(player.state().status == surfrec::viewer::FrameStatus::ready);
  player.playback().set_fps(10);
  player.playback().set_loop(false);
  player.playback().play();
  std::vector<std::size_t> seen;
  for (int i = 0; i < 6; ++i) {
    clock.advance(100ms);
    REQUIRE(player.cache().wait_idle(30s));
    if (player.update()) seen.push_back(player.position());
  }
  CHECK(seen == std::vector<std::size_t>{1, 2, 3});
  CHECK(player.cache().state(2).status == surfrec::viewer::FrameStatus::not_computed);
  CHECK(player.playback().stalls() == 0);
  CHECK(player.mesh());  // frame 4
}
