#include <doctest/doctest.h>

#include <fstream>
#include <thread>

#include "core/application.hpp"
#include "core/reconstruction_job.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/config/config.hpp"
#include "viewer/core/fake_clock.hpp"
#include "viewer/core/viewer_test_data.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;
using nlohmann::json;
using surfrec::viewer::ReconstructionJob;
using surfrec::viewer::ReconstructionRequest;
using Status = surfrec::viewer::ReconstructionResult::Status;

namespace {

std::shared_ptr<const surfrec::viewer::ReconstructionResult> finish(ReconstructionJob& job) {
  REQUIRE(job.wait_idle(120s));
  return job.take_result();
}

}  // namespace

TEST_CASE("reconstruction job: a request runs once the debounce interval has passed, and writes the mesh like surfrec frame") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::make_sequence("viewer_job_debounce", 1);
  surfrec::test::FakeClock clock;
  ReconstructionJob job(clock.function(), 300ms);
  const fs::path input = dir / "ParticleData_Fluid_1.bgeo";
  job.request({input, 1, surfrec::test::small_config()});
  job.update();
  CHECK(job.state() == ReconstructionJob::State::waiting);
  clock.advance(299ms);
  job.update();
  CHECK(job.runs_started() == 0);
  clock.advance(1ms);
  job.update();
  CHECK(job.runs_started() == 1);

  const auto result = finish(job);
  REQUIRE(result);
  INFO(result->error);
  REQUIRE(result->status == Status::done);
  CHECK(result->frame == 1);
  const auto settings = surfrec::config::build_settings(surfrec::test::small_config());
  const fs::path expected = surfrec::batch::mesh_path_for(input, "", surfrec::config::config_hash(settings.effective), "vtk");
  CHECK(result->mesh_path == expected);
  CHECK(fs::exists(expected));
  CHECK(surfrec::batch::output_is_current(input, expected, surfrec::config::config_hash(settings.effective)));
  REQUIRE(result->mesh);
  REQUIRE(result->particles);
  CHECK(result->mesh->triangle_count() == result->frame_result.stats.triangles);
  CHECK(result->mesh->triangle_count() > 100);
  CHECK(result->particles->size() == result->frame_result.stats.particles);
  CHECK(result->metrics.at("triangles").get<std::size_t>() == result->mesh->triangle_count());
  // Stages as the CLI reports them, without the viewer's own copy step.
  std::vector<std::string> names;
  for (const auto& s : result->frame_result.stats.stages) names.push_back(s.name);
  REQUIRE_FALSE(names.empty());
  CHECK(names.front() == "read");
  CHECK(names.back() == "write");
  for (const auto& n : names) CHECK(n.find("viewer") == std::string::npos);
  CHECK(job.state() == ReconstructionJob::State::idle);
  CHECK(job.take_result() == nullptr);
}

TEST_CASE("reconstruction job: requests within the debounce interval coalesce into one run of the newest") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::make_sequence("viewer_job_coalesce", 3);
  surfrec::test::FakeClock clock;
  ReconstructionJob job(clock.function(), 300ms);
  for (int k = 1; k <= 3; ++k) {
    job.request({dir / ("ParticleData_Fluid_" + std::to_string(k) + ".bgeo"), k, surfrec::test::small_config()});
    clock.advance(200ms);  // each request restarts the interval
    job.update();
    CHECK(job.runs_started() == 0);
  }
  clock.advance(100ms);
  job.update();
  job.update();
  CHECK(job.runs_started() == 1);
  const auto result = finish(job);
  REQUIRE(result);
  CHECK(result->status == Status::done);
  CHECK(result->frame == 3);
}

TEST_CASE("reconstruction job: cancel stops a running reconstruction without writing a mesh") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::make_sequence("viewer_job_cancel", 1, 0.9f);  // ~20k particles
  json config = surfrec::test::small_config();
  config["cube_size"] = 0.35;  // slow enough to be caught running
  ReconstructionJob job;
  const fs::path input = dir / "ParticleData_Fluid_1.bgeo";
  job.request_now({input, 1, config});
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (job.progress().stage.empty() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  CHECK(job.state() == ReconstructionJob::State::running);
  job.cancel();
  const auto result = finish(job);
  REQUIRE(result);
  CHECK(result->status == Status::cancelled);
  CHECK(result->error.find("cancelled") != std::string::npos);
  CHECK_FALSE(result->mesh);
  const auto settings = surfrec::config::build_settings(config);
  CHECK_FALSE(fs::exists(surfrec::batch::mesh_path_for(input, "", surfrec::config::config_hash(settings.effective), "vtk")));
}

TEST_CASE("reconstruction job: a newer request cancels the running one; only the newest result is reported") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::make_sequence("viewer_job_supersede", 2, 0.9f);
  json slow = surfrec::test::small_config();
  slow["cube_size"] = 0.35;
  ReconstructionJob job;
  job.request_now({dir / "ParticleData_Fluid_1.bgeo", 1, slow});
  const auto deadline = std::chrono::steady_clock::now() + 60s;
  while (job.progress().stage.empty() && std::chrono::steady_clock::now() < deadline) std::this_thread::sleep_for(1ms);
  job.request_now({dir / "ParticleData_Fluid_2.bgeo", 2, surfrec::test::small_config()});
  const auto result = finish(job);
  REQUIRE(result);
  CHECK(result->status == Status::done);
  CHECK(result->frame == 2);
  CHECK(job.runs_started() == 2);
}

TEST_CASE("reconstruction job: errors become results with a message, and the job keeps working") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::make_sequence("viewer_job_errors", 1);
  ReconstructionJob job;

  SUBCASE("missing frame file") {
    job.request_now({dir / "ParticleData_Fluid_9.bgeo", 9, surfrec::test::small_config()});
    const auto r = finish(job);
    REQUIRE(r);
    CHECK(r->status == Status::failed);
    CHECK(r->error.find("ParticleData_Fluid_9.bgeo") != std::string::npos);
  }
  SUBCASE("unreadable file") {
    std::ofstream(dir / "ParticleData_Fluid_2.bgeo", std::ios::binary) << "this is not a particle file";
    job.request_now({dir / "ParticleData_Fluid_2.bgeo", 2, surfrec::test::small_config()});
    const auto r = finish(job);
    REQUIRE(r);
    CHECK(r->status == Status::failed);
    CHECK(r->error.find("ParticleData_Fluid_2.bgeo") != std::string::npos);
  }
  SUBCASE("invalid parameter") {
    json config = surfrec::test::small_config();
    config["iso_value"] = 1.5;
    job.request_now({dir / "ParticleData_Fluid_1.bgeo", 1, config});
    const auto r = finish(job);
    REQUIRE(r);
    CHECK(r->status == Status::failed);
    CHECK(r->error.find("invalid parameter") != std::string::npos);
    CHECK(r->error.find("/iso_value") != std::string::npos);
  }
  SUBCASE("grid over the memory budget") {
    json config = surfrec::test::small_config();
    config["cube_size"] = 0.1;
    config["memory_budget_mb"] = 1;
    job.request_now({dir / "ParticleData_Fluid_1.bgeo", 1, config});
    const auto r = finish(job);
    REQUIRE(r);
    CHECK(r->status == Status::failed);
    CHECK(r->error.find("budget") != std::string::npos);
  }
  // After any failure the next request still runs.
  job.request_now({dir / "ParticleData_Fluid_1.bgeo", 1, surfrec::test::small_config()});
  const auto ok = finish(job);
  REQUIRE(ok);
  CHECK(ok->status == Status::done);
}
