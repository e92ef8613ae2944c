#include <atomic>
#include <doctest/doctest.h>

#include <random>

#include "surfrec/config/param_reader.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/levelset/sparse_grid.hpp"
#include "surfrec/recon/surface_extractor.hpp"

using namespace surfrec;

namespace {

std::unique_ptr<recon::SurfaceExtractor> make(const std::string& type, nlohmann::json params = nlohmann::json::object()) {
  config::ParamReader reader(params, "/extractor/params");
  auto e = recon::extractor_registry().find(type)->factory(reader);
  reader.finish();
  return e;
}

// A grid whose values come from f(i, j, k) inside [lo, hi)³ (background outside).
template <class F>
levelset::SparseGrid grid_from(int lo, int hi, float cube, F f, int B = 8) {
  levelset::SparseGrid grid(cube, B, -1.0f);
  std::vector<levelset::SparseGrid::Block> blocks;
  const int blo = static_cast<int>(levelset::floor_div(lo, B)), bhi = static_cast<int>(levelset::floor_div(hi - 1, B));
  for (int bz = blo; bz <= bhi; ++bz)
    for (int by = blo; by <= bhi; ++by)
      for (int bx = blo; bx <= bhi; ++bx) {
        levelset::SparseGrid::Block b;
        b.coord = {bx, by, bz};
        b.values.resize(static_cast<std::size_t>(B * B * B));
        for (int z = 0; z < B; ++z)
          for (int y = 0; y < B; ++y)
            for (int x = 0; x < B; ++x) {
              const int i = bx * B + x, j = by * B + y, k = bz * B + z;
              const bool in = i >= lo && i < hi && j >= lo && j < hi && k >= lo && k < hi;
              b.values[static_cast<std::size_t>((z * B + y) * B + x)] = in ? f(i, j, k) : -1.0f;
            }
        blocks.push_back(std::move(b));
      }
  grid.set_blocks(std::move(blocks));
  return grid;
}

}  // namespace

TEST_CASE("extractors: random fields give closed, manifold, consistently oriented meshes") {
  // Random signs exercise every Marching Cubes case, ambiguous faces and block borders.
  for (const auto& [type, params] :
       std::vector<std::pair<std::string, nlohmann::json>>{{"marching_cubes", {{"ambiguity", "asymptotic_decider"}}},
                                                            {"marching_cubes", {{"ambiguity", "separate"}}},
                                                            {"marching_tetrahedra", nlohmann::json::object()}}) {
    CAPTURE(type);
    CAPTURE(params.dump());
    const auto extractor = make(type, params);
    for (unsigned seed = 1; seed <= 40; ++seed) {
      std::mt19937 rng(seed);
      std::uniform_real_distribution<float> u(-1.0f, 1.0f);
      const float bias = 0.6f * static_cast<float>(seed % 5) / 4.0f - 0.3f;
      const auto grid = grid_from(-7, 12, 0.1f, [&](int, int, int) { return u(rng) + bias; });
      const TriangleMesh mesh = extractor->extract(grid, null_context());
      REQUIRE(mesh.triangle_count() > 0);
      const MeshTopology topo = analyze_topology(mesh);
      CAPTURE(seed);
      CHECK(topo.boundary_edges == 0);
      CHECK(topo.nonmanifold_edges == 0);
      CHECK(topo.misoriented_edges == 0);
      CHECK(topo.degenerate_triangles == 0);
      CHECK(mesh.normals.size() == mesh.vertices.size());
    }
  }
}

TEST_CASE("extractors: an analytic sphere is closed, outward and on the radius") {
  const float c = 0.05f, R = 0.73f;
  const auto grid = grid_from(-20, 20, c, [&](int i, int j, int k) {
    return R - std::sqrt(float(i * i + j * j + k * k)) * c;  // Φ > 0 inside
  });
  for (const char* type : {"marching_cubes", "marching_tetrahedra"}) {
    CAPTURE(type);
    const TriangleMesh mesh = make(type)->extract(grid, null_context());
    const MeshTopology topo = analyze_topology(mesh);
    CHECK(topo.closed_manifold());
    CHECK(topo.components == 1);
    const double volume = signed_volume(mesh);
    CHECK(volume == doctest::Approx(4.0 / 3.0 * 3.14159265 * R * R * R).epsilon(0.01));
    double max_error = 0, normal_error = 0;
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      max_error = std::max<double>(max_error, std::abs(norm(mesh.vertices[v]) - R));
      normal_error = std::max<double>(normal_error, 1.0 - dot(mesh.normals[v], normalized(mesh.vertices[v])));
    }
    MESSAGE(std::string(type) << ": max |r - R| = " << max_error << ", max 1 - cos(normal angle) = " << normal_error);
    CHECK(max_error < 0.1 * c);
    CHECK(normal_error < 0.01);
  }
}

TEST_CASE("extractors: results do not depend on the block size or the lattice offset of the data") {
  const float c = 0.05f;
  auto f = [&](int i, int j, int k) {
    const float x = i * c, y = j * c, z = k * c;
    return 0.5f - std::sqrt(x * x + y * y * 1.7f + z * z * 0.6f) + 0.1f * std::sin(7 * x) * std::cos(5 * y);
  };
  const auto extractor = make("marching_cubes");
  const TriangleMesh a = extractor->extract(grid_from(-20, 20, c, f, 8), null_context());
  const TriangleMesh b = extractor->extract(grid_from(-20, 20, c, f, 5), null_context());
  CHECK(a.vertex_count() == b.vertex_count());
  CHECK(a.triangle_count() == b.triangle_count());
  CHECK(signed_volume(a) == doctest::Approx(signed_volume(b)).epsilon(1e-6));
}

// A field that proves some blocks inside and hides their samples behind NaN: extraction must give
// the same mesh without ever reading them.
class ClassifiedGrid final : public levelset::Field {
 public:
  explicit ClassifiedGrid(const levelset::SparseGrid& grid) : grid_(grid) {
    for (const auto& b : grid.stored_blocks())
      signs_.push_back(std::all_of(b.values.begin(), b.values.end(), [](float v) { return v > 0; }) ? Sign::inside
                                                                                                   : Sign::unknown);
  }
  float cube_size() const override { return grid_.cube_size(); }
  int block_size() const override { return grid_.block_size(); }
  float background() const override { return grid_.background(); }
  const std::vector<levelset::BlockCoord>& blocks() const override { return grid_.blocks(); }
  Sign sign(std::size_t i) const override { return signs_[i]; }
  void evaluate(std::size_t i, float* out) const override {
    ++evaluated;
    grid_.evaluate(i, out);
  }
  std::uint64_t memory_bytes() const override { return 0; }
  std::size_t inside() const { return static_cast<std::size_t>(std::count(signs_.begin(), signs_.end(), Sign::inside)); }
  mutable std::atomic<std::size_t> evaluated{0};

 private:
  const levelset::SparseGrid& grid_;
  std::vector<Sign> signs_;
};

TEST_CASE("streamed extraction: blocks proven inside are evaluated only next to the surface, same mesh") {
  const float c = 0.05f, R = 1.6f;
  const auto grid = grid_from(-40, 40, c, [&](int i, int j, int k) { return R - std::sqrt(float(i * i + j * j + k * k)) * c; });
  const auto extractor = make("marching_cubes");
  const TriangleMesh before = extractor->extract(grid, null_context());
  const ClassifiedGrid classified(grid);
  recon::ExtractionStats stats;
  const TriangleMesh after = extractor->extract(classified, null_context(), nullptr, &stats);
  MESSAGE(classified.inside() << " of " << grid.blocks().size() << " blocks proven inside; " << classified.evaluated
                              << " evaluated; " << stats.cell_blocks << " cell blocks may hold surface");
  CHECK(classified.inside() > 0);
  CHECK(classified.evaluated < grid.blocks().size());
  CHECK(stats.evaluated_blocks == classified.evaluated);
  CHECK(after.vertices == before.vertices);
  CHECK(after.triangles == before.triangles);
  CHECK(after.normals == before.normals);
}
