// Real simulator output: splashsurf's own test expectations and the damsmall sequence.
#include <doctest/doctest.h>

#include <random>
#include <string>
#include <vector>

#include "helpers/test_data.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/io/frame_sequence.hpp"
#include "surfrec/io/particle_io.hpp"
#include "surfrec/recon/reconstruct.hpp"

using namespace surfrec;
using nlohmann::json;

namespace {
recon::Reconstruction reconstruct(const std::filesystem::path& file, double r, double c) {
  json cfg = config::default_config();
  cfg["particle_radius"] = r;
  cfg["smoothing_length"] = 2.0;
  cfg["cube_size"] = c;
  cfg["iso_value"] = 0.6;
  const auto settings = config::build_settings(cfg);
  return recon::reconstruct_surface(io::read_particles(file), settings.pipeline);
}
}  // namespace

TEST_CASE("splashsurf datasets land in splashsurf's expected triangle ranges, closed and manifold") {
  const auto data = test::require_shared_data("splashsurf reconstructions");
  if (!data) return;
  struct Case {
    const char* file;
    double c;
    std::size_t min_triangles, max_triangles;
  };
  const Case cases[] = {
      {"bunny_frame_14_7705_particles.vtk", 0.75, 60000, 80000},
      {"bunny_frame_14_7705_particles.vtk", 1.0, 35000, 40000},
      {"pentagonal_hexecontahedron_32286_particles.bgeo", 0.75, 550000, 650000},
      {"hilbert_46843_particles.bgeo", 0.75, 360000, 400000},
      {"hilbert2_7954_particles.vtk", 1.1, 90000, 100000},
      {"octocat_32614_particles.bgeo", 0.75, 140000, 180000},
      {"sailors_knot_19539_particles.vtk", 1.1, 40000, 70000},
  };
  for (const Case& k : cases) {
    CAPTURE(k.file);
    CAPTURE(k.c);
    const auto rec = reconstruct(*data / "splashsurf" / k.file, 0.025, k.c);
    const MeshTopology topo = analyze_topology(rec.mesh);
    MESSAGE(k.file << " c=" << k.c << ": " << rec.mesh.vertex_count() << " vertices, " << rec.mesh.triangle_count()
                   << " triangles, " << topo.components << " components, " << rec.stats.seconds << " s");
    CHECK(rec.mesh.triangle_count() >= k.min_triangles);
    CHECK(rec.mesh.triangle_count() <= k.max_triangles);
    CHECK(topo.closed_manifold());
  }
  // The bunny at c = 1.0 also has splashsurf's vertex range.
  const auto bunny = reconstruct(*data / "splashsurf/bunny_frame_14_7705_particles.vtk", 0.025, 1.0);
  CHECK(bunny.mesh.vertex_count() >= 15000);
  CHECK(bunny.mesh.vertex_count() <= 20000);
}

TEST_CASE("damsmall: all 20 frames reconstruct closed and manifold; frame 12 matches the reference mesh counts") {
  const auto data = test::require_shared_data("damsmall reconstructions");
  if (!data) return;
  const auto frames = io::find_frames(*data / "sph/damsmall/bgeo");
  REQUIRE(frames.size() == 20);
  for (const auto& f : frames) {
    CAPTURE(f.path);
    const auto rec = reconstruct(f.path, 0.016, 1.0);
    const MeshTopology topo = analyze_topology(rec.mesh);
    CHECK(topo.closed_manifold());
    CHECK(signed_volume(rec.mesh) > 0);
    if (f.number == 12) {
      // splashsurf 0.14 and VTK's SPH interpolator + Flying Edges give exactly these counts.
      CHECK(rec.mesh.vertex_count() == 86912);
      CHECK(rec.mesh.triangle_count() == 173036);
      CHECK(topo.components == 203);
    }
  }
}

namespace {
recon::Reconstruction reconstruct_particles(const ParticleSet& particles, double r, double c, json level_set_params) {
  json cfg = config::default_config();
  cfg["particle_radius"] = r;
  cfg["smoothing_length"] = 2.0;
  cfg["cube_size"] = c;
  cfg["iso_value"] = 0.6;
  cfg["level_set"] = {{"type", "sph"}, {"params", std::move(level_set_params)}};
  return recon::reconstruct_surface(particles, config::build_settings(cfg).pipeline);
}

// A box of nx·ny·nz particles (jittered lattice, spacing 2r) and, with `dam`, a thin sheet and spray
// beside it: the generated pools and dams of the benchmarks, small.
ParticleSet generated(int nx, int ny, int nz, float r, bool dam, unsigned seed) {
  ParticleSet set;
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(-0.1f * r, 0.1f * r);
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        set.positions.push_back({(2 * i + 1) * r + u(rng), (2 * j + 1) * r + u(rng), (2 * k + 1) * r + u(rng)});
  if (dam) {
    for (int k = 0; k < 10; ++k)
      for (int i = 0; i < 10; ++i) set.positions.push_back({(2 * nx + 8 + 2 * i) * r, 3 * r, (2 * k + 1) * r});
    std::uniform_real_distribution<float> spray(0, 60 * r);
    for (int s = 0; s < 50; ++s) set.positions.push_back({(2 * nx + 40) * r + spray(rng), 30 * r + spray(rng), spray(rng)});
  }
  return set;
}
}  // namespace

TEST_CASE("streamed reconstruction: the same mesh with blocks proven inside skipped or all evaluated, and as "
          "the reference path (densities from the neighbour search, every block evaluated) gives") {
  struct Case {
    std::string name;
    ParticleSet particles;
    double r, c;
  };
  std::vector<Case> cases;
  cases.push_back({"pool 60x20x60", generated(60, 20, 60, 0.01f, false, 1), 0.01, 1.0});
  cases.push_back({"pool 40x40x40 at c = 0.5", generated(40, 40, 40, 0.01f, false, 2), 0.01, 0.5});
  cases.push_back({"dam with sheet and spray", generated(30, 60, 30, 0.01f, true, 3), 0.01, 1.0});
  if (const auto data = test::shared_data()) {
    const std::pair<const char*, double> files[] = {
        {"splashsurf/bunny_frame_14_7705_particles.vtk", 1.0}, {"splashsurf/hilbert_46843_particles.bgeo", 0.75},
        {"splashsurf/octocat_32614_particles.bgeo", 0.75},     {"splashsurf/dam_break_frame_23_24389_particles.bgeo", 0.3},
        {"splashsurf/double_dam_break_frame_26_4732_particles.vtk", 0.3}};
    for (const auto& [file, c] : files) cases.push_back({file, io::read_particles(*data / file), 0.025, c});
    cases.push_back({"damsmall frame 12", io::read_particles(*data / "sph/damsmall/bgeo/ParticleData_Fluid_12.bgeo"), 0.016, 1.0});
  } else {
    test::require_shared_data("the shared datasets of the streamed-reconstruction check");
  }
  for (const Case& k : cases) {
    CAPTURE(k.name);
    const auto fast = reconstruct_particles(k.particles, k.r, k.c, {{"skip_interior", true}});
    const auto full = reconstruct_particles(k.particles, k.r, k.c, {{"skip_interior", false}});
    const auto reference = reconstruct_particles(k.particles, k.r, k.c, {{"skip_interior", false}, {"densities", "neighbor_search"}});
    MESSAGE(k.name << ": " << fast.mesh.vertex_count() << " vertices; " << fast.stats.proven_inside_blocks << " of "
                   << fast.stats.field_blocks << " blocks proven inside, " << fast.stats.grid_blocks << " evaluated (all: "
                   << full.stats.grid_blocks << ")");
    // Skipping changes nothing, bit for bit.
    CHECK(fast.mesh.vertices == full.mesh.vertices);
    CHECK(fast.mesh.normals == full.mesh.normals);
    CHECK(fast.mesh.triangles == full.mesh.triangles);
    CHECK(fast.stats.grid_blocks <= full.stats.grid_blocks);
    // Densities over the level set's own cells: the same mesh as from the neighbour lists.
    REQUIRE(fast.mesh.vertex_count() == reference.mesh.vertex_count());
    CHECK(fast.mesh.triangle_count() == reference.mesh.triangle_count());
    float worst = 0;
    for (std::size_t i = 0; i < fast.mesh.vertices.size(); ++i)
      worst = std::max(worst, norm(fast.mesh.vertices[i] - reference.mesh.vertices[i]));
    CHECK(worst <= 1e-6f);
    CHECK(analyze_topology(fast.mesh).closed_manifold());
  }
}
