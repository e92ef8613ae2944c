// Marching Cubes mesh clean-up by vertex snapping, after the mesh displacement of Moore & Warren
// (1991, "Mesh displacement: an improved contouring method for trivariate data") and splashsurf's
// --mesh-cleanup. Marching Cubes puts a vertex on every grid edge the surface crosses; where the
// surface passes close to a grid point, the vertices on the edges around that point lie close
// together and the triangles between them are slivers. Each vertex within `snap_distance` cube
// sizes of the nearer end point of its edge is assigned to that grid point, and the vertices of a
// grid point are merged into one by edge collapses along the mesh edges between them (placed at
// their mean, or on the grid point); the slivers between them vanish.
//
// Grid points are found from the vertices themselves: surfrec's lattice is anchored at the world
// origin (grid point (i, j, k) at (i, j, k)·cube_size), so a Marching Cubes vertex has two
// coordinates on grid planes and the third between two of them. Vertices that are not on a grid
// edge (the mesh was smoothed or decimated before) are left alone.
//
// Every merge is a sequence of checked edge collapses (local_collapse.hpp): a merge that would
// break the disc around the grid point, make an edge non-manifold or turn a triangle over is
// refused and those vertices stay apart. Grid points four or more cells apart touch disjoint parts
// of the mesh, so the grid points of one of the 64 classes (i mod 4, j mod 4, k mod 4) are merged
// in parallel.
#include <algorithm>
#include <array>
#include <atomic>
#include <cfloat>
#include <cmath>
#include <utility>

#include "local_collapse.hpp"
#include "mesh_util.hpp"
#include "post_detail.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {
namespace {

enum class Placement { Mean, GridPoint };

struct McCleanupParams {
  double snap_distance = 0.5;  // cube sizes, in [0, 0.5]
  long long max_iterations = 5;
  Placement placement = Placement::Mean;
};

using GridPoint = std::array<std::int64_t, 3>;

/// The grid point vertex `p` snaps to, if it lies on a grid edge within `snap` cubes of it.
bool snap_point(Vec3f p, double cube, double snap, GridPoint& out) {
  int on_planes = 0;
  double off = 0;  // distance to the grid point along the free axis, in cubes
  for (int a = 0; a < 3; ++a) {
    const double q = static_cast<double>(p[a]) / cube;
    if (!(std::abs(q) < 4e15)) return false;
    const double r = std::round(q);
    const double d = std::abs(q - r);
    const double tolerance = 2e-6 + 8 * FLT_EPSILON * std::abs(q);  // float rounding of i·cube
    if (d <= tolerance) ++on_planes;
    else off = std::max(off, d);
    out[static_cast<std::size_t>(a)] = static_cast<std::int64_t>(r);
  }
  return on_planes >= 2 && off <= snap;
}

// Sorts the vertices by their grid point (then by index): through 64-bit keys of the points'
// offsets from the lowest one where they fit in 21 bits an axis, else comparing the points.
void sort_by_grid_point(std::vector<std::uint32_t>& members, const std::vector<GridPoint>& point) {
  if (members.empty()) return;
  GridPoint lo = point[members[0]], hi = lo;
  for (std::uint32_t v : members)
    for (std::size_t a = 0; a < 3; ++a) lo[a] = std::min(lo[a], point[v][a]), hi[a] = std::max(hi[a], point[v][a]);
  constexpr std::int64_t kSpan = 1 << 21;
  if (hi[0] - lo[0] >= kSpan || hi[1] - lo[1] >= kSpan || hi[2] - lo[2] >= kSpan) {
    std::sort(members.begin(), members.end(), [&](std::uint32_t a, std::uint32_t b) {
      return point[a] != point[b] ? point[a] < point[b] : a < b;
    });
    return;
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(members.size());
  for (std::size_t i = 0; i < members.size(); ++i) {
    const GridPoint& g = point[members[i]];
    keyed[i] = {static_cast<std::uint64_t>(g[0] - lo[0]) << 42 | static_cast<std::uint64_t>(g[1] - lo[1]) << 21 |
                    static_cast<std::uint64_t>(g[2] - lo[2]),
                members[i]};
  }
  std::sort(keyed.begin(), keyed.end());
  for (std::size_t i = 0; i < members.size(); ++i) members[i] = keyed[i].second;
}

// Grid points merged per parallel chunk: a merge takes microseconds, and a class of grid points
// has hundreds to thousands of them.
constexpr std::size_t kClustersAtATime = 32;

struct Cluster {
  GridPoint point;
  std::uint32_t first, last;  // range in the sorted member list
};

class McCleanup final : public PostStep {
 public:
  explicit McCleanup(McCleanupParams p) : p_(p) {}
  std::string name() const override { return "mc_cleanup"; }

  void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const override {
    check_indices(mesh, "mc_cleanup");
    require_no_quads(mesh, "mc_cleanup");
    if (mesh.triangles.empty() || p_.snap_distance <= 0) return;
    if (!(input.cube_size > 0)) throw InvalidInput("mc_cleanup: needs the cube size of the reconstruction");
    const double cube = input.cube_size;

    // 1. Which grid point each vertex snaps to (in parallel).
    const std::size_t n = mesh.vertices.size();
    std::vector<GridPoint> point(n);
    std::vector<char> snaps(n, 0), on_edge(n, 0);
    parallel_for(n, ctx, [&](std::size_t v) {
      on_edge[v] = snap_point(mesh.vertices[v], cube, 0.5, point[v]);
      snaps[v] = on_edge[v] && snap_point(mesh.vertices[v], cube, p_.snap_distance, point[v]);
    });
    const auto edge_vertices = static_cast<std::size_t>(std::count(on_edge.begin(), on_edge.end(), 1));
    if (2 * edge_vertices < n)
      ctx.warn("mc_cleanup: only " + std::to_string(edge_vertices) + " of " + std::to_string(n) +
               " vertices lie on grid edges of cube size " + std::to_string(cube) +
               "; the step is meant for the raw Marching Cubes mesh (put it before smoothing and decimation)");

    // 2. Grid points with two or more vertices, grouped by class (i mod 4, j mod 4, k mod 4).
    std::vector<std::uint32_t> members;
    for (std::uint32_t v = 0; v < n; ++v)
      if (snaps[v]) members.push_back(v);
    sort_by_grid_point(members, point);
    std::array<std::vector<Cluster>, 64> classes;
    for (std::size_t s = 0; s < members.size();) {
      std::size_t e = s + 1;
      while (e < members.size() && point[members[e]] == point[members[s]]) ++e;
      if (e - s > 1) {
        const GridPoint& g = point[members[s]];
        const auto c = static_cast<std::size_t>((g[0] & 3) | (g[1] & 3) << 2 | (g[2] & 3) << 4);
        classes[c].push_back({g, static_cast<std::uint32_t>(s), static_cast<std::uint32_t>(e)});
      }
      s = e;
    }
    if (std::all_of(classes.begin(), classes.end(), [](const auto& c) { return c.empty(); })) return;

    // 3. Merge, class by class, until nothing changes.
    CollapsibleMesh cm(mesh, ctx);
    std::vector<Vec3f> original = mesh.vertices;
    std::vector<std::uint32_t> weight(n, 1);  // original vertices merged into each vertex
    for (long long it = 0; it < p_.max_iterations; ++it) {
      std::atomic<std::size_t> merged{0};
      for (const auto& clusters : classes)
        parallel_for(
            clusters.size(), ctx,
            [&](std::size_t k) { merged += merge(cm, clusters[k], members, original, weight, cube); },
            kClustersAtATime);
      ctx.advance(1);
      if (merged == 0) break;
    }
    cm.finish();
  }

 private:
  // Merges what it can of one grid point's vertices; returns the number of collapses.
  // A collapsed vertex has no triangles left; the one it went into is still a member.
  std::size_t merge(CollapsibleMesh& cm, const Cluster& cluster, const std::vector<std::uint32_t>& members,
                    std::vector<Vec3f>& sum, std::vector<std::uint32_t>& weight, double cube) const {
    const Vec3f g{static_cast<float>(static_cast<double>(cluster.point[0]) * cube),
                  static_cast<float>(static_cast<double>(cluster.point[1]) * cube),
                  static_cast<float>(static_cast<double>(cluster.point[2]) * cube)};
    // Live members (a merged vertex keeps the index of one of them), and the locality that makes
    // the parallel classes safe: every vertex of their rings lies within 1.5 cubes of g (the ring
    // of a Marching Cubes vertex lies in the cells around g, and a ring vertex merged at its own
    // grid point moved at most half a cube), so grid points four cubes apart share no vertex.
    thread_local std::vector<std::uint32_t> live;
    live.clear();
    for (std::uint32_t s = cluster.first; s < cluster.last; ++s)
      if (cm.triangle_count(members[s]) > 0) live.push_back(members[s]);
    if (live.size() < 2) return 0;
    const float reach = static_cast<float>(1.5 * cube * (1 + 1e-4));
    thread_local std::vector<std::uint32_t> ring;  // kept between calls: no allocation per grid point
    for (std::uint32_t v : live) {
      cm.neighbors(v, ring);
      for (std::uint32_t u : ring) {
        const Vec3f d = cm.position(u) - g;
        if (std::max({std::abs(d.x), std::abs(d.y), std::abs(d.z)}) > reach) return 0;
      }
    }
    std::size_t collapses = 0;
    for (bool progress = true; progress && live.size() > 1;) {
      progress = false;
      for (std::size_t i = 0; i < live.size() && !progress; ++i) {
        const std::uint32_t a = live[i];
        cm.neighbors(a, ring);
        for (std::size_t j = 0; j < live.size() && !progress; ++j) {
          const std::uint32_t b = live[j];
          if (a == b) continue;
          if (std::find(ring.begin(), ring.end(), b) == ring.end()) continue;
          const std::uint32_t w = weight[a] + weight[b];
          const Vec3f mean = (sum[a] + sum[b]) * (1.0f / static_cast<float>(w));
          if (!cm.try_collapse(a, b, p_.placement == Placement::Mean ? mean : g)) continue;
          sum[a] = sum[a] + sum[b];
          weight[a] = w;
          live.erase(live.begin() + static_cast<std::ptrdiff_t>(j));
          ++collapses;
          progress = true;
        }
      }
    }
    return collapses;
  }

  McCleanupParams p_;
};

}  // namespace

std::unique_ptr<PostStep> make_mc_cleanup(config::ParamReader& reader) {
  McCleanupParams p;
  p.snap_distance = reader.number(
      "snap_distance", 0.5, 0, 0.5,
      "vertices closer than this to the nearer end of their grid edge, in cube sizes, are merged with the other "
      "vertices at that grid point (0.5, splashsurf's default: every vertex may snap; 0: off)");
  p.max_iterations = reader.integer("max_iterations", 5, 1, 100,
                                    "passes over the grid points; a later pass retries merges an earlier one refused");
  p.placement = reader.choice("placement", "mean", {"mean", "grid_point"},
                              "where merged vertices go: the mean of the merged vertices (on the surface), or the "
                              "grid point itself (every vertex moves at most snap_distance cubes)") == "grid_point"
                    ? Placement::GridPoint
                    : Placement::Mean;
  return std::make_unique<McCleanup>(p);
}

}  // namespace surfrec::post::detail
