// Vertex normals (splashsurf's --normals, --sph-normals, --normals-smoothing-iters):
//  - "faces": area-weighted mean of the incident triangle normals;
//  - "sph": the normalised negative gradient of the SPH colour field at the vertex,
//      n(v) = −∇S(v)/|∇S(v)|,  ∇S(v) = Σ_j ∇W(v − x_j)/ρ_j,
//    with the reconstruction's kernel table and densities: the normal of the level set Φ = S − c
//    itself, independent of the triangulation. A vertex with no particle within the kernel support
//    (spray moved by smoothing) gets its face normal;
//  - "existing": the normals the mesh has (the extractor's, or an earlier step's), face normals
//    if it has none; for smoothing them only.
// Then `smoothing_iterations` Jacobi passes n_i ← normalise(n_i + Σ_{j∈N(i)} n_j) over the mesh
// edges, all vertices in parallel.
#include <atomic>

#include "mesh_util.hpp"
#include "point_grid.hpp"
#include "post_detail.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {
namespace {

struct NormalsParams {
  enum class Source { Faces, Sph, Existing } source = Source::Faces;
  long long smoothing_iterations = 0;
};

// Overwrites mesh.normals with −∇S; returns the number of vertices that kept their face normal.
std::size_t sph_normals(TriangleMesh& mesh, const PostInput& input, Context& ctx) {
  if (!input.particles || input.particles->positions.empty())
    throw InvalidInput("normals: \"source\": \"sph\" needs the frame's particles");
  if (!input.kernel) throw InvalidInput("normals: \"source\": \"sph\" needs the reconstruction's kernel");
  const kernels::KernelTable& W = *input.kernel;
  const auto& x = input.particles->positions;
  const PointGrid grid(x, W.support());
  const std::vector<float> rho = particle_densities(input, grid, ctx);
  std::atomic<std::size_t> fallback{0};
  parallel_for(mesh.vertices.size(), ctx, [&](std::size_t v) {
    const Vec3f p = mesh.vertices[v];
    double g[3] = {0, 0, 0};
    grid.for_each_within(p, W.support(), [&](std::uint32_t j, float d2) {
      if (!(rho[j] > 0)) return;
      const double f = W.gradient_factor(d2) / rho[j];
      const Vec3f r = p - x[j];
      g[0] += f * r.x, g[1] += f * r.y, g[2] += f * r.z;
    });
    const Vec3f n{static_cast<float>(-g[0]), static_cast<float>(-g[1]), static_cast<float>(-g[2])};
    if (squared_norm(n) > 0) mesh.normals[v] = normalized(n);
    else fallback.fetch_add(1, std::memory_order_relaxed);
  });
  return fallback.load();
}

void smooth_normals(TriangleMesh& mesh, long long iterations, Context& ctx) {
  const VertexGraph graph = build_vertex_graph(mesh, ctx);
  std::vector<Vec3f> from = std::move(mesh.normals), to(from.size());
  for (long long it = 0; it < iterations; ++it) {
    parallel_for(from.size(), ctx, [&](std::size_t v) {
      Vec3f sum = from[v];
      for (std::uint64_t k = graph.offsets[v]; k < graph.offsets[v + 1]; ++k) sum += from[graph.neighbors[k]];
      to[v] = squared_norm(sum) > 0 ? normalized(sum) : from[v];
    });
    std::swap(from, to);
    ctx.advance(1);
  }
  mesh.normals = std::move(from);
}

class Normals final : public PostStep {
 public:
  explicit Normals(NormalsParams p) : p_(p) {}
  std::string name() const override { return "normals"; }
  bool uses_particles() const override { return p_.source == NormalsParams::Source::Sph; }
  bool uses_densities() const override { return uses_particles(); }

  void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const override {
    check_indices(mesh, "normals");
    if (mesh.vertices.empty()) return;
    const bool keep = p_.source == NormalsParams::Source::Existing && mesh.normals.size() == mesh.vertices.size();
    if (!keep) compute_face_weighted_normals(mesh);  // also the fallback of the SPH normals
    if (p_.source == NormalsParams::Source::Sph) {
      const std::size_t kept = sph_normals(mesh, input, ctx);
      if (kept > 0)
        ctx.warn("normals: " + std::to_string(kept) +
                 " vertices have no particle within the kernel support; they got their face normal");
    }
    if (p_.smoothing_iterations > 0 && mesh.cell_count() > 0) smooth_normals(mesh, p_.smoothing_iterations, ctx);
  }

 private:
  NormalsParams p_;
};

}  // namespace

std::unique_ptr<PostStep> make_normals(config::ParamReader& reader) {
  NormalsParams p;
  const std::string source = reader.choice(
      "source", "faces", {"faces", "sph", "existing"},
      "area-weighted triangle normals; the normalised gradient of the SPH colour field at the vertex (the level "
      "set's own normal); or the normals the mesh already has (face normals if none), to smooth them only");
  p.source = source == "sph"        ? NormalsParams::Source::Sph
             : source == "existing" ? NormalsParams::Source::Existing
                                    : NormalsParams::Source::Faces;
  p.smoothing_iterations = reader.integer(
      "smoothing_iterations", 0, 0, 10000,
      "passes averaging each normal with its mesh neighbours' (then renormalising); 0: none");
  return std::make_unique<Normals>(p);
}

}  // namespace surfrec::post::detail
