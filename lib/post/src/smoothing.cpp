// Laplacian and Taubin (1995) λ|μ smoothing with the umbrella operator
//   x_i ← x_i + f · w_i · (1/|N(i)| Σ_{j∈N(i)} x_j − x_i),
// updated Jacobi-style (all vertices from the previous positions, in parallel). Laplacian uses
// f = λ every iteration and shrinks the surface; Taubin alternates f = λ > 0 and f = μ < −λ, a
// low-pass filter with pass-band frequency k_PB = 1/λ + 1/μ that leaves the volume nearly unchanged.
// The optional per-vertex weight w_i preserves thin features and isolated particles:
//  - "neighbor_count": w_i = min(1, n_i / full_weight_neighbors), n_i the number of particles within
//    the kernel support H of the vertex: bulk surfaces are smoothed fully, thin sheets and droplets
//    less. Simple, but n_i jumps when a particle enters the support.
//  - "feature": the feature weights of Löschner et al. 2023 ("Weighted Laplacian Smoothing for
//    Surface Reconstruction of Particle-based Fluids"), splashsurf's --mesh-smoothing-weights. Each
//    particle gets a weighted neighbour count ñ_i = Σ_{j≠i} (1 − |x_i − x_j|²/H²)₊, which varies
//    smoothly and is about 12.5 for a particle inside a fluid at rest density (spacing 2r, H = 4r);
//    it is interpolated to the vertex, ñ(v) = Σ_j ñ_j W(v − x_j)/ρ_j / Σ_j W(v − x_j)/ρ_j, and
//    w_i = s(min(1, ñ(v)/feature_normalization)) with the smootherstep s(x) = 6x⁵ − 15x⁴ + 10x³
//    (splashsurf's default normalisation 13; this mapping reproduces the weights splashsurf 0.14
//    writes for its own ñ(v) to 5e-5). Particles with few neighbours (spray, sheets one particle
//    thick) give w ≈ 0: they keep their shape however often the mesh is smoothed.
#include <algorithm>
#include <string>

#include "mesh_util.hpp"
#include "point_grid.hpp"
#include "post_detail.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {
namespace {

struct SmoothingParams {
  long long iterations = 10;
  float lambda = 0.5f;
  float mu = 0;  // 0: Laplacian (no inflating step)
  enum class Weighting { Uniform, NeighborCount, Feature } weighting = Weighting::Uniform;
  float full_weight_neighbors = 16;
  float feature_normalization = 13;
};

float smootherstep(float x) { return x * x * x * (x * (6 * x - 15) + 10); }

// ñ(v): the particles' weighted neighbour counts ñ_i = Σ_{j≠i} (1 − d²/H²)₊, Shepard-interpolated
// to each vertex; 0 where no particle is within the support.
std::vector<float> vertex_feature_counts(std::span<const Vec3f> vertices, const PostInput& input, const PointGrid& grid,
                                         Context& ctx) {
  const auto& x = input.particles->positions;
  const kernels::KernelTable& W = *input.kernel;
  const float H = W.support(), inv_h2 = 1 / (H * H);
  std::vector<float> particle_count(x.size());
  parallel_for(x.size(), ctx, [&](std::size_t i) {
    double sum = 0;
    grid.for_each_within(x[i], H, [&](std::uint32_t j, float d2) {
      if (j != i) sum += 1.0 - d2 * inv_h2;
    });
    particle_count[i] = static_cast<float>(sum);
  });
  const std::vector<float> rho = particle_densities(input, grid, ctx);
  std::vector<float> out(vertices.size());
  parallel_for(vertices.size(), ctx, [&](std::size_t v) {
    double total = 0, weighted = 0;
    grid.for_each_within(vertices[v], H, [&](std::uint32_t j, float d2) {
      if (!(rho[j] > 0)) return;
      const double w = W.value_within_support(d2) / rho[j];
      total += w, weighted += w * particle_count[j];
    });
    out[v] = total > 0 ? static_cast<float>(weighted / total) : 0.0f;
  });
  return out;
}

class Smoothing final : public PostStep {
 public:
  Smoothing(std::string name, SmoothingParams p) : name_(std::move(name)), p_(p) {}
  std::string name() const override { return name_; }
  bool uses_particles() const override { return p_.weighting != SmoothingParams::Weighting::Uniform; }
  bool uses_densities() const override { return p_.weighting == SmoothingParams::Weighting::Feature; }

  void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const override {
    check_indices(mesh, name_);
    if (p_.weighting != SmoothingParams::Weighting::Uniform && (!input.particles || input.particles->positions.empty()))
      throw InvalidInput(name_ + ": \"weighting\": \"" + weighting_name() + "\" needs the frame's particles");
    if (p_.iterations == 0 || mesh.cell_count() == 0) return;
    const VertexGraph graph = build_vertex_graph(mesh, ctx);
    const std::size_t n = mesh.vertices.size();

    const std::vector<float> weight = vertex_weights(mesh, input, ctx);  // empty: all 1

    std::vector<Vec3f> from = std::move(mesh.vertices), to(n);
    auto step = [&](float f) {
      parallel_for(n, ctx, [&](std::size_t v) {
        const std::uint64_t first = graph.offsets[v], last = graph.offsets[v + 1];
        if (first == last) {
          to[v] = from[v];
          return;
        }
        Vec3f sum{};
        for (std::uint64_t k = first; k < last; ++k) sum += from[graph.neighbors[k]];
        const Vec3f centre = sum * (1.0f / static_cast<float>(last - first));
        const float s = weight.empty() ? f : f * weight[v];
        to[v] = from[v] + s * (centre - from[v]);
      });
      std::swap(from, to);
    };
    for (long long it = 0; it < p_.iterations; ++it) {
      step(p_.lambda);
      if (p_.mu != 0) step(p_.mu);
      ctx.advance(1);
    }
    mesh.vertices = std::move(from);
    compute_face_weighted_normals(mesh);
  }

 private:
  std::string weighting_name() const {
    return p_.weighting == SmoothingParams::Weighting::Feature ? "feature" : "neighbor_count";
  }

  std::vector<float> vertex_weights(const TriangleMesh& mesh, const PostInput& input, Context& ctx) const {
    if (p_.weighting == SmoothingParams::Weighting::Uniform) return {};
    const float support = support_radius(input);
    const PointGrid grid(input.particles->positions, support);
    std::vector<float> weight(mesh.vertices.size());
    if (p_.weighting == SmoothingParams::Weighting::NeighborCount) {
      const auto counts = vertex_neighbor_counts(mesh.vertices, grid, support, ctx);
      for (std::size_t v = 0; v < weight.size(); ++v)
        weight[v] = std::min(1.0f, static_cast<float>(counts[v]) / p_.full_weight_neighbors);
      return weight;
    }
    if (!input.kernel) throw InvalidInput(name_ + ": \"weighting\": \"feature\" needs the reconstruction's kernel");
    const std::vector<float> counts = vertex_feature_counts(mesh.vertices, input, grid, ctx);
    for (std::size_t v = 0; v < weight.size(); ++v) weight[v] = smootherstep(std::min(1.0f, counts[v] / p_.feature_normalization));
    return weight;
  }

  std::string name_;
  SmoothingParams p_;
};

void read_weighting(config::ParamReader& reader, SmoothingParams& p) {
  const std::string weighting =
      reader.choice("weighting", "uniform", {"uniform", "neighbor_count", "feature"},
                    "per-vertex smoothing strength: the same everywhere; growing with the number of particles "
                    "within the kernel support of the vertex; or splashsurf's feature weights from the particles' "
                    "weighted neighbour counts (Loeschner et al. 2023). Thin sheets and droplets are smoothed less");
  p.weighting = weighting == "feature"          ? SmoothingParams::Weighting::Feature
                : weighting == "neighbor_count" ? SmoothingParams::Weighting::NeighborCount
                                                : SmoothingParams::Weighting::Uniform;
  p.full_weight_neighbors = static_cast<float>(
      reader.number("full_weight_neighbors", 16, 1, 1000,
                    "with neighbor_count weighting: particle count at which a vertex is smoothed fully; fewer "
                    "particles scale the step down proportionally"));
  p.feature_normalization = static_cast<float>(reader.number(
      "feature_normalization", 13, 0, 1000,
      "with feature weighting: weighted neighbour count at which a vertex is smoothed fully (splashsurf's "
      "--mesh-smoothing-weights-normalization); fewer neighbours give a smootherstep-shaped smaller weight",
      true));
}

}  // namespace

std::unique_ptr<PostStep> make_laplacian(config::ParamReader& reader) {
  SmoothingParams p;
  p.iterations = reader.integer("iterations", 10, 0, 100000, "number of smoothing passes");
  p.lambda = static_cast<float>(reader.number(
      "lambda", 0.5, 0, 1, "step towards the neighbours' centroid per pass (0: none, 1: all the way)", true));
  read_weighting(reader, p);
  return std::make_unique<Smoothing>("laplacian", p);
}

std::unique_ptr<PostStep> make_taubin(config::ParamReader& reader) {
  SmoothingParams p;
  p.iterations = reader.integer("iterations", 10, 0, 100000, "number of shrink/inflate pass pairs");
  const double lambda = reader.number("lambda", 0.5, 0, 0.9, "shrinking step per pass, lambda > 0", true);
  // Default μ from the pass-band frequency k_PB = 1/λ + 1/μ = 0.1 (Taubin's usual choice).
  const double mu_default = std::max(-1.0, 1.0 / (0.1 - 1.0 / lambda));
  const double mu = reader.number("mu", mu_default, -1, -lambda,
                                  "inflating step per pass, mu < -lambda (default: pass-band 1/lambda + 1/mu = 0.1)");
  p.lambda = static_cast<float>(lambda);
  p.mu = static_cast<float>(mu);
  read_weighting(reader, p);
  return std::make_unique<Smoothing>("taubin", p);
}

}  // namespace surfrec::post::detail
