#pragma once
// surfrec's own decimator: quadric-error edge collapses (Garland & Heckbert 1997) applied in
// passes of independent collapses, so a pass is a few linear sweeps over flat arrays instead of
// a priority queue over a half-edge structure.
//
// One pass:
//   1. incidence: the triangles of every vertex (CSR) and which vertices are regular, i.e. their
//      triangles form one consistently oriented closed fan. Only regular vertices are collapsed,
//      so boundaries and non-manifold places are never touched.
//   2. costs: every edge between two regular vertices gets its collapse cost and placement; the
//      cheapest edges still within the error bound are sorted.
//   3. collapses, cheapest first: an edge collapses when neither endpoint lies in the one-ring of
//      an earlier collapse of this pass and its own one-ring holds no earlier endpoint; so every
//      accepted collapse sees exactly the triangles the incidence lists, and the checks stay exact
//      without updating adjacency. The checks: the link condition (the endpoints share exactly the
//      two opposite vertices), no vertex left with fewer than three neighbours, no triangle normal
//      turned by more than the flip limit, no triangle made worse than the aspect-ratio limit.
//      The greedy sweep runs on parallel spatial tiles: a tile accepts only collapses whose
//      one-rings lie inside it; tile borders move between passes.
//   4. compaction: collapsed vertices are renumbered in the triangles, the two triangles of each
//      collapsed edge dropped.
//
// The error bound: every original vertex is filed under a triangle it lies within max_error of.
// A collapse re-files the original vertices of the triangles it changes onto the new fan and is
// refused when one of them finds no triangle within the bound, so every original vertex stays
// within max_error of the result (the one-sided Hausdorff distance of OpenMesh's ModHausdorff).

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
