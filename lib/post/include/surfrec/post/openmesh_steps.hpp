#pragma once
/// \file
/// \brief The post-processing steps of the `surfrec::post` module (smoothing, decimation, cleanup,
/// attribute transfer) and the call that registers them.
///
/// A configuration lists steps under `"postprocess"`, run in the given order after extraction:
///
///     "postprocess": [
///       {"type": "cleanup", "params": {"min_volume": 1}},
///       {"type": "taubin", "params": {"iterations": 10}},
///       {"type": "decimate", "params": {"ratio": 0.25}},
///       {"type": "transfer_attributes", "params": {"attributes": ["velocity"]}}
///     ]
///
/// Every parameter is optional; lengths are in multiples of the cube size or of the particle
/// radius, like the rest of the configuration. The steps:
///
/// - `laplacian`: umbrella-operator smoothing x ← x + λ·w·(mean of neighbours − x), `iterations`
///   times (`iterations`, `lambda`). Shrinks the surface a little with every iteration.
/// - `taubin`: Taubin's λ|μ smoothing (a shrinking step λ > 0, then an inflating step μ < −λ),
///   which removes the Marching Cubes bumps while keeping the volume (`iterations`, `lambda`, `mu`).
/// - Both smoothers take `weighting`: `"uniform"`, or `"neighbor_count"`, where the per-vertex weight
///   w grows with the number of particles within the kernel support of the vertex, reaching 1 at
///   `full_weight_neighbors`: flat bulk regions are smoothed fully, thin sheets and droplets
///   (few particles nearby) less, so they do not shrink away.
/// - `decimate`: quadric-error edge collapses down to `ratio` of the triangles or to `triangles`,
///   never leaving an original vertex farther than `max_error` cube sizes from the result;
///   `aspect_ratio` keeps the triangles well shaped, `max_normal_flip` refuses folds. Collapses that
///   would break the topology are refused, so a closed manifold stays one. `method` picks the
///   implementation: `"qem"` (default), surfrec's own, which collapses edges cheapest first in
///   parallel over cache-sized tiles up to global cost thresholds; or `"openmesh"`, OpenMesh's
///   Decimater (about 15 times slower; also offers `normal_deviation`).
/// - `cleanup`: merges vertices closer than `merge_distance` cube sizes, drops triangles that repeat
///   a vertex and duplicate triangles, and optionally removes connected components with fewer than
///   `min_triangles` triangles or a volume below `min_volume` particle volumes (2r)³ (off by
///   default: spray is kept).
/// - `transfer_attributes`: particle attributes (`"attributes"`: a list of names, or `"all"` for
///   every float attribute) interpolated onto the mesh vertices with the reconstruction's kernel,
///   A(v) = Σ_j A_j W(v − x_j)/ρ_j / Σ_j W(v − x_j)/ρ_j, and stored as mesh attributes, which the
///   `.vtk` and `.ply` writers write out.
/// - `clip_box`: the mesh bounding box of splashsurf's `--mesh-aabb-min/max`, in world units:
///   `min` and `max` ([x, y, z]; null or [] leaves that side unbounded) bound a closed box. Every
///   triangle with a vertex outside it is removed (the mesh is then open along the box), and so are
///   the vertices no triangle uses, carrying normals and attributes along. With `clamp_vertices`
///   (splashsurf's `--mesh-aabb-clamp-verts`) no triangle is removed: each vertex outside is moved
///   to the nearest point of the box (coordinate-wise clamping), and the vertices of the triangles
///   around it get area-weighted face normals (a vertex whose faces all became degenerate keeps its
///   normal). Attributes are left as they are.
/// - `mc_cleanup` (splashsurf's `--mesh-cleanup`, after Moore & Warren 1991): every raw Marching
///   Cubes vertex within `snap_distance` cube sizes (0–0.5, default 0.5 = splashsurf's "no limit")
///   of the nearer end of its grid edge is assigned to that grid point, and the vertices of a grid
///   point are merged by checked edge collapses, placed at their mean or (`placement`:
///   `"grid_point"`) on the grid point; the sliver triangles between them vanish. Merges that would
///   break the disc around the grid point or turn a triangle over are refused, so a closed
///   manifold stays one; `max_iterations` passes retry refused merges. Put it first: it only
///   recognises vertices still on grid edges.
/// - `barnacles` (splashsurf's `--decimate-barnacles`): collapses each valence-4 vertex whose four
///   neighbours have valence 5 (a 12-triangle star that Laplacian smoothing turns into a bump)
///   into 4 triangles, with the same checks (`max_iterations` passes).
/// - `laplacian`/`taubin` with `"weighting": "feature"`: splashsurf's `--mesh-smoothing-weights`
///   (Löschner et al. 2023): each particle's weighted neighbour count Σ(1 − d²/H²) interpolated to
///   the vertex and mapped to w = smootherstep(min(1, ñ/`feature_normalization`)), default 13.
///   Unlike `neighbor_count` (raw count at the vertex, linear ramp), spray and one-particle sheets
///   get w ≈ 0 and are not smoothed at all.
/// - `normals`: vertex normals from the faces (area-weighted), from the SPH colour field
///   (`"source": "sph"`, −∇S/|∇S|, splashsurf's `--sph-normals`) or the mesh's own (`"existing"`),
///   then `smoothing_iterations` passes n ← normalise(n + Σ neighbours) (`--normals-smoothing-iters`).
///   Put it last: later steps that move vertices recompute face normals.
/// - `quads` (splashsurf's `--generate-quads`): merges pairs of triangles sharing an edge into quads
///   (TriangleMesh::quads), best pairs first (quality: shortest / longest side), each triangle in
///   one quad at most, when all three of splashsurf's tests pass, d being the shared edge (the
///   quad's diagonal): every side within a factor `max_edge_diagonal_ratio` (default 1.75; and its
///   inverse) of d/√2, the side of the square over that diagonal; the two triangle normals at most
///   `max_normal_angle` degrees apart (10); every interior angle (at a corner: the two angles the
///   diagonal from it splits it into, added) at most `max_interior_angle` degrees (135). The quad
///   (v0, v1, v2, v3) has the shared edge as v0–v2, so its triangles (v0, v1, v2), (v0, v2, v3) are
///   the original ones: surface, volume and closedness are unchanged. Run it last: `cleanup`,
///   `decimate`, `mc_cleanup`, `barnacles` and `clip_box` refuse a mesh with quads (InvalidInput
///   "<step>: the mesh has quads; run "quads" as the last step"); `laplacian`, `taubin`, `normals`
///   and `transfer_attributes` only move vertices or set vertex data and work on quads (the
///   neighbours of a quad corner are its two sides' other ends, face normals count a quad as its
///   two triangles). `.vtk`, `.vtp` and `.ply` hold quads as 4-vertex polygons.
///
/// Steps that move vertices recompute the vertex normals as area-weighted face normals afterwards.

#include "surfrec/core/registry.hpp"
#include "surfrec/post/post_step.hpp"

namespace surfrec::post {

/// \brief Adds the steps "laplacian", "taubin", "decimate", "cleanup", "transfer_attributes",
/// "clip_box", "quads" (and the others listed above)
/// to `registry` (normally post_step_registry()).
///
/// Call once at start-up, before building settings from a configuration. OpenMesh itself is
/// loaded only when a `decimate` step with method "openmesh" first runs (a plugin, silenced:
/// the library never prints).
/// \ingroup post
void register_post_steps(Registry<PostStep>& registry);

}  // namespace surfrec::post
