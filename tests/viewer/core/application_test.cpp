#include <doctest/doctest.h>

#include <cstdlib>
#include <fstream>
#include <thread>

#include "core/application.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/io/file_util.hpp"
#include "viewer/core/fake_clock.hpp"
#include "viewer/core/viewer_test_data.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using surfrec::viewer::Application;
using surfrec::viewer::ApplicationOptions;
using Status = surfrec::viewer::ReconstructionResult::Status;

namespace {

// Lets the debounce interval pass, waits for the worker and collects the result into the application.
void settle(Application& app, const surfrec::test::FakeClock& clock) {
  app.update();
  clock.advance(1s);
  app.update();
  REQUIRE(app.job().wait_idle(120s));
  app.update();
}

bool has_message(const Application& app, const std::string& part, surfrec::viewer::Message::Level level) {
  for (const auto& m : app.messages())
    if (m.level == level && m.text.find(part) != std::string::npos) return true;
  return false;
}

}  // namespace

TEST_CASE("application: opening a folder reconstructs the first frame; switching frames re-runs") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_frames", 3);
  surfrec::test::FakeClock clock;
  Application app(ApplicationOptions{clock.function(), 300ms, true});
  REQUIRE(app.config().assign(surfrec::test::small_config()));
  REQUIRE(app.open_folder(dir));
  settle(app, clock);
  REQUIRE(app.current());
  CHECK(app.current()->frame == 1);
  CHECK(app.job().runs_started() == 1);

  REQUIRE(app.select_frame(3));
  settle(app, clock);
  REQUIRE(app.current());
  CHECK(app.current()->frame == 3);
  CHECK(app.job().runs_started() == 2);
  CHECK(fs::exists(app.current()->mesh_path));
  CHECK(app.current()->mesh_path.filename().string().rfind("ParticleData_Fluid_3_surface_", 0) == 0);

  // Nothing changed: no new run.
  settle(app, clock);
  CHECK(app.job().runs_started() == 2);

  // A missing frame is a message; the shown frame stays.
  CHECK_FALSE(app.select_frame(42));
  CHECK(has_message(app, "frame 42", surfrec::viewer::Message::Level::error));
  settle(app, clock);
  CHECK(app.current()->frame == 3);
  CHECK(app.job().runs_started() == 2);
}

TEST_CASE("application: a parameter change triggers exactly one debounced re-run") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_param", 1);
  surfrec::test::FakeClock clock;
  Application app(ApplicationOptions{clock.function(), 300ms, true});
  REQUIRE(app.config().assign(surfrec::test::small_config()));
  REQUIRE(app.open_folder(dir));
  settle(app, clock);
  REQUIRE(app.current());
  const std::string first_hash = app.current()->config_hash;
  const auto runs = app.job().runs_started();

  // A slider drag: many edits, each within the debounce interval of the previous one.
  for (double iso : {0.61, 0.62, 0.63, 0.64, 0.65}) {
    REQUIRE(app.config().set("iso_value", iso));
    app.update();
    clock.advance(100ms);
    app.update();
  }
  CHECK(app.job().runs_started() == runs);  // still debouncing
  clock.advance(300ms);
  app.update();
  CHECK(app.job().runs_started() == runs + 1);
  REQUIRE(app.job().wait_idle(120s));
  app.update();
  clock.advance(1s);
  app.update();
  CHECK(app.job().runs_started() == runs + 1);
  REQUIRE(app.current());
  CHECK(app.current()->config_hash != first_hash);
  CHECK(app.current()->config_hash == app.config().validation().hash);
}

TEST_CASE("application: an invalid parameter is a message and does not run; fixing it runs") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_invalid", 1);
  surfrec::test::FakeClock clock;
  Application app(ApplicationOptions{clock.function(), 300ms, true});
  REQUIRE(app.config().assign(surfrec::test::small_config()));
  REQUIRE(app.open_folder(dir));
  settle(app, clock);
  const auto runs = app.job().runs_started();
  REQUIRE(app.config().set("smoothing_length", 0.0));
  settle(app, clock);
  CHECK(app.job().runs_started() == runs);
  CHECK(app.reconstruction_error().find("/smoothing_length") != std::string::npos);
  CHECK(has_message(app, "/smoothing_length", surfrec::viewer::Message::Level::error));
  REQUIRE(app.config().set("smoothing_length", 2.5));
  settle(app, clock);
  CHECK(app.job().runs_started() == runs + 1);
  CHECK(app.reconstruction_error().empty());
}

TEST_CASE("application: an unreadable frame and a grid over the memory budget are messages") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_bad_input", 2);
  std::ofstream(dir / "ParticleData_Fluid_2.bgeo", std::ios::binary | std::ios::trunc) << "garbage";
  surfrec::test::FakeClock clock;
  Application app(ApplicationOptions{clock.function(), 300ms, true});
  REQUIRE(app.config().assign(surfrec::test::small_config()));
  REQUIRE(app.open_folder(dir));
  settle(app, clock);
  REQUIRE(app.current());
  REQUIRE(app.select_frame(2));
  settle(app, clock);
  CHECK(app.reconstruction_error().find("ParticleData_Fluid_2.bgeo") != std::string::npos);
  CHECK(app.current()->frame == 1);  // the viewport keeps the last good mesh
  REQUIRE(app.last_finished());
  CHECK(app.last_finished()->status == Status::failed);

  REQUIRE(app.select_frame(1));
  REQUIRE(app.config().set("cube_size", 0.1));
  REQUIRE(app.config().set("memory_budget_mb", 1));
  settle(app, clock);
  CHECK(app.reconstruction_error().find("budget") != std::string::npos);
  CHECK(has_message(app, "budget", surfrec::viewer::Message::Level::error));

  CHECK_FALSE(app.open_folder(dir / "missing"));
  CHECK(has_message(app, "missing", surfrec::viewer::Message::Level::error));
  CHECK_FALSE(app.load_config(dir / "missing.json"));
  CHECK(has_message(app, "missing.json", surfrec::viewer::Message::Level::error));
}

TEST_CASE("application: cancel from the application reports a cancelled run") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_cancel", 1, 0.9f);
  Application app(ApplicationOptions{std::chrono::steady_clock::now, 0ms, false});
  nlohmann::json config = surfrec::test::small_config();
  config["cube_size"] = 0.35;
  REQUIRE(app.config().assign(config));
  REQUIRE(app.open_folder(dir));
  app.rerun();
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (app.job().progress().stage.empty() && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(1ms);
  app.cancel();
  REQUIRE(app.job().wait_idle(60s));
  app.update();
  REQUIRE(app.last_finished());
  CHECK(app.last_finished()->status == Status::cancelled);
  CHECK_FALSE(app.current());
  CHECK(has_message(app, "cancelled", surfrec::viewer::Message::Level::info));
}

TEST_CASE("application: the saved config makes surfrec frame write the same mesh file") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_cli", 2);
  surfrec::test::FakeClock clock;
  Application app(ApplicationOptions{clock.function(), 300ms, true});
  REQUIRE(app.config().assign(surfrec::test::small_config()));
  REQUIRE(app.config().set("iso_value", 0.58));
  REQUIRE(app.open_folder(dir));
  REQUIRE(app.select_frame(2));
  settle(app, clock);
  REQUIRE(app.current());
  const fs::path viewer_mesh = app.current()->mesh_path;
  REQUIRE(fs::exists(viewer_mesh));
  const fs::path saved = dir / "saved_config.json";
  REQUIRE(app.save_config(saved));

  // The CLI on a copy of the frame, so that it does not overwrite the viewer's file.
  const fs::path other = surfrec::test::scratch_dir("viewer_app_cli_copy");
  fs::copy_file(dir / "ParticleData_Fluid_2.bgeo", other / "ParticleData_Fluid_2.bgeo");
  const std::string command = std::string("\"") + SURFREC_CLI + "\" frame \"" + saved.string() + "\" --folder \"" +
                              other.string() + "\" --frame 2 --quiet";
  REQUIRE(std::system(command.c_str()) == 0);
  const fs::path cli_mesh = other / viewer_mesh.filename();
  REQUIRE(fs::exists(cli_mesh));
  const auto viewer_bytes = surfrec::io::read_file_bytes(viewer_mesh);
  const auto cli_bytes = surfrec::io::read_file_bytes(cli_mesh);
  CHECK(viewer_bytes.size() == cli_bytes.size());
  CHECK(viewer_bytes == cli_bytes);
}

TEST_CASE("application: batch over all frames, and Slurm scripts instead when ticked") {
  const fs::path dir = surfrec::test::make_sequence("viewer_app_batch", 3);
  Application app(ApplicationOptions{std::chrono::steady_clock::now, 300ms, false});
  CHECK_FALSE(app.start_batch());  // no folder yet
  REQUIRE(app.config().assign(surfrec::test::small_config()));
  REQUIRE(app.open_folder(dir));
  CHECK(app.batch_threads == surfrec::viewer::default_thread_count());
  app.batch_threads = 2;
  REQUIRE(app.start_batch());
  REQUIRE(app.batch().wait(120s));
  app.update();
  REQUIRE(app.last_batch());
  CHECK(app.last_batch()->done == 3);
  CHECK(has_message(app, "3 done", surfrec::viewer::Message::Level::info));

  app.batch_writes_slurm = true;
  app.cluster.partition = "gpu-test";
  app.surfrec_executable = SURFREC_CLI;
  REQUIRE(app.start_batch());
  REQUIRE(app.last_slurm());
  CHECK(fs::exists(app.last_slurm()->array_script));
  CHECK(has_message(app, "sbatch", surfrec::viewer::Message::Level::info));
}
