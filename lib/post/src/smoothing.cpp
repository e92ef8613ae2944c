// Laplacian and Taubin (1995) λ|μ smoothing with the umbrella operator
//   x_i ← x_i + f · w_i · (1/|N(i)| Σ_{j∈N(i)} x_j − x_i),
// updated Jacobi-style (all vertices from the previous positions, in parallel). Laplacian uses
// f = λ every iteration and shrinks the surface; Taubin alternates f = λ > 0 and f = μ < −λ, a
// low-pass filter with pass-band frequency k_PB = 1/λ + 1/μ that leaves the volume nearly unchanged.
// The optional per-vertex weight w_i follows splashsurf's idea of weighting by particle
// neighbourhood: w_i = min(1, n_i / n_full) with n_i the particles within the kernel support of the
// vertex, so bulk surfaces are smoothed fully and thin sheets and droplets less.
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
  bool neighbor_weighting = false;
  float full_weight_neighbors = 16;
};

class Smoothing final : public PostStep {
 public:
  Smoothing(std::string name, SmoothingParams p) : name_(std::move(name)), p_(p) {}
  std::string name() const override { return name_; }

  void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const override {
    check_indices(mesh, name_);
    if (p_.iterations == 0 || mesh.triangles.empty()) return;
    const VertexGraph graph = build_vertex_graph(mesh, ctx);
    const std::size_t n = mesh.vertices.size();

    std::vector<float> weight;  // empty: all 1
    if (p_.neighbor_weighting) {
      if (!input.particles || input.particles->positions.empty())
        throw InvalidInput(name_ + ": \"weighting\": \"neighbor_count\" needs the frame's particles");
      const float support = support_radius(input);
      const PointGrid grid(input.particles->positions, support);
      const auto counts = vertex_neighbor_counts(mesh.vertices, grid, support, ctx);
      weight.resize(n);
      for (std::size_t v = 0; v < n; ++v) weight[v] = std::min(1.0f, static_cast<float>(counts[v]) / p_.full_weight_neighbors);
    }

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
  std::string name_;
  SmoothingParams p_;
};

void read_weighting(config::ParamReader& reader, SmoothingParams& p) {
  p.neighbor_weighting =
      reader.choice("weighting", "uniform", {"uniform", "neighbor_count"},
                    "per-vertex smoothing strength: the same everywhere, or growing with the number of particles "
                    "within the kernel support of the vertex (thin sheets and droplets are smoothed less)") ==
      "neighbor_count";
  p.full_weight_neighbors = static_cast<float>(
      reader.number("full_weight_neighbors", 16, 1, 1000,
                    "with neighbor_count weighting: particle count at which a vertex is smoothed fully; fewer "
                    "particles scale the step down proportionally"));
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
