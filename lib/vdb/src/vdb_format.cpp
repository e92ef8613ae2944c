#include "surfrec/vdb/vdb_format.hpp"

#include <mutex>
#include <string>
#include <vector>

#include <openvdb/openvdb.h>
#include <openvdb/tools/MeshToVolume.h>

#include "surfrec/core/error.hpp"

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

class VdbFormat final : public io::VolumeFormat {
 public:
  std::string name() const override { return "vdb"; }
  std::vector<std::string> extensions() const override { return {".vdb"}; }

  void write(const io::LevelSetVolume& volume, const std::filesystem::path& path) const override {
    if (!volume.phi) throw IoError(path, "cannot write a volume without level-set samples");
    initialize_openvdb();
    try {
      const auto transform = openvdb::math::Transform::createLinearTransform(volume.phi->cube_size());
      const float c = volume.iso_value;
      auto phi = make_grid("phi", volume.phi->background(), openvdb::GRID_UNKNOWN, transform, c);
      auto density = make_grid("density", 0.0f, openvdb::GRID_FOG_VOLUME, transform, c);
      fill_phi_and_density(*volume.phi, c, *phi, *density);
      openvdb::GridPtrVec grids{signed_distance(volume.surface, transform, c), phi, density};
      openvdb::MetaMap file_meta;
      file_meta.insertMeta("creator", openvdb::StringMetadata("surfrec"));
      openvdb::io::File file(path.string());
      file.write(grids, file_meta);
      file.close();
    } catch (const openvdb::Exception& e) {
      throw IoError(path, std::string("cannot write the OpenVDB file: ") + e.what());
    }
  }
};

}  // namespace

std::unique_ptr<io::VolumeFormat> make_vdb_format() { return std::make_unique<VdbFormat>(); }

void register_vdb_format(io::VolumeFormatRegistry& registry) { registry.add(make_vdb_format()); }

}  // namespace surfrec::vdb
