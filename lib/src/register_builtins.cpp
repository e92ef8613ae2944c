// The one place where the built-in components are registered, keyed by their JSON "type".
#include "builtins.hpp"
#include "surfrec/post/post_step.hpp"

namespace surfrec {

namespace kernels {
Registry<Kernel>& kernel_registry() {
  static Registry<Kernel> registry = [] {
    Registry<Kernel> r;
    r.add("cubic_spline", "Monaghan's cubic spline M4 (spec eq. 4), support 2h", detail::make_cubic_spline_kernel);
    r.add("wendland_c2", "Wendland C2, support 2h", detail::make_wendland_c2_kernel);
    r.add("wendland_c4", "Wendland C4, support 2h", detail::make_wendland_c4_kernel);
    r.add("poly6", "Mueller et al. 2003 poly6, support 2h", detail::make_poly6_kernel);
    return r;
  }();
  return registry;
}
}  // namespace kernels

namespace neighbors {
Registry<NeighborSearch>& neighbor_search_registry() {
  static Registry<NeighborSearch> registry = [] {
    Registry<NeighborSearch> r;
    r.add("spatial_hash", "uniform grid, cell = search radius, hash map of occupied cells (spec 2.2)",
          detail::make_spatial_hash_search);
    r.add("sorted_grid", "particles sorted by cell along a Z-order curve, neighbours contiguous in memory",
          detail::make_sorted_grid_search);
    r.add("brute_force", "all pairs, O(N^2); for tests only", detail::make_brute_force_search);
    return r;
  }();
  return registry;
}
}  // namespace neighbors

namespace levelset {
Registry<LevelSet>& level_set_registry() {
  static Registry<LevelSet> registry = [] {
    Registry<LevelSet> r;
    r.add("sph", "SPH density level set, Phi = sum_j W/rho_j - c (spec eq. 12)", detail::make_sph_level_set);
    r.add("zhu_bridson", "Zhu & Bridson 2005 averaged-position distance field", detail::make_zhu_bridson_level_set);
    r.add("anisotropic",
          "Yu & Turk 2013 anisotropic kernels: each particle's kernel an ellipsoid shaped by its neighbours",
          detail::make_anisotropic_level_set);
    return r;
  }();
  return registry;
}
}  // namespace levelset

namespace recon {
Registry<SurfaceExtractor>& extractor_registry() {
  static Registry<SurfaceExtractor> registry = [] {
    Registry<SurfaceExtractor> r;
    r.add("marching_cubes", "Marching Cubes (Lorensen & Cline 1987) on the sparse grid", detail::make_marching_cubes);
    r.add("marching_tetrahedra", "six tetrahedra per cube (Freudenthal split); always manifold",
          detail::make_marching_tetrahedra);
    return r;
  }();
  return registry;
}
}  // namespace recon

namespace post {
Registry<PostStep>& post_step_registry() {
  static Registry<PostStep> registry;  // filled by the post-processing module, if linked
  return registry;
}
}  // namespace post

}  // namespace surfrec
