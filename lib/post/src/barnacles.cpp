// Barnacle decimation (splashsurf's --decimate-barnacles). Where the surface passes a grid point
// nearly along a grid plane, Marching Cubes leaves a small star: a vertex of valence 4 whose four
// neighbours (on the four edges of the plane around the grid point) have valence 5 each and are
// joined to each other around it. The star's twelve triangles are tiny and badly shaped, and the
// umbrella operator of Laplacian smoothing pulls its low-valence centre out of the surface, which
// grows a visible bump, a "barnacle". This step collapses the four neighbours into the centre (it
// keeps its position), replacing the twelve triangles by four; it is our reading of splashsurf's
// help and of what its option changes on real meshes (it removes exactly these stars there).
// Every collapse is checked (local_collapse.hpp), so a closed manifold stays closed and manifold.
// The stars are found in parallel; they are rare (about 1 in 10^4 vertices), so they are collapsed
// one after the other.
#include <algorithm>

#include "local_collapse.hpp"
#include "mesh_util.hpp"
#include "post_detail.hpp"

namespace surfrec::post::detail {
namespace {

// A valence-4 vertex whose neighbours all have valence 5 and form a cycle around it.
bool is_star_centre(const VertexGraph& g, std::uint32_t v) {
  auto valence = [&](std::uint32_t u) { return g.offsets[u + 1] - g.offsets[u]; };
  if (valence(v) != 4) return false;
  for (std::uint64_t k = g.offsets[v]; k < g.offsets[v + 1]; ++k)
    if (valence(g.neighbors[k]) != 5) return false;
  return true;
}

class Barnacles final : public PostStep {
 public:
  explicit Barnacles(long long max_iterations) : max_iterations_(max_iterations) {}
  std::string name() const override { return "barnacles"; }

  void apply(TriangleMesh& mesh, const PostInput&, Context& ctx) const override {
    check_indices(mesh, "barnacles");
    require_no_quads(mesh, "barnacles");
    if (mesh.triangles.empty()) return;
    for (long long it = 0; it < max_iterations_; ++it) {
      const VertexGraph graph = build_vertex_graph(mesh, ctx);
      std::vector<char> centre(graph.size(), 0);
      parallel_for(graph.size(), ctx, [&](std::size_t v) { centre[v] = is_star_centre(graph, static_cast<std::uint32_t>(v)); });
      if (std::find(centre.begin(), centre.end(), 1) == centre.end()) break;
      CollapsibleMesh cm(mesh, ctx);
      std::size_t collapses = 0;
      for (std::uint32_t v = 0; v < graph.size(); ++v) {
        if (!centre[v]) continue;
        const std::vector<std::uint32_t> ring = cm.neighbors(v);
        const bool still_star = ring.size() == 4 && std::all_of(ring.begin(), ring.end(), [&](std::uint32_t u) {
          return cm.triangle_count(u) == 5;
        });
        if (!still_star) continue;  // a neighbouring star changed it
        for (std::uint32_t u : ring) collapses += cm.try_collapse(v, u, cm.position(v));
      }
      cm.finish();
      ctx.advance(1);
      if (collapses == 0) break;
    }
  }

 private:
  long long max_iterations_;
};

}  // namespace

std::unique_ptr<PostStep> make_barnacles(config::ParamReader& reader) {
  const long long max_iterations =
      reader.integer("max_iterations", 3, 1, 100, "passes; a pass looks for the stars the previous one left or made");
  return std::make_unique<Barnacles>(max_iterations);
}

}  // namespace surfrec::post::detail
