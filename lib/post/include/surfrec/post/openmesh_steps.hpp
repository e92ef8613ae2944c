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
/// - `decimate`: quadric-error edge collapses (OpenMesh Decimater) down to `ratio` of the triangles
///   or to `triangles`, never moving the surface farther than `max_error` cube sizes from the
///   original vertices; `aspect_ratio` and `normal_deviation` keep the triangles well shaped.
///   Collapses that would break the topology are refused, so a closed manifold stays one.
/// - `cleanup`: merges vertices closer than `merge_distance` cube sizes, drops triangles that repeat
///   a vertex and duplicate triangles, and optionally removes connected components with fewer than
///   `min_triangles` triangles or a volume below `min_volume` particle volumes (2r)³ (off by
///   default: spray is kept).
/// - `transfer_attributes`: particle attributes (`"attributes"`: a list of names, or `"all"` for
///   every float attribute) interpolated onto the mesh vertices with the reconstruction's kernel,
///   A(v) = Σ_j A_j W(v − x_j)/ρ_j / Σ_j W(v − x_j)/ρ_j, and stored as mesh attributes, which the
///   `.vtk` and `.ply` writers write out.
///
/// Steps that move vertices recompute the vertex normals as area-weighted face normals afterwards.

#include "surfrec/core/registry.hpp"
#include "surfrec/post/post_step.hpp"

namespace surfrec::post {

/// \brief Adds the steps "laplacian", "taubin", "decimate", "cleanup" and "transfer_attributes"
/// to `registry` (normally post_step_registry()).
///
/// Call once at start-up, before building settings from a configuration. Also silences
/// OpenMesh's own console output, since the library never prints.
/// \ingroup post
void register_post_steps(Registry<PostStep>& registry);

}  // namespace surfrec::post
