#include <doctest/doctest.h>

#include <fstream>
#include <sstream>

#include "core/application.hpp"
#include "core/batch_job.hpp"
#include "surfrec/batch/frame_job.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "viewer/core/viewer_test_data.hpp"

namespace fs = std::filesystem;
using namespace std::chrono_literals;

namespace {

std::string read_text(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace

TEST_CASE("batch job: reconstructs every frame on its thread, reports progress and writes the summary") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::make_sequence("viewer_batch", 3);
  const auto frames = surfrec::io::find_frames(dir);
  surfrec::viewer::BatchJob job;
  CHECK(surfrec::viewer::default_thread_count() >= 1);
  REQUIRE(job.start({dir, frames, surfrec::test::small_config(), 2, false}));
  std::string error;
  CHECK_FALSE(job.start({dir, frames, surfrec::test::small_config(), 2, false}, &error));  // one at a time
  REQUIRE(job.wait(120s));
  const auto outcome = job.take_outcome();
  REQUIRE(outcome);
  CHECK(outcome->error.empty());
  CHECK(outcome->done == 3);
  CHECK(outcome->failed == 0);
  CHECK(job.progress().finished == 3);
  CHECK(job.progress().total == 3);
  const std::string hash =
      surfrec::config::config_hash(surfrec::config::build_settings(surfrec::test::small_config()).effective);
  for (const auto& f : frames) CHECK(fs::exists(surfrec::batch::mesh_path_for(f.path, "", hash, "vtk")));
  CHECK(fs::exists(dir / ("surfrec_batch_" + hash + ".json")));
  CHECK(fs::exists(dir / ("surfrec_batch_" + hash + ".csv")));
  CHECK_FALSE(job.take_outcome());

  // A second run finds every frame current.
  REQUIRE(job.start({dir, frames, surfrec::test::small_config(), 2, false}));
  REQUIRE(job.wait(120s));
  const auto again = job.take_outcome();
  REQUIRE(again);
  CHECK(again->skipped == 3);
}

TEST_CASE("batch job: an empty request or an invalid config is reported, not thrown") {
  surfrec::viewer::BatchJob job;
  std::string error;
  CHECK_FALSE(job.start({".", {}, surfrec::test::small_config(), 1, false}, &error));
  CHECK(error.find("no frames") != std::string::npos);

  const fs::path dir = surfrec::test::make_sequence("viewer_batch_invalid", 1);
  nlohmann::json config = surfrec::test::small_config();
  config["smoothing_length"] = -2;
  REQUIRE(job.start({dir, surfrec::io::find_frames(dir), config, 1, false}));
  REQUIRE(job.wait(60s));
  const auto outcome = job.take_outcome();
  REQUIRE(outcome);
  CHECK(outcome->error.find("/smoothing_length") != std::string::npos);
}

TEST_CASE("slurm: the viewer writes the job-array scripts with the cluster settings edited in the window") {
  const fs::path dir = surfrec::test::make_sequence("viewer_slurm", 3);
  surfrec::viewer::SlurmRequest request;
  request.folder = dir;
  request.pattern = "ParticleData_Fluid_{}.bgeo";
  request.frames = surfrec::io::find_frames(dir);
  request.config = surfrec::test::small_config();
  request.cluster.partition = "testpart";
  request.cluster.cpus_per_task = 3;
  request.cluster.account = "acc42";
  request.surfrec = "/opt/surfrec/bin/surfrec";
  request.config_name = "mine";
  const auto files = surfrec::viewer::write_slurm_job(request);
  CHECK(files.tasks >= 1);
  REQUIRE(fs::exists(files.array_script));
  REQUIRE(fs::exists(files.summary_script));
  REQUIRE(fs::exists(files.config_copy));
  CHECK(files.array_script.filename() == "surfrec_mine_viewer_slurm.sbatch");
  const std::string script = read_text(files.array_script);
  CHECK(script.find("--partition=testpart") != std::string::npos);
  CHECK(script.find("--cpus-per-task=3") != std::string::npos);
  CHECK(script.find("--account=acc42") != std::string::npos);
  CHECK(script.find("/opt/surfrec/bin/surfrec") != std::string::npos);
  const auto frozen = surfrec::config::load_json_file(files.config_copy);
  CHECK(frozen.at("cluster").at("partition") == "testpart");
  CHECK(surfrec::config::config_hash(frozen) ==
        surfrec::config::config_hash(surfrec::config::build_settings(request.config).effective));

  request.frames.clear();
  CHECK_THROWS(surfrec::viewer::write_slurm_job(request));
}

TEST_CASE("batch job: cancel stops the batch; the frames not done are reported as cancelled") {
  surfrec::viewer::register_optional_components();
  const fs::path dir = surfrec::test::make_sequence("viewer_batch_cancel", 3, 0.9f);
  nlohmann::json config = surfrec::test::small_config();
  config["cube_size"] = 0.35;  // seconds per frame
  surfrec::viewer::BatchJob job;
  REQUIRE(job.start({dir, surfrec::io::find_frames(dir), config, 2, false}));
  job.cancel();
  REQUIRE(job.wait(120s));
  const auto outcome = job.take_outcome();
  REQUIRE(outcome);
  CHECK(outcome->error.empty());
  CHECK(outcome->cancelled);
  CHECK(outcome->done < 3);
  CHECK_FALSE(job.progress().running);
}
