#include <doctest/doctest.h>

#include <omp.h>

#include <algorithm>
#include <fstream>
#include <sstream>

#if defined(__linux__)
#include <sys/mman.h>
#endif
#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "helpers/bgeo_writer.hpp"
#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/batch/slurm_script.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/platform.hpp"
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
// `n` identical frames: a sphere of radius R (particle spacing 2r = 0.05).
fs::path make_equal_frames(const std::string& name, int n, float R) {
  const fs::path dir = test::scratch_dir(name);
  const ParticleSet particles = test::jittered_sphere(R, 0.025f, {0, 0, 0}, 0.1f, 7);
  for (int f = 1; f <= n; ++f)
    io::write_particles(particles, dir / ("ParticleData_Fluid_" + std::to_string(f) + ".bgeo"));
  return dir;
}
constexpr std::uint64_t MB = std::uint64_t{1} << 20;
}  // namespace

// How a frame that runs alone is measured here: its RSS high-water mark where the system can
// reset it (Linux), else its accounted working set.
static batch::PeakKind alone_kind() {
  static const bool resettable = platform::reset_peak_rss();
  return resettable ? batch::PeakKind::rss : batch::PeakKind::accounted;
}
static std::string alone_kind_name() { return alone_kind() == batch::PeakKind::rss ? "rss" : "accounted"; }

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

TEST_CASE("platform: reset_peak_rss resets the high-water mark to the current resident memory") {
#if defined(__linux__)
  REQUIRE(platform::reset_peak_rss());
  const std::uint64_t base = platform::peak_rss_bytes();
  REQUIRE(base > 0);
  // 64 MB of our own pages (mmap, so that freeing them returns them to the system at once).
  const std::size_t bytes = 64 * MB;
  void* block = mmap(nullptr, bytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
  REQUIRE(block != MAP_FAILED);
  auto* p = static_cast<volatile unsigned char*>(block);
  for (std::size_t i = 0; i < bytes; i += 4096) p[i] = 1;
  const std::uint64_t high = platform::peak_rss_bytes();
  munmap(block, bytes);
  CHECK(high >= base + 60 * MB);
  CHECK(platform::peak_rss_bytes() + MB >= high);  // freeing does not lower the high-water mark ...
  REQUIRE(platform::reset_peak_rss());             // ... a reset does
  const std::uint64_t after = platform::peak_rss_bytes();
  CAPTURE(base);
  CAPTURE(high);
  CAPTURE(after);
  CHECK(after + 48 * MB <= high);
  CHECK(after <= platform::current_rss_bytes() + 4 * MB);
#else
  CHECK_FALSE(platform::reset_peak_rss());  // unsupported: the peak stays the process's running maximum
#endif
}

TEST_CASE("batch plan: frames at a time from threads, remaining frames and the memory limit with headroom") {
  const std::uint64_t GB = 1024 * MB;
  auto plan = batch::plan_frames(8, 100, 10 * GB, GB);  // 10 / (1.25 * 1) = 8 fit
  CHECK(plan.concurrent_frames == 8);
  CHECK(plan.threads_per_frame == 1);
  CHECK(plan.frame_budget_bytes == 10 * GB / 8);
  plan = batch::plan_frames(8, 100, 5 * GB, GB);  // 4 fit
  CHECK(plan.concurrent_frames == 4);
  CHECK(plan.threads_per_frame == 2);
  CHECK(plan.frame_budget_bytes == 5 * GB / 4);
  plan = batch::plan_frames(8, 100, 2 * GB, GB);  // 1.6 → 1: one at a time, all threads
  CHECK(plan.concurrent_frames == 1);
  CHECK(plan.threads_per_frame == 8);
  CHECK(plan.frame_budget_bytes == 2 * GB);
  plan = batch::plan_frames(8, 100, GB / 2, GB);  // does not even fit one: still one at a time
  CHECK(plan.concurrent_frames == 1);
  plan = batch::plan_frames(8, 3, 100 * GB, GB);  // three frames left
  CHECK(plan.concurrent_frames == 3);
  CHECK(plan.threads_per_frame == 2);
  plan = batch::plan_frames(8, 0, 100 * GB, GB);
  CHECK(plan.concurrent_frames == 1);
  CHECK(plan.threads_per_frame == 8);
  plan = batch::plan_frames(4, 100, 1000 * GB, MB);
  CHECK(plan.concurrent_frames == 4);
  CHECK(plan.memory_limit_bytes == 1000 * GB);
  CHECK(plan.frame_estimate_bytes == MB);
}

namespace {
double sidecar_budget_mb(const batch::FrameResult& r) {
  std::ifstream in(batch::sidecar_path_for(r.mesh));
  return json::parse(in).at("config").at("memory_budget_mb").get<double>();
}
}  // namespace

TEST_CASE("batch plan: a memory limit that fits one frame runs them one at a time; a big one up to threads") {
  const fs::path dir = make_equal_frames("batch_plan_limit", 6, 0.5f);
  Context ctx;
  batch::BatchOptions options;
  options.threads = 4;
  options.force = true;
  options.memory_limit_bytes = std::uint64_t{64} << 30;
  batch::BatchPlan plan;
  auto results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx, {}, &plan);
  for (const auto& r : results) REQUIRE(r.status == batch::FrameResult::Status::done);
  // The first frame ran alone and was measured; five remain, four threads.
  CHECK(plan.estimate_source != "default");
  CHECK(plan.estimate_frame == 1);
  CHECK(plan.frame_estimate_bytes >= std::max(results[0].peak_bytes, results[0].accounted_bytes));
  CHECK(plan.concurrent_frames == 4);
  CHECK(plan.threads_per_frame == 1);
  CHECK(plan.frame_budget_bytes == options.memory_limit_bytes / 4);
  // Each frame's own MemoryBudget is its share of the limit (the first one had all of it).
  CHECK(sidecar_budget_mb(results[0]) == doctest::Approx(64.0 * 1024));
  for (std::size_t i = 1; i < results.size(); ++i) CHECK(sidecar_budget_mb(results[i]) == doctest::Approx(16.0 * 1024));
  CHECK(results[0].peak_kind == alone_kind());
  for (std::size_t i = 1; i < results.size(); ++i) CHECK(results[i].peak_kind == batch::PeakKind::accounted);

  // memory_budget_mb set in the configuration is the user's, whatever the plan. (It also keeps the
  // frames' reservations, which depend on the budget, the same in the two runs below.)
  json own = small_config();
  own["memory_budget_mb"] = 300;
  results = batch::run_batch(io::find_frames(dir), own, options, ctx, {}, &plan);
  CHECK(plan.config_sets_budget);
  CHECK(plan.concurrent_frames == 4);
  CHECK(plan.frame_budget_bytes == std::uint64_t{300} * MB);
  for (const auto& r : results) CHECK(sidecar_budget_mb(r) == doctest::Approx(300));

  // Room for one frame with its headroom, not for two: one at a time, with all threads.
  const std::uint64_t estimate = plan.frame_estimate_bytes;
  options.memory_limit_bytes = estimate * 3 / 2;
  std::size_t planned = 0;
  options.on_plan = [&](const batch::BatchPlan& p) {
    ++planned;
    CHECK(p.concurrent_frames == 1);
  };
  results = batch::run_batch(io::find_frames(dir), own, options, ctx, {}, &plan);
  CHECK(planned == 1);
  CAPTURE(estimate);
  CAPTURE(plan.frame_estimate_bytes);
  CHECK(plan.memory_limit_bytes == estimate * 3 / 2);
  CHECK(plan.concurrent_frames == 1);
  CHECK(plan.threads_per_frame == 4);
  for (const auto& r : results) {
    CAPTURE(r.message);
    REQUIRE(r.status == batch::FrameResult::Status::done);
    CHECK(r.peak_kind == alone_kind());  // one at a time: each measured exactly
  }

  // Without memory_budget_mb in the configuration, a frame that runs alone gets the whole limit.
  options.memory_limit_bytes = std::uint64_t{1} << 30;
  options.on_plan = {};
  results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx, {}, &plan);
  CHECK_FALSE(plan.config_sets_budget);
  CHECK(sidecar_budget_mb(results[0]) == doctest::Approx(1024));
  for (std::size_t i = 1; i < results.size(); ++i)
    CHECK(sidecar_budget_mb(results[i]) == doctest::Approx(1024.0 / plan.concurrent_frames));
}

TEST_CASE("batch: each frame reports its own peak, not the process's running maximum") {
  if (!platform::reset_peak_rss()) {
    MESSAGE("this system cannot reset the RSS high-water mark: frames report their accounted peak");
    return;
  }
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
  // The sanitizer's quarantine keeps freed memory resident: a small frame after a large one then
  // touches the large one's pages again, so RSS says nothing of the frame itself.
  MESSAGE("sanitizer build: resident memory is the sanitizer's, not the frames'");
  return;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
  MESSAGE("sanitizer build: resident memory is the sanitizer's, not the frames'");
  return;
#endif
#endif
  // A large frame first, then small ones, one at a time (threads = 1): the old `peak RAM`, the
  // process's running maximum (stats.peak_rss_bytes), stays at the large frame's peak for every
  // later frame; each frame's own peak (peak_bytes, PeakKind::rss) does not.
  const fs::path dir = test::scratch_dir("batch_own_peak");
  io::write_particles(test::jittered_sphere(2.4f, 0.025f, {0, 0, 0}, 0.1f, 3), dir / "ParticleData_Fluid_1.bgeo");
  const ParticleSet small = test::jittered_sphere(0.3f, 0.025f, {0, 0, 0}, 0.1f, 5);
  for (int f = 2; f <= 5; ++f) io::write_particles(small, dir / ("ParticleData_Fluid_" + std::to_string(f) + ".bgeo"));
  Context ctx;
  batch::BatchOptions options;
  options.threads = 1;
  batch::BatchPlan plan;
  // Between frames, the heap that malloc keeps for reuse is given back, so that the next frame's
  // high-water mark (which starts at the resident memory) shows what that frame itself touched.
  auto trim = [](const batch::FrameResult&, std::size_t, std::size_t) {
#if defined(__GLIBC__)
    malloc_trim(0);
#endif
  };
  const auto results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx, trim, &plan);
  REQUIRE(results.size() == 5);
  for (const auto& r : results) {
    CAPTURE(r.number);
    REQUIRE(r.status == batch::FrameResult::Status::done);
    CHECK(r.peak_kind == alone_kind());
    CHECK(r.peak_bytes > 0);
    CHECK(r.stats.peak_rss_bytes >= r.peak_bytes);      // the process's peak covers each frame's
    CHECK(plan.process_peak_rss_bytes >= r.peak_bytes);  // and so does the batch's
    CHECK(r.accounted_bytes >= r.stats.working_peak_bytes);
  }
  const std::uint64_t large = results[0].peak_bytes;
  CHECK(results[0].accounted_bytes > 32 * MB);  // a sphere of 2.4 m at r = 0.025: ~40 MB accounted
  for (std::size_t i = 1; i < results.size(); ++i) {
    CAPTURE(results[i].number);
    CAPTURE(large);
    CAPTURE(results[i].peak_bytes);
    CHECK(results[i].stats.peak_rss_bytes >= large);    // the old figure: the large frame's, again
    CHECK(results[i].peak_bytes * 2 < large);           // the frame's own: smaller by far
    CHECK(results[i].accounted_bytes < results[0].accounted_bytes);
  }
}

TEST_CASE("batch: ten equal frames have equal own peaks, one at a time and concurrently") {
  const fs::path dir = make_equal_frames("batch_equal_peaks", 10, 0.6f);
  Context ctx;
  auto check_equal = [](const std::vector<batch::FrameResult>& results, std::size_t from, double factor) {
    std::uint64_t lo = ~std::uint64_t{0}, hi = 0;
    for (std::size_t i = from; i < results.size(); ++i) {
      lo = std::min(lo, results[i].peak_bytes);
      hi = std::max(hi, results[i].peak_bytes);
    }
    CAPTURE(lo);
    CAPTURE(hi);
    CHECK(lo > 0);
    CHECK(static_cast<double>(hi) <= factor * static_cast<double>(lo));
    // Not a running maximum climbing to the end: the last frame's peak is no larger than the first's, give or take.
    CHECK(static_cast<double>(results.back().peak_bytes) <= factor * static_cast<double>(results[from].peak_bytes));
  };
  SUBCASE("one at a time: the process's high-water mark of each frame") {
    batch::BatchOptions options;
    options.threads = 1;
    options.force = true;
    batch::BatchPlan plan;
    const auto results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx, {}, &plan);
    CHECK(plan.concurrent_frames == 1);
    for (const auto& r : results) {
      REQUIRE(r.status == batch::FrameResult::Status::done);
      CHECK(r.peak_kind == alone_kind());
    }
    check_equal(results, 0, 1.5);
  }
  SUBCASE("two at a time: the accounted peak of each frame") {
    batch::BatchOptions options;
    options.threads = 2;
    options.force = true;
    options.memory_limit_bytes = std::uint64_t{64} << 30;
    batch::BatchPlan plan;
    const auto results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx, {}, &plan);
    CHECK(plan.concurrent_frames == 2);
    CHECK(results[0].peak_kind == alone_kind());
    for (std::size_t i = 1; i < results.size(); ++i) {
      REQUIRE(results[i].status == batch::FrameResult::Status::done);
      CHECK(results[i].peak_kind == batch::PeakKind::accounted);
      CHECK(results[i].peak_bytes == results[i].accounted_bytes);
      CHECK(results[i].peak_bytes > results[i].stats.working_peak_bytes);  // + particles + mesh
    }
    check_equal(results, 1, 1.25);
  }
}

TEST_CASE("batch: the sidecars, the summary JSON and CSV carry each frame's own peak and its kind") {
  const fs::path dir = make_sequence("batch_peak_columns", 3);
  Context ctx;
  batch::BatchOptions options;
  options.threads = 1;
  batch::BatchPlan plan;
  auto results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx, {}, &plan);
  for (const auto& r : results) REQUIRE(r.status == batch::FrameResult::Status::done);
  {
    std::ifstream in(batch::sidecar_path_for(results[1].mesh));
    const json metrics = json::parse(in).at("metrics");
    CHECK(metrics.at("peak_bytes") == results[1].peak_bytes);
    CHECK(metrics.at("peak_kind") == alone_kind_name());
    CHECK(metrics.at("accounted_peak_bytes") == results[1].accounted_bytes);
    CHECK(metrics.at("working_peak_bytes") == results[1].stats.working_peak_bytes);
    CHECK(metrics.contains("peak_rss_bytes"));
  }
  const batch::FrameResult back = batch::read_sidecar(batch::sidecar_path_for(results[1].mesh));
  CHECK(back.peak_bytes == results[1].peak_bytes);
  CHECK(back.peak_kind == alone_kind());
  CHECK(back.accounted_bytes == results[1].accounted_bytes);

  json extra = {{"plan", batch::plan_json(plan)}, {"process_peak_rss_bytes", plan.process_peak_rss_bytes}};
  batch::write_summary(results, dir / "summary", extra);
  std::ifstream in(dir / "summary.json");
  const json summary = json::parse(in);
  REQUIRE(summary.at("frames").size() == 3);
  for (const auto& row : summary.at("frames")) {
    CHECK(row.at("peak_bytes").get<std::uint64_t>() > 0);
    CHECK(row.at("peak_kind") == alone_kind_name());
  }
  for (const char* key : {"threads", "concurrent_frames", "threads_per_frame", "memory_limit_bytes",
                          "frame_estimate_bytes", "estimate_source", "frame_budget_bytes"}) {
    CAPTURE(key);
    CHECK(summary.at("plan").contains(key));
  }
  CHECK(summary.at("process_peak_rss_bytes").get<std::uint64_t>() >= results[1].peak_bytes);

  std::ifstream csv(dir / "summary.csv");
  std::string header, row;
  std::getline(csv, header);
  CHECK(header ==
        "frame,status,particles,vertices,triangles,seconds,peak_bytes,peak_kind,working_peak_bytes,input,output,message");
  std::getline(csv, row);
  std::vector<std::string> cells;
  std::stringstream cells_in(row);
  for (std::string cell; std::getline(cells_in, cell, ',');) cells.push_back(cell);
  REQUIRE(cells.size() >= 9);
  CHECK(cells[6] == std::to_string(results[0].peak_bytes));
  CHECK(cells[7] == alone_kind_name());
  CHECK(cells[8] == std::to_string(results[0].stats.working_peak_bytes));

  // A sidecar from before per-frame peaks: its process peak, marked as such, when the frame is skipped.
  const fs::path side = batch::sidecar_path_for(results[2].mesh);
  json old;
  {
    std::ifstream old_in(side);
    old = json::parse(old_in);
  }
  for (const char* key : {"peak_bytes", "peak_kind", "accounted_peak_bytes", "working_peak_bytes"})
    old["metrics"].erase(key);
  old["metrics"]["peak_rss_bytes"] = 123 * MB;
  std::ofstream(side) << old.dump(2);
  options.force = false;
  results = batch::run_batch(io::find_frames(dir), small_config(), options, ctx);
  CHECK(results[2].status == batch::FrameResult::Status::skipped);
  CHECK(results[2].peak_kind == batch::PeakKind::process);
  CHECK(results[2].peak_bytes == 123 * MB);
  CHECK(results[1].peak_kind == alone_kind());
}
