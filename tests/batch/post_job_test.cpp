// `surfrec post` in the library: post-processing meshes on disk gives what reconstructing with the
// same steps gives; bad files, reruns, and steps that need the frame's particles.
#include <doctest/doctest.h>

#include <fstream>

#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/batch/batch_runner.hpp"
#include "surfrec/batch/post_job.hpp"
#include "surfrec/components.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

using namespace surfrec;
namespace fs = std::filesystem;
using nlohmann::json;
using Status = batch::FrameResult::Status;

namespace {

const json laplacian_decimate = json::parse(R"([{"type": "laplacian", "params": {"iterations": 5}},
                                                 {"type": "decimate"}])");

json config_with(const json& steps) {
  register_optional_components();
  json cfg = config::default_config();
  cfg["particle_radius"] = 0.025;
  cfg["cube_size"] = 0.75;
  cfg["postprocess"] = steps;
  return cfg;
}

// Frames 1..n of a jittered sphere moving along x, with a velocity attribute.
fs::path make_frames(const std::string& name, int n) {
  const fs::path dir = test::scratch_dir(name);
  for (int f = 1; f <= n; ++f) {
    ParticleSet p = test::jittered_sphere(0.15f, 0.025f, {0.01f * f, 0, 0}, 0.1f, static_cast<unsigned>(f));
    Attribute velocity{"velocity", ScalarType::Float32, 3, {}, {}};
    for (const Vec3f& x : p.positions) velocity.floats.insert(velocity.floats.end(), {x.y, -x.x, 0.5f * x.z});
    p.attributes.push_back(std::move(velocity));
    io::write_particles(p, dir / ("ParticleData_Fluid_" + std::to_string(f) + ".bgeo"));
  }
  return dir;
}

std::vector<batch::FrameResult> reconstruct(const fs::path& frames, const json& config, const fs::path& out) {
  batch::BatchOptions options;
  options.output_dir = out;
  options.threads = 2;
  Context ctx;
  return batch::run_batch(io::find_frames(frames), config, options, ctx);
}

std::vector<batch::FrameResult> post_meshes(const std::vector<batch::PostJob>& jobs, const json& config, bool force = false) {
  batch::PostOptions options;
  options.threads = 2;
  options.force = force;
  Context ctx;
  return batch::run_post(jobs, config, options, ctx);
}

// The jobs of the raw meshes in `raw` for `config`, written to `out`.
std::vector<batch::PostJob> jobs_for(const fs::path& raw, const json& config, const fs::path& out,
                                     const fs::path& particles = {}) {
  const config::Settings settings = config::build_settings(config);
  const io::FrameSequence seq = batch::find_mesh_sequence(raw, "", batch::raw_mesh_hash(settings.effective));
  return batch::post_jobs_for(seq.frames, out, config, particles);
}

void check_same_mesh(const fs::path& a, const fs::path& b, float tolerance = 0) {
  const TriangleMesh x = io::read_mesh(a), y = io::read_mesh(b);
  REQUIRE(x.vertex_count() == y.vertex_count());
  REQUIRE(x.triangle_count() == y.triangle_count());
  CHECK(x.vertex_count() > 100);
  CHECK(x.triangles == y.triangles);
  float worst = 0;
  for (std::size_t v = 0; v < x.vertices.size(); ++v) worst = std::max(worst, norm(x.vertices[v] - y.vertices[v]));
  CHECK(worst <= tolerance);
}

std::size_t count_files(const fs::path& dir, const std::string& part) {
  std::size_t n = 0;
  for (const auto& e : fs::directory_iterator(dir))
    n += io::display(e.path().filename()).find(part) != std::string::npos;
  return n;
}

}  // namespace

TEST_CASE("post: laplacian + decimate on a folder of raw meshes equals reconstructing with those steps") {
  const fs::path frames = make_frames("post_equal", 3), raw = frames / "raw", out = frames / "post", ref = frames / "ref";
  for (const auto& r : reconstruct(frames, config_with(json::array()), raw)) REQUIRE(r.status == Status::done);
  const json cfg = config_with(laplacian_decimate);
  const auto jobs = jobs_for(raw, cfg, out);
  REQUIRE(jobs.size() == 3);
  const auto posted = post_meshes(jobs, cfg);
  const auto reference = reconstruct(frames, cfg, ref);
  for (std::size_t i = 0; i < 3; ++i) {
    INFO("frame " << jobs[i].number);
    REQUIRE(posted[i].status == Status::done);
    CHECK(posted[i].mesh.filename().string().find("_post_" + batch::post_config_hash(config::build_settings(cfg).effective)) !=
          std::string::npos);
    CHECK(posted[i].stats.triangles == reference[i].stats.triangles);
    CHECK(posted[i].stats.particles == 0);  // uniform smoothing and decimation read no particles
    check_same_mesh(posted[i].mesh, reference[i].mesh);
    const json sidecar = json::parse(std::ifstream(batch::sidecar_path_for(posted[i].mesh)));
    CHECK(sidecar["kind"] == "post");
    CHECK(sidecar["post_steps"].size() == 2);
    CHECK(sidecar["metrics"]["input_triangles"].get<std::size_t>() > sidecar["metrics"]["triangles"].get<std::size_t>());
    CHECK(sidecar["particles"].is_null());
  }
  // Post outputs are neither particle frames nor meshes to post-process.
  CHECK_THROWS_AS(io::find_frame_sequence(out), IoError);
  CHECK_THROWS_AS(batch::find_mesh_sequence(out), IoError);
}

TEST_CASE("post: a corrupt mesh in the folder is reported while the others finish; nothing half-written") {
  const fs::path frames = make_frames("post_corrupt", 3), raw = frames / "raw", out = frames / "post";
  reconstruct(frames, config_with(json::array()), raw);
  const json cfg = config_with(laplacian_decimate);
  const std::string raw_hash = batch::raw_mesh_hash(config::build_settings(cfg).effective);
  std::ofstream(raw / ("ParticleData_Fluid_4_surface_" + raw_hash + ".vtk")) << "# vtk DataFile Version 3.0\nbroken\n";
  const auto jobs = jobs_for(raw, cfg, out);
  REQUIRE(jobs.size() == 4);
  const auto results = post_meshes(jobs, cfg);
  for (std::size_t i = 0; i < 3; ++i) CHECK(results[i].status == Status::done);
  CHECK(results[3].status == Status::failed);
  CHECK(results[3].message.find("ParticleData_Fluid_4_surface_") != std::string::npos);
  CHECK_FALSE(fs::exists(jobs[3].output));
  CHECK_FALSE(fs::exists(batch::sidecar_path_for(jobs[3].output)));
  CHECK(count_files(out, ".tmp-") == 0);
  CHECK(count_files(out, "_post_") == 6);  // three meshes, three sidecars
}

TEST_CASE("post: a rerun skips current outputs; a changed input or --force redoes them") {
  const fs::path frames = make_frames("post_resume", 2), raw = frames / "raw";
  reconstruct(frames, config_with(json::array()), raw);
  const json cfg = config_with(laplacian_decimate);
  const auto jobs = jobs_for(raw, cfg, "");  // next to the inputs
  for (const auto& r : post_meshes(jobs, cfg)) REQUIRE(r.status == Status::done);
  CHECK(jobs_for(raw, cfg, "").size() == 2);  // the outputs beside the inputs are not inputs
  const auto again = post_meshes(jobs, cfg);
  for (const auto& r : again) CHECK(r.status == Status::skipped);
  CHECK(again[0].stats.triangles > 0);  // from the sidecar

  const TriangleMesh mesh = io::read_mesh(jobs[1].mesh);
  io::write_mesh(mesh, jobs[1].mesh, {false});  // the same mesh as ASCII: another file
  const auto changed = post_meshes(jobs, cfg);
  CHECK(changed[0].status == Status::skipped);
  CHECK(changed[1].status == Status::done);
  for (const auto& r : post_meshes(jobs, cfg, true)) CHECK(r.status == Status::done);

  json other = cfg;
  other["postprocess"][1]["params"] = {{"ratio", 0.5}};
  const auto other_jobs = jobs_for(raw, other, "");
  CHECK(other_jobs[0].output != jobs[0].output);  // another post hash, another file
  for (const auto& r : post_meshes(other_jobs, other)) CHECK(r.status == Status::done);
}

TEST_CASE("post: neighbour-count weighting takes the particles from the sidecar or --particles, or says what is missing") {
  const fs::path frames = make_frames("post_particles", 2), raw = frames / "raw", ref = frames / "ref";
  reconstruct(frames, config_with(json::array()), raw);
  const json steps = json::parse(R"([{"type": "laplacian", "params": {"iterations": 5, "weighting": "neighbor_count"}},
                                     {"type": "decimate"}])");
  const json cfg = config_with(steps);
  const auto settings = config::build_settings(cfg);
  REQUIRE(batch::steps_needing_particles(settings) == std::vector<std::string>{"laplacian (postprocess step 1)"});

  // From each raw mesh's sidecar, which records its particle file.
  const auto jobs = jobs_for(raw, cfg, frames / "post");
  const auto results = post_meshes(jobs, cfg);
  const auto reference = reconstruct(frames, cfg, ref);
  for (std::size_t i = 0; i < 2; ++i) {
    REQUIRE(results[i].status == Status::done);
    CHECK(results[i].stats.particles == reference[i].stats.particles);
    check_same_mesh(results[i].mesh, reference[i].mesh);
    const json sidecar = json::parse(std::ifstream(batch::sidecar_path_for(results[i].mesh)));
    CHECK(sidecar["particles"]["path"] == io::display(fs::absolute(frames / ("ParticleData_Fluid_" + std::to_string(i + 1) + ".bgeo"))));
  }

  // A mesh without its sidecar: a clear error; with the particle folder given: done.
  const fs::path bare = test::scratch_dir("post_particles_bare");
  fs::copy_file(jobs[0].mesh, bare / jobs[0].mesh.filename());
  const auto missing = post_meshes(jobs_for(bare, cfg, ""), cfg);
  REQUIRE(missing[0].status == Status::failed);
  CHECK(missing[0].message.find("laplacian (postprocess step 1) needs the particles of frame 1") != std::string::npos);
  CHECK(missing[0].message.find("no sidecar") != std::string::npos);
  CHECK(missing[0].message.find("--particles") != std::string::npos);
  const auto given = post_meshes(jobs_for(bare, cfg, "", frames), cfg);
  REQUIRE(given[0].status == Status::done);
  check_same_mesh(given[0].mesh, reference[0].mesh);

  // The particle folder lacks the frame: said so.
  const fs::path empty_frames = test::scratch_dir("post_particles_other");
  io::write_particles(test::jittered_sphere(0.1f, 0.025f), empty_frames / "ParticleData_Fluid_7.bgeo");
  const auto no_frame = post_meshes(jobs_for(bare, cfg, "", empty_frames), cfg, true);
  REQUIRE(no_frame[0].status == Status::failed);
  CHECK(no_frame[0].message.find("has no frame 1") != std::string::npos);
}

TEST_CASE("post: feature weighting and attribute transfer recompute the densities from the particles") {
  const fs::path frames = make_frames("post_densities", 1), raw = frames / "raw", ref = frames / "ref";
  reconstruct(frames, config_with(json::array()), raw);
  const json cfg = config_with(json::parse(R"([{"type": "laplacian", "params": {"iterations": 5, "weighting": "feature"}},
                                               {"type": "transfer_attributes"}])"));
  const auto results = post_meshes(jobs_for(raw, cfg, frames / "post"), cfg);
  REQUIRE(results[0].status == Status::done);
  bool densities = false;
  for (const auto& s : results[0].stats.stages) densities = densities || s.name == "densities";
  CHECK(densities);
  const auto reference = reconstruct(frames, cfg, ref);
  // The densities are the same sums as the reconstruction's, in another order: equal to float rounding.
  check_same_mesh(results[0].mesh, reference[0].mesh, 1e-5f);
  const TriangleMesh a = io::read_mesh(results[0].mesh), b = io::read_mesh(reference[0].mesh);
  const Attribute* va = a.attribute("velocity");
  const Attribute* vb = b.attribute("velocity");
  REQUIRE(va);
  REQUIRE(vb);
  REQUIRE(va->floats.size() == vb->floats.size());
  float worst = 0;
  for (std::size_t k = 0; k < va->floats.size(); ++k) worst = std::max(worst, std::abs(va->floats[k] - vb->floats[k]));
  CHECK(worst < 1e-4f);
}

TEST_CASE("post: a value the steps read that differs from the mesh's own is a warning") {
  const fs::path frames = make_frames("post_mismatch", 1), raw = frames / "raw";
  reconstruct(frames, config_with(json::array()), raw);
  json cfg = config_with(laplacian_decimate);
  const auto same = post_meshes(jobs_for(raw, cfg, frames / "same"), cfg);
  REQUIRE(same[0].status == Status::done);
  CHECK(same[0].stats.warnings.empty());
  cfg["cube_size"] = 1.0;  // the raw meshes were made at 0.75: still the only surfrec meshes there
  const auto other = post_meshes(jobs_for(raw, cfg, frames / "other"), cfg);
  REQUIRE(other[0].status == Status::done);
  REQUIRE(other[0].stats.warnings.size() == 1);
  CHECK(other[0].stats.warnings[0] == "the mesh was made with cube_size 0.75, the steps use 1.0 (the configuration's)");
}

TEST_CASE("post: which meshes a folder holds") {
  const fs::path dir = test::scratch_dir("post_mesh_names");
  const TriangleMesh mesh = test::octahedron();
  for (int f : {1, 2, 3}) io::write_mesh(mesh, dir / ("fluid_" + std::to_string(f) + "_surface_0000abcd.vtk"));
  for (int f : {1, 2}) io::write_mesh(mesh, dir / ("fluid_" + std::to_string(f) + "_surface_1111ef00.ply"));
  io::write_mesh(mesh, dir / "fluid_1_surface_0000abcd_post_12345678.vtk");
  std::ofstream(dir / "notes_3.txt") << "x";
  // The configuration's raw meshes first.
  const io::FrameSequence preferred = batch::find_mesh_sequence(dir, "", "1111ef00");
  CHECK(preferred.pattern == "fluid_{}_surface_1111ef00.ply");
  CHECK(preferred.frames.size() == 2);
  CHECK(preferred.other_patterns.size() == 1);
  // Two configurations and neither is the one asked for: the user chooses.
  CHECK_THROWS_WITH_AS(batch::find_mesh_sequence(dir, "", "99999999"), doctest::Contains("--pattern"), IoError);
  CHECK(batch::find_mesh_sequence(dir, "fluid_{}_surface_0000abcd.vtk").frames.size() == 3);
  // Other tools' numbered meshes, when there are no surfrec meshes.
  const fs::path foreign = test::scratch_dir("post_mesh_names_foreign");
  for (int f : {1, 2}) io::write_mesh(mesh, foreign / ("surface" + std::to_string(f) + ".obj"));
  CHECK(batch::find_mesh_sequence(foreign).pattern == "surface{}.obj");
  CHECK_THROWS_AS(batch::find_mesh_sequence(test::scratch_dir("post_mesh_names_empty")), IoError);
  CHECK(batch::post_path_for("a/b_3_surface_0000abcd.vtk", "", "12345678", "ply") ==
        fs::path("a/b_3_surface_0000abcd_post_12345678.ply"));
}
