// The .vdb output: written through the frame pipeline, read back with OpenVDB itself.
#include <doctest/doctest.h>

#include <cmath>
#include <filesystem>

#include <openvdb/openvdb.h>
#include <openvdb/tools/Interpolation.h>

#include "helpers/synthetic.hpp"
#include "helpers/test_data.hpp"
#include "surfrec/components.hpp"
#include "surfrec/config/config.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/volume_io.hpp"
#include "surfrec/recon/reconstructor.hpp"
#include "surfrec/vdb/vdb_format.hpp"

using nlohmann::json;
using namespace surfrec;
namespace fs = std::filesystem;

namespace {

constexpr float radius = 0.025f;
constexpr float cube = 0.5f * radius;

json vdb_config() {
  register_optional_components();
  json cfg = config::default_config();
  cfg["particle_radius"] = radius;
  cfg["cube_size"] = 0.5;
  cfg["output"]["format"] = "vdb";
  return cfg;
}

openvdb::FloatGrid::Ptr read_grid(const fs::path& path, const std::string& name) {
  openvdb::initialize();
  openvdb::io::File file(path.string());
  file.open();
  openvdb::GridBase::Ptr base = file.readGrid(name);
  file.close();
  openvdb::FloatGrid::Ptr grid = openvdb::gridPtrCast<openvdb::FloatGrid>(base);
  REQUIRE(grid);
  return grid;
}

struct WrittenSphere {
  recon::Reconstruction reconstruction;
  fs::path path;
};

// A jittered sphere of radius 0.2 around (0.05, 0, 0), reconstructed at c = 0.5 r and written as .vdb.
const WrittenSphere& written_sphere() {
  static const WrittenSphere sphere = [] {
    recon::Reconstructor reconstructor(vdb_config());
    WrittenSphere s;
    s.reconstruction = reconstructor.reconstruct(test::jittered_sphere(0.2f, radius, {0.05f, 0, 0}));
    s.path = test::scratch_dir("vdb_format") / "sphere.vdb";
    const auto& r = s.reconstruction;
    io::write_volume({.phi = r.level_set.get(), .iso_value = 0.6f, .surface = &r.mesh}, s.path);
    return s;
  }();
  return sphere;
}

}  // namespace

TEST_CASE("vdb: output.format vdb keeps the level set; other formats do not") {
  const auto& r = written_sphere().reconstruction;
  REQUIRE(r.level_set);
  CHECK(r.level_set->cube_size() == doctest::Approx(cube));
  // Every reached block that holds more than the background, the proven ones included.
  CHECK(r.level_set->stored_blocks().size() <= r.stats.field_blocks);
  // The interior is held too (where the extraction may have proven blocks inside without evaluating them).
  CHECK(r.level_set->value(static_cast<int>(std::lround(0.05f / cube)), 0, 0) > 0.2f);
  CHECK(r.level_set->stored_blocks().size() > 100);
  json plain = vdb_config();
  plain["output"]["format"] = "ply";
  recon::Reconstructor reconstructor(plain);
  CHECK_FALSE(reconstructor.reconstruct(test::jittered_sphere(0.1f, radius)).level_set);
  CHECK(io::is_volume_path("a/b.VDB"));
  CHECK_FALSE(io::is_volume_path("a/b.vtk"));
}

TEST_CASE("vdb: blocks proven inside are evaluated for the volume, as with the proof off") {
  json cfg = vdb_config();
  cfg["cube_size"] = 1.0;
  ParticleSet cube_of_particles;  // 36³ particles: deep enough for blocks to be proven inside
  for (int k = 0; k < 36; ++k)
    for (int j = 0; j < 36; ++j)
      for (int i = 0; i < 36; ++i) cube_of_particles.positions.push_back(Vec3f{float(i), float(j), float(k)} * (2 * radius));
  const auto proven = recon::Reconstructor(cfg).reconstruct(cube_of_particles);
  cfg["level_set"] = {{"type", "sph"}, {"params", {{"skip_interior", false}}}};
  const auto full = recon::Reconstructor(cfg).reconstruct(cube_of_particles);
  REQUIRE(proven.stats.proven_inside_blocks > 0);
  CHECK(full.stats.proven_inside_blocks == 0);
  const auto& a = proven.level_set->stored_blocks();
  const auto& b = *full.level_set;
  REQUIRE(a.size() == b.stored_blocks().size());
  std::size_t different = 0;
  for (const auto& block : a) {
    const auto* other = b.find_block(block.coord);
    REQUIRE(other);
    for (std::size_t n = 0; n < block.values.size(); ++n) different += block.values[n] != other->values[n];
  }
  CHECK(different == 0);
}

TEST_CASE("vdb: three grids on one transform whose voxels are the lattice points") {
  const fs::path& path = written_sphere().path;
  const char* names[] = {"surface", "phi", "density"};
  const openvdb::GridClass classes[] = {openvdb::GRID_LEVEL_SET, openvdb::GRID_UNKNOWN, openvdb::GRID_FOG_VOLUME};
  for (int g = 0; g < 3; ++g) {
    CAPTURE(names[g]);
    const auto grid = read_grid(path, names[g]);
    CHECK(grid->getGridClass() == classes[g]);
    CHECK(grid->voxelSize()[0] == doctest::Approx(cube));
    CHECK(grid->voxelSize()[2] == doctest::Approx(cube));
    const openvdb::Vec3d world = grid->indexToWorld(openvdb::Coord(3, -2, 7));
    CHECK(world[0] == doctest::Approx(3 * cube));
    CHECK(world[1] == doctest::Approx(-2 * cube));
    CHECK(world[2] == doctest::Approx(7 * cube));
    CHECK(grid->metaValue<float>("surfrec_iso_value") == doctest::Approx(0.6f));
    CHECK(grid->activeVoxelCount() > 1000);
  }
  CHECK(read_grid(path, "phi")->background() == doctest::Approx(written_sphere().reconstruction.level_set->background()));
  CHECK(read_grid(path, "density")->background() == 0.0f);
  CHECK(read_grid(path, "surface")->background() == doctest::Approx(vdb::surface_half_width * cube));
}

TEST_CASE("vdb: phi holds Φ at every lattice point, density Φ + c") {
  const auto& samples = *written_sphere().reconstruction.level_set;
  const auto phi = read_grid(written_sphere().path, "phi");
  const auto density = read_grid(written_sphere().path, "density");
  auto phi_access = phi->getConstAccessor();
  auto density_access = density->getConstAccessor();
  const int b = samples.block_size();
  std::size_t compared = 0, mismatches = 0;
  for (const auto& block : samples.stored_blocks())
    for (int z = 0; z < b; ++z)
      for (int y = 0; y < b; ++y)
        for (int x = 0; x < b; ++x) {
          const int i = block.coord[0] * b + x, j = block.coord[1] * b + y, k = block.coord[2] * b + z;
          const float expected = samples.value(i, j, k);
          const openvdb::Coord ijk(i, j, k);
          if (phi_access.getValue(ijk) != expected) ++mismatches;
          if (density_access.getValue(ijk) != (expected + 0.6f > 0 ? expected + 0.6f : 0.0f)) ++mismatches;
          ++compared;
        }
  CHECK(compared > 10000);
  CHECK(mismatches == 0);
  // Far from every block: the background.
  CHECK(phi_access.getValue(openvdb::Coord(10000, 0, 0)) == doctest::Approx(samples.background()));
}

TEST_CASE("vdb: the surface grid is the signed distance to the mesh, negative inside") {
  const auto& r = written_sphere().reconstruction;
  const auto surface = read_grid(written_sphere().path, "surface");
  openvdb::tools::GridSampler<openvdb::FloatGrid, openvdb::tools::BoxSampler> sampler(*surface);
  CHECK(sampler.wsSample(openvdb::Vec3d(0.05, 0, 0)) < 0);  // the centre, deep inside: the band's inside value
  CHECK(sampler.wsSample(openvdb::Vec3d(0.05, 0.5, 0)) > 0);
  double worst = 0;
  for (std::size_t v = 0; v < r.mesh.vertices.size(); v += 97) {
    const Vec3f p = r.mesh.vertices[v];
    worst = std::max(worst, std::abs(static_cast<double>(sampler.wsSample(openvdb::Vec3d(p.x, p.y, p.z)))));
  }
  CHECK(worst < 0.3 * cube);
  // Along a radius, the distance grows by one voxel per voxel outside the surface.
  const double outside_a = sampler.wsSample(openvdb::Vec3d(0.05, 0.2 + 2 * radius + cube, 0));
  const double outside_b = sampler.wsSample(openvdb::Vec3d(0.05, 0.2 + 2 * radius + 2 * cube, 0));
  CHECK(outside_b - outside_a == doctest::Approx(cube).epsilon(0.1));
}

TEST_CASE("vdb: errors name the file, leave nothing behind") {
  const auto& r = written_sphere().reconstruction;
  const fs::path scratch = test::scratch_dir("vdb_errors");
  const fs::path missing_dir = scratch / "no" / "such" / "dir" / "x.vdb";
  CHECK_THROWS_AS(io::write_volume({.phi = r.level_set.get(), .iso_value = 0.6f, .surface = &r.mesh}, missing_dir), IoError);
  CHECK_FALSE(fs::exists(missing_dir));
  const fs::path target = scratch / "no_level_set.vdb";
  try {
    io::write_volume({.phi = nullptr, .iso_value = 0.6f, .surface = &r.mesh}, target);
    FAIL("expected an IoError");
  } catch (const IoError& e) {
    CHECK(std::string(e.what()).find("no_level_set.vdb") != std::string::npos);
    CHECK(std::string(e.what()).find("kept no level set") != std::string::npos);
  }
  CHECK_FALSE(fs::exists(target));
  try {
    io::write_mesh(r.mesh, scratch / "mesh.vdb");
    FAIL("expected an IoError");
  } catch (const IoError& e) {
    CHECK(std::string(e.what()).find("holds the level set, not a mesh") != std::string::npos);
  }
  json bad = vdb_config();
  bad["output"]["format"] = "vdbx";
  CHECK_THROWS_WITH_AS(config::build_settings(bad), doctest::Contains(".vdb"), ConfigError);
}

TEST_CASE("vdb: an empty surface gives an empty level-set grid") {
  const auto& r = written_sphere().reconstruction;
  const TriangleMesh empty;
  const fs::path path = test::scratch_dir("vdb_empty") / "empty_surface.vdb";
  io::write_volume({.phi = r.level_set.get(), .iso_value = 0.6f, .surface = &empty}, path);
  const auto surface = read_grid(path, "surface");
  CHECK(surface->activeVoxelCount() == 0);
  CHECK(read_grid(path, "phi")->activeVoxelCount() > 1000);
}

TEST_CASE("vdb: the particles' velocity, interpolated where the density is positive") {
  recon::Reconstructor reconstructor(vdb_config());
  ParticleSet particles = test::jittered_sphere(0.2f, radius, {}, 0.1f, 7);
  Attribute velocity;
  velocity.name = "velocity";
  velocity.components = 3;
  for (const Vec3f& p : particles.positions) {  // a rigid rotation about z plus a constant lift
    velocity.floats.push_back(-p.y);
    velocity.floats.push_back(p.x);
    velocity.floats.push_back(0.5f);
  }
  particles.attributes.push_back(velocity);
  const auto r = reconstructor.reconstruct(particles);
  const ParticleView view(particles);
  const auto& pipeline = reconstructor.settings().pipeline;
  const kernels::KernelTable table = pipeline.kernel->make_table(pipeline.params.smoothing_length);
  const fs::path path = test::scratch_dir("vdb_velocity") / "velocity.vdb";
  io::LevelSetVolume volume{.phi = r.level_set.get(), .iso_value = 0.6f, .surface = &r.mesh};
  volume.particles = &view;
  volume.densities = r.densities;
  volume.kernel = &table;
  io::write_volume(volume, path);

  openvdb::io::File file(path.string());
  file.open();
  const auto grid = openvdb::gridPtrCast<openvdb::Vec3SGrid>(file.readGrid("velocity"));
  file.close();
  REQUIRE(grid);
  CHECK(grid->voxelSize()[0] == doctest::Approx(cube));
  const auto density = read_grid(path, "density");
  CHECK(grid->activeVoxelCount() == density->activeVoxelCount());  // the same voxels as the density
  auto access = grid->getConstAccessor();
  std::size_t checked = 0;
  double worst_constant = 0, worst_rotation = 0;
  for (auto it = density->cbeginValueOn(); it; ++it) {
    const openvdb::Vec3d x = grid->indexToWorld(it.getCoord());
    const openvdb::Vec3s v = access.getValue(it.getCoord());
    worst_constant = std::max(worst_constant, std::abs(v[2] - 0.5));  // Shepard: constants exactly
    if (it.getValue() >= 0.9f)  // inside, where the neighbourhood is nearly symmetric
      worst_rotation = std::max({worst_rotation, std::abs(v[0] + x[1]), std::abs(v[1] - x[0])});
    ++checked;
  }
  CHECK(checked > 1000);
  CHECK(worst_constant < 1e-5);
  CHECK(worst_rotation < radius);  // |ω| = 1: the weighted centre is within a radius of x
  // Without a velocity attribute there is no velocity grid.
  openvdb::io::File plain(written_sphere().path.string());
  plain.open();
  CHECK(plain.hasGrid("phi"));
  CHECK_FALSE(plain.hasGrid("velocity"));
  plain.close();
}
