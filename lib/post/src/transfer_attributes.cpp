// Particle attributes onto the mesh: the Shepard-normalised SPH interpolation
//   A(v) = Σ_j A_j W(v − x_j)/ρ_j / Σ_j W(v − x_j)/ρ_j
// with the reconstruction's kernel table and densities (eq. 13–14). The normalisation makes
// constant fields exact; a linear field A(x) = M x + b comes out as M x̄(v) + b, where x̄(v) is the
// same weighted average of the neighbour positions, so the error is M (x̄(v) − v): first order in
// the kernel support, since at the surface all neighbours lie on the inside.
#include <algorithm>
#include <atomic>
#include <limits>

#include "mesh_util.hpp"
#include "point_grid.hpp"
#include "post_detail.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/registry.hpp"

namespace surfrec::post::detail {
namespace {

class TransferAttributes final : public PostStep {
 public:
  TransferAttributes(bool all, std::vector<std::string> names) : all_(all), names_(std::move(names)) {}
  std::string name() const override { return "transfer_attributes"; }
  bool uses_particle_attributes() const override { return true; }
  bool uses_densities() const override { return true; }

  void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const override {
    if (!input.particles || input.particles->positions.empty())
      throw InvalidInput("transfer_attributes: needs the frame's particles");
    if (!input.kernel) throw InvalidInput("transfer_attributes: needs the reconstruction's kernel");
    const ParticleView& particles = *input.particles;
    const std::vector<const AttributeView*> sources = select(particles);
    if (sources.empty()) {
      ctx.warn("transfer_attributes: the particles have no float attributes to transfer");
      return;
    }
    if (mesh.vertices.empty()) return;

    // Interleave all requested components per particle, as floats: one gather per neighbour.
    std::size_t width = 0;
    for (const AttributeView* a : sources) width += static_cast<std::size_t>(a->components);
    const std::size_t n = particles.size();
    std::vector<float> packed(n * width);
    parallel_for(n, ctx, [&](std::size_t j) {
      std::size_t c0 = 0;
      for (const AttributeView* a : sources) {
        for (int c = 0; c < a->components; ++c) packed[j * width + c0 + static_cast<std::size_t>(c)] = static_cast<float>(a->value(j, c));
        c0 += static_cast<std::size_t>(a->components);
      }
    });

    const kernels::KernelTable& W = *input.kernel;
    const PointGrid grid(particles.positions, W.support());
    const std::vector<float> rho = particle_densities(input, grid, ctx);
    std::vector<float> out(mesh.vertices.size() * width);
    std::atomic<std::size_t> outside{0};
    parallel_for(mesh.vertices.size(), ctx, [&](std::size_t v) {
      constexpr std::size_t kStack = 32;
      double stack_sum[kStack];
      std::vector<double> heap_sum;
      double* sum = stack_sum;
      if (width > kStack) heap_sum.resize(width), sum = heap_sum.data();
      std::fill(sum, sum + width, 0.0);
      double total = 0;
      grid.for_each_within(mesh.vertices[v], W.support(), [&](std::uint32_t j, float d2) {
        if (!(rho[j] > 0)) return;
        const double w = W.value_within_support(d2) / rho[j];
        total += w;
        const float* a = &packed[j * width];
        for (std::size_t c = 0; c < width; ++c) sum[c] += w * a[c];
      });
      float* dst = &out[v * width];
      if (total > 0) {
        for (std::size_t c = 0; c < width; ++c) dst[c] = static_cast<float>(sum[c] / total);
        return;
      }
      // No particle within the support (a vertex moved away by smoothing, or spray): nearest one.
      outside.fetch_add(1, std::memory_order_relaxed);
      const long long j = grid.nearest(mesh.vertices[v]);
      for (std::size_t c = 0; c < width; ++c) dst[c] = j >= 0 ? packed[static_cast<std::size_t>(j) * width + c] : 0.0f;
    });
    if (outside > 0)
      ctx.warn("transfer_attributes: " + std::to_string(outside.load()) +
               " vertices have no particle within the kernel support; they got the nearest particle's values");

    std::size_t c0 = 0;
    for (const AttributeView* a : sources) {
      Attribute result;
      result.name = a->name;
      result.type = ScalarType::Float32;
      result.components = a->components;
      const auto c = static_cast<std::size_t>(a->components);
      result.floats.resize(mesh.vertices.size() * c);
      for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
        std::copy_n(&out[v * width + c0], c, &result.floats[v * c]);
      c0 += c;
      std::erase_if(mesh.attributes, [&](const Attribute& m) { return m.name == result.name; });
      mesh.attributes.push_back(std::move(result));
    }
  }

 private:
  std::vector<const AttributeView*> select(const ParticleView& particles) const {
    std::vector<const AttributeView*> out;
    if (all_) {
      for (const AttributeView& a : particles.attributes)
        if (a.type == ScalarType::Float32 && a.size() == particles.size()) out.push_back(&a);
      return out;
    }
    for (const std::string& name : names_) {
      const AttributeView* a = particles.attribute(name);
      if (!a) {
        std::vector<std::string> available;
        for (const AttributeView& b : particles.attributes) available.push_back(b.name);
        throw InvalidInput("transfer_attributes: the particles have no attribute \"" + name + "\"; they have: " +
                           (available.empty() ? std::string("none") : join_names(available)));
      }
      if (a->size() != particles.size())
        throw InvalidInput("transfer_attributes: attribute \"" + name + "\" has " + std::to_string(a->size()) +
                           " values for " + std::to_string(particles.size()) + " particles");
      out.push_back(a);
    }
    return out;
  }

  bool all_;
  std::vector<std::string> names_;
};

}  // namespace

std::unique_ptr<PostStep> make_transfer_attributes(config::ParamReader& reader) {
  const std::vector<std::string> names = reader.string_list(
      "attributes", {"all"}, "all", {},
      "particle attributes to interpolate onto the vertices: a list of names, or \"all\" for every float "
      "attribute (integer attributes such as ids only when named)");
  if (names.size() == 1 && names[0] == "all") return std::make_unique<TransferAttributes>(true, std::vector<std::string>{});
  return std::make_unique<TransferAttributes>(false, names);
}

}  // namespace surfrec::post::detail
