#include <doctest/doctest.h>

#include <omp.h>

#include <fstream>

#include "helpers/bgeo_writer.hpp"
#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/batch/slurm_script.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {
json small_config() {
  json cfg = config::default_config();
  cfg["particle_radius"] = 0.025;
  return cfg;
}
// Frames 1..n of a moving sphere, named like SPlisHSPlasH (not zero-padded).
fs::path make_sequence(const std::string& name, int n) {
  const fs::path dir = test::scratch_dir(name);
  for (int f = 1; f <= n; ++f)
    io::write_particles(test::jittered_sphere(0.12f, 0.025f, {0.01f * f, 0, 0}, 0.1f, static_cast<unsigned>(f)),
                        dir / ("ParticleData_Fluid_" + std::to_string(f) + ".bgeo"));
  return dir;
}
}  // namespace

TEST_CASE("frame sequences: pattern detection, numeric order, gaps, other patterns, explicit pattern") {
  const fs::path dir = test::scratch_dir("frame_patterns");
  for (int f : {1, 2, 3, 10, 11, 20}) std::ofstream(dir / ("ParticleData_Fluid_" + std::to_string(f) + ".bgeo")) << "x";
  for (int f : {1, 2}) std::ofstream(dir / ("other_" + std::to_string(f) + ".xyz")) << "x";
  std::ofstream(dir / "notes.txt") << "x";
  const io::FrameSequence seq = io::find_frame_sequence(dir);
  CHECK(seq.pattern == "ParticleData_Fluid_{}.bgeo");
  REQUIRE(seq.frames.size() == 6);
  std::vector<long long> numbers;
  for (const auto& f : seq.frames) numbers.push_back(f.number);
  CHECK(numbers == std::vector<long long>{1, 2, 3, 10, 11, 20});
  CHECK(seq.gaps.size() == 14);
  CHECK(seq.gaps.front() == 4);
  REQUIRE(seq.other_patterns.size() == 1);
  CHECK(seq.other_patterns[0] == "other_{}.xyz (2 files)");
  CHECK(io::describe_frame_numbers(seq.frames) == "1-3, 10-11, 20");
  CHECK(io::find_frames(dir, "other_{}.xyz").size() == 2);
  CHECK(io::select_frames(seq.frames, "2:11").size() == 4);
  CHECK(io::select_frames(seq.frames, "1:20:10").size() == 2);  // 1 and 11
  CHECK(io::select_frames(seq.frames, "10").size() == 1);
  CHECK(io::select_frames(seq.frames, ":3").size() == 3);
  CHECK_THROWS_AS(io::select_frames(seq.frames, "a:b"), ConfigError);
  CHECK_THROWS_WITH_AS(io::find_frame(dir, 7), doctest::Contains("frames present: 1-3, 10-11, 20"), IoError);
}

TEST_CASE("batch: all frames in parallel, threads default to the hardware, reruns skip current frames") {
  const fs::path dir = make_sequence("batch_ok", 4);
  Context ctx;
  batch::BatchPlan plan;
  std::size_t calls = 0;
  auto results = batch::run_batch(io::find_frames(dir), small_config(), {}, ctx,
                                  [&](const batch::FrameResult&, std::size_t, std::size_t total) {
                                    ++calls;
                                    CHECK(total == 4);
                                  },
                                  &plan);
  CHECK(calls == 4);
  CHECK(plan.threads == omp_get_num_procs());
  REQUIRE(results.size() == 4);
  for (const auto& r : results) {
    CHECK(r.status == batch::FrameResult::Status::done);
    CHECK(fs::exists(r.mesh));
    CHECK(fs::exists(batch::sidecar_path_for(r.mesh)));
    CHECK(r.stats.triangles > 0);
  }
  results = batch::run_batch(io::find_frames(dir), small_config(), {}, ctx);
  for (const auto& r : results) CHECK(r.status == batch::FrameResult::Status::skipped);
  // A changed parameter is a different output; --force redoes current ones.
  json other = small_config();
  other["iso_value"] = 0.55;
  results = batch::run_batch(io::find_frames(dir), other, {}, ctx);
  for (const auto& r : results) CHECK(r.status == batch::FrameResult::Status::done);
  batch::BatchOptions force;
  force.force = true;
  results = batch::run_batch(io::find_frames(dir), small_config(), force, ctx);
  for (const auto& r : results) CHECK(r.status == batch::FrameResult::Status::done);
}

TEST_CASE("batch: one corrupt and one missing-data frame are reported, the others finish") {
  const fs::path dir = make_sequence("batch_faults", 5);
  const auto bytes = test::read_bytes(dir / "ParticleData_Fluid_3.bgeo");
  test::write_bytes(dir / "ParticleData_Fluid_3.bgeo", {bytes.begin(), bytes.begin() + static_cast<long>(bytes.size() / 2)});
  test::write_bytes(dir / "ParticleData_Fluid_4.bgeo", {'B', 'g', 'e', 'o'});
  batch::BatchOptions options;
  options.output_dir = dir / "meshes";
  Context ctx;
  const auto results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx);
  REQUIRE(results.size() == 5);
  for (const auto& r : results) {
    CAPTURE(r.number);
    if (r.number == 3 || r.number == 4) {
      CHECK(r.status == batch::FrameResult::Status::failed);
      CHECK(r.message.find("ParticleData_Fluid_" + std::to_string(r.number) + ".bgeo") != std::string::npos);
      CHECK_FALSE(fs::exists(r.mesh));
    } else {
      CHECK(r.status == batch::FrameResult::Status::done);
      CHECK(r.mesh.parent_path() == dir / "meshes");
    }
  }
  batch::write_summary(results, dir / "summary");
  std::ifstream in(dir / "summary.json");
  const json summary = json::parse(in);
  CHECK(summary["failed"] == 2);
  CHECK(summary["done"] == 3);
  std::ifstream csv(dir / "summary.csv");
  std::string header;
  std::getline(csv, header);
  CHECK(header.rfind("frame,status,particles", 0) == 0);
}

TEST_CASE("batch: a cancelled batch abandons frames and writes no partial mesh") {
  const fs::path dir = make_sequence("batch_cancel", 3);
  Context ctx;
  ctx.request_cancel();
  const auto results = batch::run_batch(io::find_frames(dir), small_config(), {}, ctx);
  for (const auto& r : results) {
    CHECK(r.status == batch::FrameResult::Status::cancelled);
    CHECK_FALSE(fs::exists(r.mesh));
  }
}

TEST_CASE("slurm: directives follow the cluster settings, frames are chunked within MaxArraySize") {
  batch::SlurmJob job;
  job.cluster = batch::cluster_settings_from_json(json{{"account", "rwth1234"},
                                                       {"partition", "c23ms"},
                                                       {"time", "00:30:00"},
                                                       {"mem_per_cpu", "2000M"},
                                                       {"cpus_per_task", 4},
                                                       {"max_array_size", 3},
                                                       {"modules", {"GCCcore/13.2.0", "CMake"}},
                                                       {"extra_directives", {"--mail-type=FAIL"}}});
  job.surfrec = "/opt/surfrec/bin/surfrec";
  job.config = "/hpcwork/u/run.json";
  job.folder = "/hpcwork/u/sim";
  job.pattern = "ParticleData_Fluid_{}.bgeo";
  for (int f = 1; f <= 20; ++f) job.frames.push_back(f);
  job.frames_per_task = 2;
  job.max_parallel = 2;
  job.log_dir = "/hpcwork/u/sim/logs";
  const auto s = batch::make_slurm_scripts(job);
  CHECK(s.tasks == 3);  // 20 frames, at most 3 tasks: 7 per task
  CHECK(s.frames_per_task == 7);
  const std::string& a = s.array_script;
  for (const char* line : {"#SBATCH --account=rwth1234\n", "#SBATCH --partition=c23ms\n", "#SBATCH --time=00:30:00\n",
                           "#SBATCH --mem-per-cpu=2000M\n", "#SBATCH --cpus-per-task=4\n", "#SBATCH --array=0-2%2\n",
                           "#SBATCH --mail-type=FAIL\n", "#SBATCH --output=/hpcwork/u/sim/logs/surfrec_%A_%a.out\n",
                           "set -euo pipefail\n", "  module load GCCcore/13.2.0 CMake\n",
                           "SURFREC='/opt/surfrec/bin/surfrec'\n", "--threads \"${SLURM_CPUS_PER_TASK:-1}\""}) {
    CAPTURE(line);
    CHECK(a.find(line) != std::string::npos);
  }
  CHECK(s.summary_script.find("summarize") != std::string::npos);
  CHECK_THROWS_AS(batch::cluster_settings_from_json(json{{"partiton", "x"}}), ConfigError);
  const auto defaults = batch::cluster_settings_from_json(json::object());
  CHECK(defaults.partition == "c23ms");
  CHECK(defaults.cpus_per_task == 8);
}
