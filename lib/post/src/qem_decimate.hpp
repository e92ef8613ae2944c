#pragma once
// surfrec's own decimator: quadric-error half-edge collapses (Garland & Heckbert 1997), greedy in
// cost order, run in parallel on spatial tiles.
//
//   1. Set-up: the vertices renumbered cube by cube (a counting sort over a dense grid of cubes of
//      64 mean edge lengths) so each tile's data is contiguous; per vertex its triangles (CSR), a
//      flag for a closed, consistently oriented fan (only such regular vertices are collapsed, so
//      boundaries and non-manifold places are never touched) and its quadric (the planes of its
//      triangles weighted by area, each plane found once).
//   2. Phases on tiles: cubes whose side grows with the mean edge length (a tile keeps about 8000
//      triangles), the grid offset from the origin and shifted by half a tile from phase to phase.
//      Vertices with a neighbour in another tile are locked. A phase prices every edge in parallel,
//      takes as its threshold the cost of the (3 · wanted)-th cheapest (a histogram of the costs'
//      leading bits, then a selection in one bucket) and gives each tile a quota in proportion to
//      its edges under it; the tiles then collapse their edges cheapest first (a bucket queue) up
//      to the threshold and the quota. Phases stop when a tile set falls short of half its wish or
//      the last 10 % remain.
//   3. The rest in the global cost order on one thread, every edge priced in parallel first.
//   4. Compaction: dead triangles dropped, vertices no triangle uses removed.
//
// Each collapse gathers the live fans of its two vertices once and checks on them: exactly two
// shared triangles, the link condition (the endpoints share exactly the two opposite vertices), no
// vertex left with fewer than three neighbours, no triangle normal turned by more than the flip
// limit, no triangle made worse than the aspect-ratio limit, and the error bound below.
//
// The error bound: every original vertex is filed under a triangle it lies within max_error of.
// A collapse re-files the original vertices of the triangles it changes onto the new fan and is
// refused when one of them finds no triangle within the bound, so every original vertex stays
// within max_error of the result (the one-sided Hausdorff distance of OpenMesh's ModHausdorff).
// A half-edge collapse leaves the survivor's other triangles as they were, so only the points of
// the removed vertex's triangles are re-filed, each tried first on its own triangle's new shape.

#include <cstddef>

#include "surfrec/core/context.hpp"
#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::post::detail {

struct QemOptions {
  std::size_t target_triangles = 0;  ///< stop at or below this many triangles
  double max_error = 0;              ///< world units; 0: unlimited
  double aspect_ratio = 10;          ///< longest edge / its height; 0: off
  double max_normal_flip = 60;       ///< degrees
  bool half_edge = true;             ///< survivors stay at an endpoint; false: the quadric's optimum
};

struct QemResult {
  std::size_t passes = 0;
  std::size_t collapses = 0;
};

/// Decimates `mesh` in place (vertices compacted, attributes and normals carried along; normals
/// are recomputed by the caller). Cancellable through ctx.
QemResult decimate_qem(TriangleMesh& mesh, const QemOptions& options, Context& ctx);

}  // namespace surfrec::post::detail
