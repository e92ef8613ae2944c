#include "surfrec/vdb/vdb_format.hpp"
#include "surfrec/core/plugin.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <mutex>
#include <span>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>


namespace surfrec::vdb {

namespace {

void initialize_openvdb() {
  static std::once_flag once;
  std::call_once(once, [] { openvdb::initialize(); });
}

openvdb::FloatGrid::Ptr make_grid(const std::string& name, float background, openvdb::GridClass grid_class,
                                  const openvdb::math::Transform::Ptr& transform, float iso_value) {
  openvdb::FloatGrid::Ptr grid = openvdb::FloatGrid::create(background);
  grid->setName(name);
  grid->setGridClass(grid_class);
  grid->setTransform(transform);
  grid->insertMeta("surfrec_iso_value", openvdb::FloatMetadata(iso_value));
  return grid;
}

/// Copies the samples of every stored block into `phi` (values other than the background) and
/// their positive part, shifted by c, into `density`.
void fill_phi_and_density(const levelset::SparseGrid& samples, float iso_value, openvdb::FloatGrid& phi,
                          openvdb::FloatGrid& density) {
  const int b = samples.block_size();
  const float background = samples.background();
  auto phi_access = phi.getAccessor();
  auto density_access = density.getAccessor();
  for (const levelset::SparseGrid::Block& block : samples.stored_blocks()) {
    const openvdb::Coord origin(block.coord[0] * b, block.coord[1] * b, block.coord[2] * b);
    std::size_t n = 0;
    for (int z = 0; z < b; ++z)
      for (int y = 0; y < b; ++y)
        for (int x = 0; x < b; ++x, ++n) {
          const float v = block.values[n];
          if (v == background) continue;
          const openvdb::Coord ijk = origin.offsetBy(x, y, z);
          phi_access.setValue(ijk, v);
          if (v + iso_value > 0) density_access.setValue(ijk, v + iso_value);
        }
  }
}

/// The narrow-band signed distance field of a closed surface (empty grid for an empty mesh).
openvdb::FloatGrid::Ptr signed_distance(const TriangleMesh* surface, const openvdb::math::Transform::Ptr& transform,
                                        float iso_value) {
  if (!surface || (surface->triangles.empty() && surface->quads.empty())) {
    const float background = surface_half_width * static_cast<float>(transform->voxelSize()[0]);
    return make_grid("surface", background, openvdb::GRID_LEVEL_SET, transform, iso_value);
  }
  std::vector<openvdb::Vec3s> points;
  points.reserve(surface->vertices.size());
  for (const Vec3f& p : surface->vertices) points.emplace_back(p.x, p.y, p.z);
  std::vector<openvdb::Vec3I> triangles;
  triangles.reserve(surface->triangles.size());
  for (const auto& t : surface->triangles) triangles.emplace_back(t[0], t[1], t[2]);
  std::vector<openvdb::Vec4I> quads;
  quads.reserve(surface->quads.size());
  for (const auto& q : surface->quads) quads.emplace_back(q[0], q[1], q[2], q[3]);
  openvdb::FloatGrid::Ptr grid =
      openvdb::tools::meshToLevelSet<openvdb::FloatGrid>(*transform, points, triangles, quads, surface_half_width);
  grid->setName("surface");
  grid->insertMeta("surfrec_iso_value", openvdb::FloatMetadata(iso_value));
  return grid;
}

/// Per lattice point of the stored blocks: Σ_j V_j v_j W(x − x_j) (three components) and Σ_j V_j W(x − x_j).
/// Each particle visits the blocks its support overlaps, one block lookup each.
std::vector<std::array<float, 4>> splat_velocity(const levelset::SparseGrid& samples, std::span<const Vec3f> positions,
                                                 const AttributeView& velocity, std::span<const float> densities,
                                                 const kernels::KernelTable& kernel) {
  const int b = samples.block_size();
  const std::size_t per_block = static_cast<std::size_t>(b) * b * b;
  const auto& blocks = samples.stored_blocks();
  std::vector<std::array<float, 4>> sums(blocks.size() * per_block, {0, 0, 0, 0});
  const float c = samples.cube_size(), support = kernel.support();
  for (std::size_t j = 0; j < positions.size(); ++j) {
    const Vec3f x = positions[j];
    const float volume = 1.0f / densities[j];
    const float v[3] = {velocity.floats[3 * j], velocity.floats[3 * j + 1], velocity.floats[3 * j + 2]};
    std::int64_t lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = static_cast<std::int64_t>(std::ceil((x[a] - support) / c));
      hi[a] = static_cast<std::int64_t>(std::floor((x[a] + support) / c));
    }
    for (std::int64_t bz = levelset::floor_div(lo[2], b); bz <= levelset::floor_div(hi[2], b); ++bz)
      for (std::int64_t by = levelset::floor_div(lo[1], b); by <= levelset::floor_div(hi[1], b); ++by)
        for (std::int64_t bx = levelset::floor_div(lo[0], b); bx <= levelset::floor_div(hi[0], b); ++bx) {
          const auto* block = samples.find_block({static_cast<std::int32_t>(bx), static_cast<std::int32_t>(by),
                                                  static_cast<std::int32_t>(bz)});
          if (!block) continue;  // a block holding only the background: no density, no velocity
          auto* out = &sums[static_cast<std::size_t>(block - blocks.data()) * per_block];
          const std::int64_t origin[3] = {bx * b, by * b, bz * b};
          std::int64_t from[3], to[3];
          for (int a = 0; a < 3; ++a) {
            from[a] = std::max(lo[a], origin[a]);
            to[a] = std::min(hi[a], origin[a] + b - 1);
          }
          for (std::int64_t k = from[2]; k <= to[2]; ++k)
            for (std::int64_t jj = from[1]; jj <= to[1]; ++jj)
              for (std::int64_t i = from[0]; i <= to[0]; ++i) {
                const float w = volume * kernel.value(squared_norm(samples.position(i, jj, k) - x));
                if (w == 0) continue;
                auto& sum = out[((k - origin[2]) * b + (jj - origin[1])) * b + (i - origin[0])];
                for (int d = 0; d < 3; ++d) sum[d] += w * v[d];
                sum[3] += w;
              }
        }
  }
  return sums;
}

/// The particles' velocity, SPH-interpolated with Shepard normalisation, v(x) = Σ V_j v_j W / Σ V_j W,
/// at the lattice points where the density is positive; nullptr if there is no velocity to interpolate.
openvdb::Vec3SGrid::Ptr velocity_grid(const io::LevelSetVolume& volume, const openvdb::math::Transform::Ptr& transform) {
  if (!volume.particles || !volume.kernel || volume.densities.size() != volume.particles->size()) return nullptr;
  const AttributeView* velocity = volume.particles->attribute("velocity");
  if (!velocity || velocity->type != ScalarType::Float32 || velocity->components != 3) return nullptr;
  const levelset::SparseGrid& samples = *volume.phi;
  const auto sums = splat_velocity(samples, volume.particles->positions, *velocity, volume.densities, *volume.kernel);
  openvdb::Vec3SGrid::Ptr grid = openvdb::Vec3SGrid::create(openvdb::Vec3s(0, 0, 0));
  grid->setName("velocity");
  grid->setGridClass(openvdb::GRID_UNKNOWN);
  grid->setVectorType(openvdb::VEC_CONTRAVARIANT_RELATIVE);
  grid->setTransform(transform);
  auto access = grid->getAccessor();
  const int b = samples.block_size();
  const auto& blocks = samples.stored_blocks();
  for (std::size_t bi = 0; bi < blocks.size(); ++bi) {
    const levelset::SparseGrid::Block& block = blocks[bi];
    std::size_t local = 0;
    for (int z = 0; z < b; ++z)
      for (int y = 0; y < b; ++y)
        for (int x = 0; x < b; ++x, ++local) {
          const auto& sum = sums[bi * block.values.size() + local];
          if (sum[3] <= 0 || block.values[local] + volume.iso_value <= 0) continue;
          access.setValue(openvdb::Coord(block.coord[0] * b + x, block.coord[1] * b + y, block.coord[2] * b + z),
                          openvdb::Vec3s(sum[0] / sum[3], sum[1] / sum[3], sum[2] / sum[3]));
        }
  }
  return grid;
}

/// Writes the grids of `volume` into `path`. Throws what OpenVDB throws.
void write_grids(const io::LevelSetVolume& volume, const std::string& path) {
  initialize_openvdb();
  const auto transform = openvdb::math::Transform::createLinearTransform(volume.phi->cube_size());
  const float c = volume.iso_value;
  auto phi = make_grid("phi", volume.phi->background(), openvdb::GRID_UNKNOWN, transform, c);
  auto density = make_grid("density", 0.0f, openvdb::GRID_FOG_VOLUME, transform, c);
  fill_phi_and_density(*volume.phi, c, *phi, *density);
  openvdb::GridPtrVec grids{signed_distance(volume.surface, transform, c), phi, density};
  if (auto velocity = velocity_grid(volume, transform)) grids.push_back(velocity);
  openvdb::MetaMap file_meta;
  file_meta.insertMeta("creator", openvdb::StringMetadata("surfrec"));
  openvdb::io::File file(path);
  file.write(grids, file_meta);
  file.close();
}

}  // namespace

}  // namespace surfrec::vdb

/// The plugin's entry point (vdb::PluginWrite): nothing is thrown across the library boundary.
SURFREC_PLUGIN_EXPORT const char* surfrec_vdb_write_v2(const surfrec::io::LevelSetVolume* volume, const char* path) {
  thread_local std::string failure;
  try {
    if (!volume || !volume->phi) {
      failure = "cannot write a volume without level-set samples";
      return failure.c_str();
    }
    surfrec::vdb::write_grids(*volume, path);
    return nullptr;
  } catch (const openvdb::Exception& e) {
    failure = std::string("cannot write the OpenVDB file: ") + e.what();
  } catch (const std::exception& e) {
    failure = std::string("cannot write the OpenVDB file: ") + e.what();
  }
  return failure.c_str();
}
