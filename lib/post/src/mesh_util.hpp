#pragma once
// Array-level mesh helpers shared by the post-processing steps: vertex adjacency in CSR form,
// compaction that carries normals and attributes along, and a cancellable parallel loop.

#include <algorithm>
#include <atomic>
#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::post::detail {

/// Neighbours of vertex v: neighbors[offsets[v]] … neighbors[offsets[v+1]−1], each once, sorted.
struct VertexGraph {
  std::vector<std::uint64_t> offsets{0};
  std::vector<std::uint32_t> neighbors;
  std::size_t size() const { return offsets.size() - 1; }
};

/// The edge graph of the mesh's vertices (vertices in no cell have no neighbours); a quad joins
/// each corner to its two neighbours along the sides, not across the diagonal.
VertexGraph build_vertex_graph(const TriangleMesh& mesh, Context& ctx);

/// Replaces vertices, normals and every vertex attribute by their values at `old_index`, in that
/// order (triangles and quads are left alone: the caller has already renumbered them).
void gather_vertices(TriangleMesh& mesh, std::span<const std::uint32_t> old_index);

/// Drops vertices no triangle or quad uses, renumbering the triangles and quads.
void remove_unreferenced_vertices(TriangleMesh& mesh);

/// Throws InvalidInput naming `step` if a triangle or quad refers to a vertex that does not exist.
void check_indices(const TriangleMesh& mesh, const std::string& step);

/// Throws InvalidInput("<step>: the mesh has quads; run \"quads\" as the last step") if the mesh
/// has quads: the check of every step that edits triangles and knows nothing of quads.
void require_no_quads(const TriangleMesh& mesh, const std::string& step);

/// f(i) for i in [0, n) on all OpenMP threads, `chunk` indices at a time (smaller chunks for
/// costlier f); polls ctx between chunks and throws Cancelled afterwards if it was cancelled.
/// f must not throw.
template <class F>
void parallel_for(std::size_t n, Context& ctx, F&& f, std::size_t chunk = 2048) {
  const std::size_t kChunk = std::max<std::size_t>(chunk, 1);
  const auto chunks = static_cast<std::int64_t>((n + kChunk - 1) / kChunk);
  std::atomic<bool> stop{false};
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t c = 0; c < chunks; ++c) {
    if (stop.load(std::memory_order_relaxed)) continue;
    if (ctx.cancelled()) {
      stop.store(true, std::memory_order_relaxed);
      continue;
    }
    const std::size_t first = static_cast<std::size_t>(c) * kChunk, last = std::min(n, first + kChunk);
    for (std::size_t i = first; i < last; ++i) f(i);
  }
  ctx.throw_if_cancelled();
}

}  // namespace surfrec::post::detail
