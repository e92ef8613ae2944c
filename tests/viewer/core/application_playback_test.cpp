#include <doctest/doctest.h>

#include "core/application.hpp"
#include "viewer/core/fake_clock.hpp"
#include "viewer/core/viewer_test_data.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using surfrec::viewer::Application;
using surfrec::viewer::ApplicationOptions;
using surfrec::viewer::FrameStatus;
using surfrec::viewer::ViewSource;

namespace {

std::vector<FrameStatus> settled_statuses(Application& app) {
  app.update();
  REQUIRE(app.player().cache().wait_idle(60s));
  return app.player().cache().statuses();
}

}  // namespace

TEST_CASE("application: the configuration's computed meshes play; frames not computed are shown so and computed from there") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_playback", 3);
  surfrec::test::FakeClock clock;
  ApplicationOptions options;
  options.clock = clock.function();
  options.debounce = 10ms;
  Application app(options);
  REQUIRE(app.config().assign(surfrec::test::small_config()));
  REQUIRE(app.open_folder(dir));
  app.show_computed_meshes(true);
  CHECK(app.view_source() == ViewSource::meshes);
  const auto none = settled_statuses(app);
  CHECK(none == std::vector<FrameStatus>(3, FrameStatus::not_computed));
  const std::string hash = app.config().validation().hash;
  CHECK(app.player().sequence().config_hash == hash);
  CHECK(app.player().missing_frames().size() == 3);
  clock.advance(1s);
  app.update();
  CHECK(app.job().runs_started() == 0);  // showing meshes never reconstructs by itself

  // The frame at the head, computed from the player: written like surfrec frame, then shown.
  REQUIRE(app.compute_shown_frame());
  REQUIRE(app.job().wait_idle(120s));
  auto statuses = settled_statuses(app);
  CHECK(statuses[0] == FrameStatus::ready);
  CHECK(fs::exists(app.player().sequence().frames[0].mesh));
  REQUIRE(app.player().mesh());
  CHECK(app.player().mesh()->triangle_count() > 100);

  // The others by a batch over the missing frames; the cache picks them up.
  REQUIRE(app.compute_missing_frames());
  REQUIRE(app.batch().wait(120s));
  statuses = settled_statuses(app);
  CHECK(statuses == std::vector<FrameStatus>(3, FrameStatus::ready));
  CHECK(app.player().missing_frames().empty());

  // The simulation panel's frame moves the play head, and playing moves the panel's frame.
  REQUIRE(app.select_frame(3));
  app.update();
  CHECK(app.player().position() == 2);
  app.player().playback().set_fps(10);
  app.player().playback().set_loop(true);
  app.player().playback().play();
  clock.advance(100ms);
  app.update();
  CHECK(app.player().position() == 0);
  CHECK(app.folder().selected()->number == 1);
  app.player().playback().pause();

  // A parameter that changes the mesh: the meshes of the new hash, none computed yet.
  REQUIRE(app.config().set("iso_value", 0.55));
  statuses = settled_statuses(app);
  CHECK(app.player().sequence().config_hash != hash);
  CHECK(statuses == std::vector<FrameStatus>(3, FrameStatus::not_computed));

  // The same folder opened as meshes only: the meshes there are of the first hash, so those play.
  REQUIRE(app.open_meshes(dir));
  CHECK(app.meshes_only());
  CHECK_FALSE(app.folder().is_open());
  CHECK(app.player().sequence().config_hash == hash);
  CHECK(settled_statuses(app) == std::vector<FrameStatus>(3, FrameStatus::ready));
  CHECK_FALSE(app.compute_shown_frame());  // no particles to compute from

  // One mesh file; and back to the simulation folder.
  const fs::path one = app.player().sequence().frames[1].mesh;
  REQUIRE(app.open_path(one));
  CHECK(app.player().sequence().frames.size() == 1);
  CHECK(app.player().frame()->number == 2);
  REQUIRE(app.open_path(dir));
  CHECK(app.folder().is_open());
  CHECK(app.view_source() == ViewSource::reconstruction);
}
