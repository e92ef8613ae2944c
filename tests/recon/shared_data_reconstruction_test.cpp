// Real simulator output: splashsurf's own test expectations and the damsmall sequence.
#include <doctest/doctest.h>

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
