// The one place where the post-processing steps are registered, keyed by their JSON "type".
#include "post_detail.hpp"
#include "surfrec/post/openmesh_steps.hpp"

namespace surfrec::post {

void register_post_steps(Registry<PostStep>& registry) {
  registry.add("laplacian", "umbrella-operator Laplacian smoothing (shrinks a little per iteration)",
               detail::make_laplacian);
  registry.add("taubin", "Taubin lambda|mu smoothing: removes Marching Cubes bumps, keeps the volume",
               detail::make_taubin);
  registry.add("decimate", "quadric-error edge collapses to a triangle count or ratio (surfrec's parallel decimator or OpenMesh's)",
               detail::make_decimate);
  registry.add("cleanup", "merge duplicate vertices, drop degenerate triangles, optionally remove small components",
               detail::make_cleanup);
  registry.add("transfer_attributes", "SPH-interpolate particle attributes (velocity, density, ...) onto the vertices",
               detail::make_transfer_attributes);
  registry.add("mc_cleanup", "merge the Marching Cubes vertices crowding a grid point, dropping their sliver triangles",
               detail::make_mc_cleanup);
  registry.add("barnacles", "collapse the small Marching Cubes stars that Laplacian smoothing turns into bumps",
               detail::make_barnacles);
  registry.add("normals", "vertex normals from the faces or the SPH colour field, optionally smoothed",
               detail::make_normals);
  registry.add("clip_box", "mesh bounding box: remove triangles with a vertex outside, or clamp the vertices into it",
               detail::make_clip_box);
  registry.add("quads", "merge pairs of adjacent triangles into quads (splashsurf's --generate-quads); run it last",
               detail::make_quads);
}

}  // namespace surfrec::post
