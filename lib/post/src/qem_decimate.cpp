// Quadric-error decimation in passes of independent collapses; see qem_decimate.hpp.
#include "qem_decimate.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <memory>
#include <numbers>
#include <omp.h>
#include <utility>
#include <vector>

#if defined(__GLIBCXX__) && defined(_OPENMP) && !defined(__clang__)
#include <parallel/algorithm>
#endif

#include "mesh_util.hpp"

namespace surfrec::post::detail {
namespace {

// A parallel sort where libstdc++ has one (deterministic: every caller sorts plain integers or
// pairs of them, whose equal elements cannot be told apart).
template <class It>
void sort_keys(It first, It last) {
#if defined(__GLIBCXX__) && defined(_OPENMP) && !defined(__clang__)
  __gnu_parallel::sort(first, last);
#else
  std::sort(first, last);
#endif
}

using Triangle = std::array<std::uint32_t, 3>;
constexpr std::uint32_t kMaxFan = 48;  // vertices with more triangles are left alone
constexpr std::uint32_t kNone = 0xffffffffu;
constexpr int kMaxTilePhases = 6;

struct D3 {
  double x = 0, y = 0, z = 0;
};
D3 to_d3(Vec3f v) { return {v.x, v.y, v.z}; }
D3 operator-(D3 a, D3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
D3 operator+(D3 a, D3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
D3 operator*(D3 a, double s) { return {a.x * s, a.y * s, a.z * s}; }
double dot(D3 a, D3 b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
D3 cross(D3 a, D3 b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// Squared distance from p to the triangle (a, b, c): to its closest point, found by the Voronoi
// region of p (vertex, edge or face).
float point_triangle_distance_squared(Vec3f p, Vec3f a, Vec3f b, Vec3f c) {
  const Vec3f ab = b - a, ac = c - a, ap = p - a;
  const float d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) return squared_norm(ap);
  const Vec3f bp = p - b;
  const float d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) return squared_norm(bp);
  const float vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return squared_norm(ap - ab * (d1 / (d1 - d3)));
  const Vec3f cp = p - c;
  const float d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) return squared_norm(cp);
  const float vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return squared_norm(ap - ac * (d2 / (d2 - d6)));
  const float va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return squared_norm(bp - (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))));
  const float denom = va + vb + vc;
  if (!(denom > 0)) return std::min({squared_norm(ap), squared_norm(bp), squared_norm(cp)});
  const float v = vb / denom, w = vc / denom;
  return squared_norm(ap - ab * v - ac * w);
}

// E(p) = pᵀAp + 2bᵀp + c for the planes accumulated so far (A symmetric: xx xy xz yy yz zz).
struct Quadric {
  double xx = 0, xy = 0, xz = 0, yy = 0, yz = 0, zz = 0, bx = 0, by = 0, bz = 0, c = 0;

  void add_plane(D3 n, double d, double weight) {
    xx += weight * n.x * n.x, xy += weight * n.x * n.y, xz += weight * n.x * n.z;
    yy += weight * n.y * n.y, yz += weight * n.y * n.z, zz += weight * n.z * n.z;
    bx += weight * n.x * d, by += weight * n.y * d, bz += weight * n.z * d, c += weight * d * d;
  }
  Quadric& operator+=(const Quadric& q) {
    xx += q.xx, xy += q.xy, xz += q.xz, yy += q.yy, yz += q.yz, zz += q.zz;
    bx += q.bx, by += q.by, bz += q.bz, c += q.c;
    return *this;
  }
  D3 times(D3 p) const {
    return {xx * p.x + xy * p.y + xz * p.z, xy * p.x + yy * p.y + yz * p.z, xz * p.x + yz * p.y + zz * p.z};
  }
  double error(D3 p) const { return std::max(0.0, dot(p, times(p)) + 2 * (bx * p.x + by * p.y + bz * p.z) + c); }
};

Quadric operator+(Quadric a, const Quadric& b) { return a += b; }

struct Placement {
  double cost = 0;  // Q(p): the sum of squared distances to the merged planes
  D3 position;
};

// Half-edge collapse: the cheaper endpoint (vertices stay on the original surface).
Placement endpoint_placement(const Quadric& q, D3 u, D3 w) {
  const double eu = q.error(u), ew = q.error(w);
  return eu <= ew ? Placement{eu, u} : Placement{ew, w};
}

// The cheapest position on the segment u–w, or the unconstrained optimum when the quadric has
// full rank and the optimum lies near the edge (so flat regions do not send vertices far away).
Placement best_placement(const Quadric& q, D3 u, D3 w) {
  const D3 d = w - u;
  const double dad = dot(d, q.times(d));
  const D3 grad = q.times(u) + D3{q.bx, q.by, q.bz};
  double t = dad > 0 ? std::clamp(-dot(grad, d) / dad, 0.0, 1.0) : (q.error(u) <= q.error(w) ? 0.0 : 1.0);
  Placement best{q.error(u + d * t), u + d * t};

  const double c00 = q.yy * q.zz - q.yz * q.yz, c01 = q.xz * q.yz - q.xy * q.zz, c02 = q.xy * q.yz - q.xz * q.yy;
  const double det = q.xx * c00 + q.xy * c01 + q.xz * c02;
  const double scale = q.xx + q.yy + q.zz;
  if (std::abs(det) > 1e-3 * scale * scale * scale) {
    const double c11 = q.xx * q.zz - q.xz * q.xz, c12 = q.xy * q.xz - q.xx * q.yz, c22 = q.xx * q.yy - q.xy * q.xy;
    const D3 b{q.bx, q.by, q.bz};
    const D3 p{-(c00 * b.x + c01 * b.y + c02 * b.z) / det, -(c01 * b.x + c11 * b.y + c12 * b.z) / det,
               -(c02 * b.x + c12 * b.y + c22 * b.z) / det};
    const D3 off = p - (u + d * 0.5);
    if (dot(off, off) <= dot(d, d)) {
      const double e = q.error(p);
      if (e < best.cost) best = {e, p};
    }
  }
  return best;
}

// The triangles of every vertex (CSR) and whether its triangles form one closed, consistently
// oriented fan; `degree` is the fan size of regular vertices.
struct Incidence {
  std::vector<std::uint32_t> offsets, triangles;
  std::vector<std::uint8_t> regular;
  std::vector<std::uint32_t> degree;

  std::span<const std::uint32_t> of(std::uint32_t v) const {
    return {triangles.data() + offsets[v], triangles.data() + offsets[v + 1]};
  }
};

// (a, b) of triangle t seen from v: t = (v, a, b) up to rotation.
std::pair<std::uint32_t, std::uint32_t> opposite_edge(const Triangle& t, std::uint32_t v) {
  if (t[0] == v) return {t[1], t[2]};
  if (t[1] == v) return {t[2], t[0]};
  return {t[0], t[1]};
}

bool is_closed_fan(std::span<const std::uint32_t> fan, const std::vector<Triangle>& tris, std::uint32_t v) {
  const std::size_t k = fan.size();
  if (k < 3 || k > kMaxFan) return false;
  std::array<std::uint32_t, kMaxFan> a{}, b{};
  for (std::size_t i = 0; i < k; ++i) {
    const Triangle& t = tris[fan[i]];
    if ((t[0] == v) + (t[1] == v) + (t[2] == v) != 1) return false;
    std::tie(a[i], b[i]) = opposite_edge(t, v);
    if (a[i] == b[i]) return false;
  }
  // Follow b → the triangle whose a it is; a closed disc visits every triangle once.
  std::uint64_t visited = 0;
  std::size_t cur = 0;
  for (std::size_t step = 0; step < k; ++step) {
    if (visited & (1ull << cur)) return false;
    visited |= 1ull << cur;
    std::size_t next = k;
    for (std::size_t j = 0; j < k; ++j)
      if (a[j] == b[cur]) {
        if (next != k) return false;  // two triangles continue the fan: not a disc
        next = j;
      }
    if (next == k) return false;
    cur = next;
  }
  return cur == 0 && visited == (k == 64 ? ~0ull : (1ull << k) - 1);
}

Incidence build_incidence(const std::vector<Triangle>& tris, std::size_t vertex_count, Context& ctx) {
  Incidence inc;
  inc.offsets.assign(vertex_count + 1, 0);
  for (const Triangle& t : tris)
    for (std::uint32_t v : t) ++inc.offsets[v + 1];
  for (std::size_t v = 0; v < vertex_count; ++v) inc.offsets[v + 1] += inc.offsets[v];
  inc.triangles.resize(inc.offsets.back());
  std::vector<std::uint32_t> fill(inc.offsets.begin(), inc.offsets.end() - 1);
  for (std::size_t t = 0; t < tris.size(); ++t)
    for (std::uint32_t v : tris[t]) inc.triangles[fill[v]++] = static_cast<std::uint32_t>(t);
  inc.regular.assign(vertex_count, 0);
  inc.degree.assign(vertex_count, 0);
  parallel_for(vertex_count, ctx, [&](std::size_t v) {
    const auto fan = inc.of(static_cast<std::uint32_t>(v));
    inc.degree[v] = static_cast<std::uint32_t>(fan.size());
    inc.regular[v] = is_closed_fan(fan, tris, static_cast<std::uint32_t>(v));
  });
  return inc;
}

// Every vertex's quadric: the planes of its triangles weighted by half their area. Each
// triangle's plane is found once (its unit normal and weight kept in floats).
std::vector<Quadric> vertex_quadrics(const std::vector<Vec3f>& vertices, const std::vector<Triangle>& tris,
                                     const Incidence& inc, Context& ctx) {
  struct Plane {
    float nx, ny, nz, weight;  // weight 0: degenerate
  };
  std::vector<Plane> planes(tris.size());
  parallel_for(tris.size(), ctx, [&](std::size_t t) {
    const D3 a = to_d3(vertices[tris[t][0]]), b = to_d3(vertices[tris[t][1]]), c = to_d3(vertices[tris[t][2]]);
    const D3 n = cross(b - a, c - a);
    const double len = std::sqrt(dot(n, n));
    if (!(len > 0)) {
      planes[t] = {0, 0, 0, 0};
      return;
    }
    planes[t] = {static_cast<float>(n.x / len), static_cast<float>(n.y / len), static_cast<float>(n.z / len),
                 static_cast<float>(0.5 * len)};
  });
  std::vector<Quadric> q(vertices.size());
  parallel_for(vertices.size(), ctx, [&](std::size_t v) {
    const D3 x = to_d3(vertices[v]);
    for (std::uint32_t t : inc.of(static_cast<std::uint32_t>(v))) {
      const Plane& p = planes[t];
      if (!(p.weight > 0)) continue;
      const D3 unit{p.nx, p.ny, p.nz};
      q[v].add_plane(unit, -dot(unit, x), p.weight);
    }
  });
  return q;
}

// The current triangle list of every vertex. Lists start in the incidence CSR; a collapse
// writes the survivor's merged list into its tile's own arena, so tiles never write shared memory.
// Lists may hold dead triangles; readers skip them.
struct Fans {
  std::vector<std::uint32_t> base;
  std::vector<std::uint32_t> offset, count;
  std::vector<std::uint16_t> arena;  // 0: base, k: arenas[k − 1]
  std::vector<std::vector<std::uint32_t>> arenas;

  std::span<const std::uint32_t> of(std::uint32_t v) const {
    const std::uint32_t* data = arena[v] == 0 ? base.data() : arenas[arena[v] - 1u].data();
    return {data + offset[v], count[v]};
  }
};

// A monotone bucket queue of edges keyed by the leading 15 bits of the float cost (exponent
// and 7 mantissa bits, so buckets are 1 % wide): O(1) push and pop instead of a binary heap's
// cache misses. An edge cheaper than the current bucket joins the current bucket.
class EdgeQueue {
 public:
  struct Entry {
    std::uint32_t u, w;
    std::uint16_t version_u, version_w;
  };

  EdgeQueue() : buckets_(kBuckets) {}

  /// Empties the queue; the buckets keep their memory for the next tile.
  void clear() {
    for (std::size_t b = current_; b <= highest_; ++b) buckets_[b].clear();
    current_ = highest_ = size_ = 0;
  }

  static std::size_t bucket_of(float cost) {
    std::uint32_t bits;
    std::memcpy(&bits, &cost, sizeof bits);
    return std::min<std::size_t>(bits >> 16, kBuckets - 1);
  }

  /// The bucket the next pop() takes from (after skipping empty ones); kBuckets when empty.
  std::size_t next_bucket() {
    if (size_ == 0) return kBuckets;
    while (buckets_[current_].empty()) ++current_;
    return current_;
  }

  void push(float cost, const Entry& e) {
    const std::size_t b = std::max(bucket_of(cost), current_);
    buckets_[b].push_back(e);
    highest_ = std::max(highest_, b);
    ++size_;
  }

  bool pop(Entry& out) {
    if (size_ == 0) return false;
    while (buckets_[current_].empty()) ++current_;
    out = buckets_[current_].back();
    buckets_[current_].pop_back();
    --size_;
    return true;
  }

 private:
  static constexpr std::size_t kBuckets = 1u << 15;
  std::vector<std::vector<Entry>> buckets_;
  std::size_t current_ = 0, highest_ = 0, size_ = 0;
};

// Mesh state shared by the tiles: each tile writes only vertices and triangles of its own interior.
struct State {
  TriangleMesh& mesh;
  std::vector<Quadric> quadrics;
  Fans fans;
  std::vector<std::uint32_t> degree, version, tile;
  // With an error bound: the original vertex positions (a copy only where collapses move vertices;
  // half-edge collapses keep them in mesh.vertices), each filed under one triangle within the
  // bound (lists per triangle from first_point, linked through next_point).
  std::vector<Vec3f> moved_originals;
  const Vec3f& original(std::uint32_t v) const { return moved_originals.empty() ? mesh.vertices[v] : moved_originals[v]; }
  std::vector<std::uint32_t> first_point, next_point;
  std::vector<std::uint8_t> regular, locked, dead, alive;
};

struct EdgeCost {
  float cost;
  std::uint32_t u, w;
};

// One tile's greedy collapse loop over the edges between its unlocked vertices, cheapest first.
// Versions (wrapping at 16 bits) mark queue entries whose endpoint has changed since; a collapse
// is re-checked in full when taken, so a wrapped version can only cost order, never validity.
class TileDecimator {
 public:
  TileDecimator(State& s, const QemOptions& o, std::uint16_t arena) : s_(s), o_(o), arena_(arena) {
    cos_flip_ = std::cos(o.max_normal_flip * std::numbers::pi / 180);
    max_error_ = o.max_error > 0 ? static_cast<float>(o.max_error) : HUGE_VALF;
    max_error_squared_ = max_error_ * max_error_;
  }

  // Collapses until `to_remove` triangles are gone, the bound is reached or ctx is cancelled.
  // A refused collapse leaves the queue; when the queue runs dry before the target, every edge
  // is queued again (its neighbourhood may have changed since), as long as rounds make progress.
  std::size_t run(std::span<const std::uint32_t> vertices, std::size_t to_remove, const Context& ctx) {
    std::size_t removed = 0;
    for (int round = 0; round < kMaxRounds && removed < to_remove; ++round) {
      const std::size_t before = removed;
      queue_all(vertices);
      if (!drain(to_remove, removed, ctx)) break;
      if (removed - before < 1 + (to_remove - before) / 100) break;  // under 1 % of what is left: done
    }
    return removed;
  }

  // One pass over the given edges (costs already known), collapsing in cost order while the
  // cost stays within max_cost and fewer than to_remove triangles are gone.
  std::size_t run(std::span<const EdgeCost> edges, std::size_t to_remove, float max_cost, const Context& ctx) {
    queue_.clear();
    max_cost_ = max_cost;
    for (const EdgeCost& e : edges)
      queue_.push(e.cost, {e.u, e.w, static_cast<std::uint16_t>(s_.version[e.u]), static_cast<std::uint16_t>(s_.version[e.w])});
    std::size_t removed = 0;
    drain(to_remove, removed, ctx);
    max_cost_ = HUGE_VALF;
    return removed;
  }
 private:
  static constexpr int kMaxRounds = 8;

  // Pops and collapses; false when cancelled.
  bool drain(std::size_t to_remove, std::size_t& removed, const Context& ctx) {
    const std::size_t last_bucket = EdgeQueue::bucket_of(max_cost_);
    std::size_t polls = 0;
    EdgeQueue::Entry e;
    while (removed < to_remove && queue_.next_bucket() <= last_bucket && queue_.pop(e)) {
      if (++polls % 4096 == 0 && ctx.cancelled()) return false;
      if (static_cast<std::uint16_t>(s_.version[e.u]) != e.version_u ||
          static_cast<std::uint16_t>(s_.version[e.w]) != e.version_w)
        continue;
      if (collapse(e.u, e.w)) removed += 2;
    }
    return true;
  }

  // Every edge of the given vertices into the queue. The costs are found in parallel over
  // fixed runs of vertices and queued run by run, so the order does not depend on the threads.
  void queue_all(std::span<const std::uint32_t> vertices) {
    queue_.clear();
    constexpr std::size_t kRun = 4096;
    const std::size_t runs = (vertices.size() + kRun - 1) / kRun;
    std::vector<std::vector<EdgeCost>> found(runs);
#pragma omp parallel if (runs > 1)
    {
      std::vector<std::uint32_t> ring;
#pragma omp for schedule(dynamic, 1)
      for (std::int64_t r = 0; r < static_cast<std::int64_t>(runs); ++r) {
        const auto first = static_cast<std::size_t>(r) * kRun;
        for (std::size_t i = first; i < std::min(vertices.size(), first + kRun); ++i) {
          const std::uint32_t u = vertices[i];
          if (!s_.alive[u]) continue;
          neighbors(u, ring);
          for (std::uint32_t a : ring)
            if (a > u && !s_.locked[a]) {
              const double cost = place(u, a).cost;
              if (cost <= max_cost_) found[static_cast<std::size_t>(r)].push_back({static_cast<float>(cost), u, a});
            }
        }
      }
    }
    for (const auto& run : found)
      for (const EdgeCost& e : run)
        queue_.push(e.cost, {e.u, e.w, static_cast<std::uint16_t>(s_.version[e.u]), static_cast<std::uint16_t>(s_.version[e.w])});
  }

  void neighbors(std::uint32_t v, std::vector<std::uint32_t>& out) const {
    out.clear();
    for (std::uint32_t t : s_.fans.of(v))
      if (!s_.dead[t]) out.push_back(opposite_edge(s_.mesh.triangles[t], v).first);
  }

  Placement place(std::uint32_t u, std::uint32_t w) const {
    const Quadric q = s_.quadrics[u] + s_.quadrics[w];
    const D3 xu = to_d3(s_.mesh.vertices[u]), xw = to_d3(s_.mesh.vertices[w]);
    return o_.half_edge ? endpoint_placement(q, xu, xw) : best_placement(q, xu, xw);
  }

  void push(std::uint32_t u, std::uint32_t w) {
    const Placement p = place(u, w);
    if (p.cost > max_cost_) return;  // never taken in this run
    queue_.push(static_cast<float>(p.cost), {u, w, static_cast<std::uint16_t>(s_.version[u]),
                                             static_cast<std::uint16_t>(s_.version[w])});
  }

  // A live triangle t = (v, a, b) around a vertex v.
  struct Corner {
    std::uint32_t t, a, b;
  };

  // v's live triangles, gathered once per collapse for every check and the update.
  void live_fan(std::uint32_t v, std::vector<Corner>& out) const {
    out.clear();
    for (std::uint32_t t : s_.fans.of(v))
      if (!s_.dead[t]) {
        const auto [a, b] = opposite_edge(s_.mesh.triangles[t], v);
        out.push_back({t, a, b});
      }
  }

  static bool touches(const Corner& c, std::uint32_t v) { return c.a == v || c.b == v; }

  bool collapse(std::uint32_t u, std::uint32_t w) {
    const Placement p = place(u, w);
    const Vec3f target{static_cast<float>(p.position.x), static_cast<float>(p.position.y),
                       static_cast<float>(p.position.z)};
    if (o_.half_edge && target == s_.mesh.vertices[w]) std::swap(u, w);  // w survives where it is
    live_fan(u, fan_u_);
    std::uint32_t dying[2], opposite[2];
    int shared = 0;
    for (const Corner& c : fan_u_)
      if (touches(c, w)) {
        if (shared == 2) return false;
        dying[shared] = c.t;
        opposite[shared++] = c.a == w ? c.b : c.a;
      }
    if (shared != 2 || opposite[0] == opposite[1]) return false;
    live_fan(w, fan_w_);
    if (!link_condition(u, opposite)) return false;
    if (s_.degree[opposite[0]] <= 3 || s_.degree[opposite[1]] <= 3) return false;
    const std::uint32_t merged_degree = s_.degree[u] + s_.degree[w] - 4;
    if (merged_degree < 3 || merged_degree > kMaxFan) return false;
    // u's own triangles change shape only when u moves (in a half-edge collapse it stays); those
    // that stay must have an area, as shape_ok asks of every triangle.
    u_stays_ = target == s_.mesh.vertices[u];
    if (!(u_stays_ ? has_area(fan_u_, u, w) : shape_ok(fan_u_, u, w, target)) || !shape_ok(fan_w_, w, u, target))
      return false;
    if (max_error_ < HUGE_VALF && !points_within_bound(u, w, target)) return false;
    apply(u, w, dying, opposite, target);
    return true;
  }

  // A half-edge collapse of w into u leaves u where it is: u's triangles other than the two dying
  // ones keep their shape, so the original vertices filed under them stay within the bound there.
  bool keeps_shape(const Corner& around_u, std::uint32_t w) const { return u_stays_ && !touches(around_u, w); }

  // Every triangle of v's fan but those with `other` has a normal of non-zero length.
  bool has_area(const std::vector<Corner>& fan, std::uint32_t v, std::uint32_t other) const {
    const Vec3f pv = s_.mesh.vertices[v];
    for (const Corner& c : fan)
      if (!touches(c, other) && !(norm(cross(s_.mesh.vertices[c.a] - pv, s_.mesh.vertices[c.b] - pv)) > 0)) return false;
    return true;
  }

  // Every original vertex on a triangle around u or w that changes shape finds a triangle of the
  // new fan within the error bound; the assignments are kept in moved_ for apply().
  bool points_within_bound(std::uint32_t u, std::uint32_t w, Vec3f target) {
    fan_.clear();
    fan_ids_.clear();
    moved_.clear();
    for (const Corner& c : fan_u_)
      if (!touches(c, w)) fan_.push_back({target, s_.mesh.vertices[c.a], s_.mesh.vertices[c.b]}), fan_ids_.push_back(c.t);
    for (const Corner& c : fan_w_)
      if (!touches(c, u)) fan_.push_back({target, s_.mesh.vertices[c.a], s_.mesh.vertices[c.b]}), fan_ids_.push_back(c.t);
    auto refile = [&](std::uint32_t t) {
      // The triangle's own new shape is tried first (unless it dies).
      const auto own = static_cast<std::size_t>(std::find(fan_ids_.begin(), fan_ids_.end(), t) - fan_ids_.begin());
      for (std::uint32_t point = s_.first_point[t]; point != kNone; point = s_.next_point[point]) {
        const std::size_t k = nearby_triangle(s_.original(point), target, own);
        if (k == fan_.size()) return false;
        moved_.push_back({point, fan_ids_[k]});
      }
      return true;
    };
    for (const Corner& c : fan_u_)
      if (!keeps_shape(c, w) && !refile(c.t)) return false;
    for (const Corner& c : fan_w_)
      if (!touches(c, u) && !refile(c.t)) return false;
    return true;
  }

  // A triangle of fan_ within the bound of x (fan_.size() if none): every one has `target` as a
  // corner, so a point that near it is within the bound of any; else `own` first, then the rest.
  std::size_t nearby_triangle(Vec3f x, Vec3f target, std::size_t own) const {
    const std::size_t n = fan_.size();
    if (squared_norm(x - target) <= max_error_squared_) return own < n ? own : 0;
    auto within = [&](std::size_t k) {
      return point_triangle_distance_squared(x, fan_[k][0], fan_[k][1], fan_[k][2]) <= max_error_squared_;
    };
    if (own < n && within(own)) return own;
    for (std::size_t k = 0; k < n; ++k)
      if (k != own && within(k)) return k;
    return n;
  }

  // Re-files the original vertices of the changed triangles as points_within_bound() found them.
  void move_points(std::uint32_t w) {
    for (const Corner& c : fan_u_)
      if (!keeps_shape(c, w)) s_.first_point[c.t] = kNone;
    for (const Corner& c : fan_w_) s_.first_point[c.t] = kNone;
    for (const auto& [point, t] : moved_) {
      s_.next_point[point] = s_.first_point[t];
      s_.first_point[t] = point;
    }
  }

  // The endpoints share exactly the two opposite vertices (else the collapse pinches the surface).
  bool link_condition(std::uint32_t u, const std::uint32_t (&opposite)[2]) const {
    for (const Corner& cw : fan_w_) {
      const std::uint32_t a = cw.a;
      if (a == u || a == opposite[0] || a == opposite[1]) continue;
      for (const Corner& cu : fan_u_)
        if (cu.a == a) return false;
    }
    return true;
  }

  // The surviving triangles of v's fan with v moved to `target`: none turns by more than the flip
  // limit or ends up both worse than before and beyond the aspect-ratio limit.
  bool shape_ok(const std::vector<Corner>& fan, std::uint32_t v, std::uint32_t other, Vec3f target) const {
    const Vec3f pv = s_.mesh.vertices[v];
    for (const Corner& c : fan) {
      if (touches(c, other)) continue;
      const Vec3f pa = s_.mesh.vertices[c.a], pb = s_.mesh.vertices[c.b];
      const Vec3f n_old = cross(pa - pv, pb - pv), n_new = cross(pa - target, pb - target);
      const float len_old = norm(n_old), len_new = norm(n_new);
      if (!(len_new > 0)) return false;
      if (dot(n_old, n_new) < static_cast<float>(cos_flip_) * len_old * len_new) return false;
      if (o_.aspect_ratio > 0) {
        const float aspect_new = longest_squared(target, pa, pb) / len_new;
        if (aspect_new > o_.aspect_ratio && !(len_old > 0 && aspect_new <= longest_squared(pv, pa, pb) / len_old))
          return false;
      }
    }
    return true;
  }

  static float longest_squared(Vec3f a, Vec3f b, Vec3f c) {
    return std::max({squared_norm(b - a), squared_norm(c - b), squared_norm(a - c)});
  }

  void apply(std::uint32_t u, std::uint32_t w, const std::uint32_t (&dying)[2], const std::uint32_t (&opposite)[2],
             Vec3f target) {
    auto& tris = s_.mesh.triangles;
    if (!s_.first_point.empty()) move_points(w);
    s_.dead[dying[0]] = s_.dead[dying[1]] = 1;
    merged_.clear();
    ring_.clear();
    for (const Corner& c : fan_u_)
      if (!touches(c, w)) merged_.push_back(c.t), ring_.push_back(c.a);
    for (const Corner& c : fan_w_) {
      if (touches(c, u)) continue;
      for (std::uint32_t& x : tris[c.t])
        if (x == w) x = u;
      merged_.push_back(c.t);
      ring_.push_back(c.a);
    }
    auto& arena = s_.fans.arenas[arena_ - 1u];
    s_.fans.arena[u] = arena_;
    s_.fans.offset[u] = static_cast<std::uint32_t>(arena.size());
    s_.fans.count[u] = static_cast<std::uint32_t>(merged_.size());
    arena.insert(arena.end(), merged_.begin(), merged_.end());
    s_.mesh.vertices[u] = target;
    s_.quadrics[u] += s_.quadrics[w];
    s_.degree[u] = static_cast<std::uint32_t>(merged_.size());
    --s_.degree[opposite[0]];
    --s_.degree[opposite[1]];
    s_.alive[w] = 0;
    ++s_.version[u];
    ++s_.version[w];
    for (std::uint32_t a : ring_)
      if (!s_.locked[a]) push(std::min(u, a), std::max(u, a));
  }

  State& s_;
  const QemOptions& o_;
  std::uint16_t arena_;
  double cos_flip_ = 0;
  float max_error_ = 0, max_error_squared_ = 0;
  EdgeQueue queue_;
  float max_cost_ = HUGE_VALF;
  std::vector<std::uint32_t> merged_, ring_;
  std::vector<Corner> fan_u_, fan_w_;
  bool u_stays_ = false;  // this collapse leaves u where it is
  std::vector<std::array<Vec3f, 3>> fan_;
  std::vector<std::uint32_t> fan_ids_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> moved_;  // original vertex, its new triangle
};

State make_state(TriangleMesh& mesh, bool track_originals, bool half_edge, Context& ctx) {
  Incidence inc = build_incidence(mesh.triangles, mesh.vertices.size(), ctx);
  State s{mesh, vertex_quadrics(mesh.vertices, mesh.triangles, inc, ctx), {}, {}, {}, {}, {}, {}, {}, {}, {}, {}, {}};
  const std::size_t n = mesh.vertices.size();
  s.fans.offset.assign(inc.offsets.begin(), inc.offsets.end() - 1);
  s.fans.count = inc.degree;
  s.fans.arena.assign(n, 0);
  s.fans.arenas.resize(static_cast<std::size_t>(omp_get_max_threads()));
  for (auto& arena : s.fans.arenas) arena.reserve(4 * mesh.triangles.size() / s.fans.arenas.size());
  s.fans.base = std::move(inc.triangles);
  s.degree = std::move(inc.degree);
  s.regular = std::move(inc.regular);
  s.version.assign(n, 0);
  if (track_originals) {  // every vertex filed under its first triangle
    if (!half_edge) s.moved_originals = mesh.vertices;
    s.next_point.assign(n, kNone);
    s.first_point.assign(mesh.triangles.size(), kNone);
    for (std::size_t v = 0; v < n; ++v) {
      const auto fan = s.fans.of(static_cast<std::uint32_t>(v));
      if (fan.empty()) continue;
      s.next_point[v] = s.first_point[fan[0]];
      s.first_point[fan[0]] = static_cast<std::uint32_t>(v);
    }
  }
  s.dead.assign(mesh.triangles.size(), 0);
  s.alive.assign(n, 1);
  return s;
}

// Mean edge length over a sample of the triangles.
double mean_edge_length(const TriangleMesh& mesh) {
  const std::size_t step = std::max<std::size_t>(1, mesh.triangles.size() / 4096);
  double sum = 0;
  std::size_t count = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); t += step, ++count)
    sum += norm(mesh.vertices[mesh.triangles[t][1]] - mesh.vertices[mesh.triangles[t][0]]);
  return count > 0 ? sum / static_cast<double>(count) : 0;
}

// The cube of p (of side `size`, the grid shifted by `shift`) as one 63-bit key of three 21-bit
// coordinates, offset by 2^20 and wrapping beyond: keys sort like the cubes in x, y, z order.
std::uint64_t cube_key(Vec3f p, double size, double shift) {
  auto axis = [&](float x) { return static_cast<std::uint64_t>(std::floor((x + shift) / size) + (1 << 20)) & 0x1fffff; };
  return axis(p.x) << 42 | axis(p.y) << 21 | axis(p.z);
}

// The cube (of side `size`, the grid shifted by `shift`) of every point, numbered in x, y, z order
// over the points' bounding box, so the numbers sort like the cubes' coordinates; `cells` is the
// box's cube count. Empty when the box holds more than about two cubes a point (scattered input)
// or a coordinate is not finite or far out: the callers sort coordinates then.
std::vector<std::uint32_t> dense_cells(const std::vector<Vec3f>& points, double size, double shift, std::size_t& cells) {
  const std::size_t n = points.size();
  cells = 0;
  if (n == 0) return {};
  auto coordinate = [&](float x) { return static_cast<std::int64_t>(std::floor((x + shift) / size)); };
  double lo_q[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi_q[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL};
  for (const Vec3f& p : points)
    for (int a = 0; a < 3; ++a) {
      const double q = std::floor((p[a] + shift) / size);
      if (!(std::abs(q) < 1e15)) return {};  // NaN, infinite or far out: no int64 cube index
      lo_q[a] = std::min(lo_q[a], q), hi_q[a] = std::max(hi_q[a], q);
    }
  const std::int64_t lo[3] = {static_cast<std::int64_t>(lo_q[0]), static_cast<std::int64_t>(lo_q[1]),
                              static_cast<std::int64_t>(lo_q[2])};
  const std::int64_t hi[3] = {static_cast<std::int64_t>(hi_q[0]), static_cast<std::int64_t>(hi_q[1]),
                              static_cast<std::int64_t>(hi_q[2])};
  const double box = static_cast<double>(hi[0] - lo[0] + 1) * static_cast<double>(hi[1] - lo[1] + 1) *
                     static_cast<double>(hi[2] - lo[2] + 1);
  if (!(box <= 2.0 * static_cast<double>(n) + 4096) || box >= 4294967295.0) return {};
  const auto ny = static_cast<std::uint64_t>(hi[1] - lo[1] + 1), nz = static_cast<std::uint64_t>(hi[2] - lo[2] + 1);
  cells = static_cast<std::size_t>(box);
  std::vector<std::uint32_t> cell(n);
  for (std::size_t v = 0; v < n; ++v) {
    const Vec3f p = points[v];
    cell[v] = static_cast<std::uint32_t>((static_cast<std::uint64_t>(coordinate(p.x) - lo[0]) * ny +
                                          static_cast<std::uint64_t>(coordinate(p.y) - lo[1])) * nz +
                                         static_cast<std::uint64_t>(coordinate(p.z) - lo[2]));
  }
  return cell;
}

// Cubes of side `size` (shifted by `shift`), numbered densely: one phase's tiles, from the vertex
// positions at its start (a partition is all the tiles need, wherever collapses move vertices).
struct Tiling {
  std::vector<std::uint32_t> tile;
  std::size_t count = 0;
};

Tiling make_tiling(const std::vector<Vec3f>& vertices, double size, double shift, Context& ctx) {
  const std::size_t n = vertices.size();
  Tiling t;
  std::size_t cells = 0;
  if (std::vector<std::uint32_t> cell = dense_cells(vertices, size, shift, cells); !cell.empty()) {
    std::vector<std::uint32_t> number(cells, kNone);
    for (std::uint32_t c : cell) number[c] = 0;
    for (std::uint32_t& k : number)
      if (k == 0) k = static_cast<std::uint32_t>(t.count++);
    t.tile.resize(n);
    parallel_for(n, ctx, [&](std::size_t v) { t.tile[v] = number[cell[v]]; });
    return t;
  }
  std::vector<std::uint64_t> keys(n);
  parallel_for(n, ctx, [&](std::size_t v) { keys[v] = cube_key(vertices[v], size, shift); });
  std::vector<std::uint64_t> unique = keys;
  sort_keys(unique.begin(), unique.end());
  unique.erase(std::unique(unique.begin(), unique.end()), unique.end());
  t.tile.resize(n);
  parallel_for(n, ctx, [&](std::size_t v) {
    t.tile[v] = static_cast<std::uint32_t>(std::lower_bound(unique.begin(), unique.end(), keys[v]) - unique.begin());
  });
  t.count = unique.size();
  return t;
}

// A vertex is locked when it is irregular, already removed or has a neighbour in another tile,
// so no two tiles touch the same triangle.
void lock_tile_borders(State& s, Context& ctx) {
  s.locked.assign(s.mesh.vertices.size(), 0);
  parallel_for(s.mesh.vertices.size(), ctx, [&](std::size_t v) {
    bool locked = !s.regular[v] || !s.alive[v];
    for (std::uint32_t t : s.fans.of(static_cast<std::uint32_t>(v)))
      if (!s.dead[t])
        for (std::uint32_t x : s.mesh.triangles[t]) locked = locked || s.tile[x] != s.tile[v];
    s.locked[v] = locked;
  });
}

// What each tile may do in one phase: collapse its edges up to a global cost threshold, at most
// its quota. The threshold is the cost of the (3 · wanted)-th cheapest edge, and each tile's quota
// its share of `wanted` in proportion to its edges under the threshold, so the reduction follows
// the surface as a global cost order would (merged quadrics only make new edges dearer).
struct PhasePlan {
  float threshold = HUGE_VALF;
  std::vector<EdgeCost> edges;       // under the threshold, inside a tile, grouped by tile
  std::vector<std::size_t> first;    // tile k's edges: [first[k], first[k + 1])
  std::vector<std::size_t> quota;    // collapses per tile
};

// Buffers kept from phase to phase (allocating them anew costs more than filling them).
struct Workspace {
  std::vector<std::unique_ptr<TileDecimator>> decimators;  // one per thread
  std::vector<std::vector<EdgeCost>> inside;               // per thread
  std::vector<std::vector<float>> border;                  // per thread
  std::vector<float> costs;                                // kth_cost's selection bucket
  PhasePlan plan;

  Workspace(State& s, const QemOptions& o) {
    const auto threads = static_cast<std::size_t>(omp_get_max_threads());
    for (std::size_t t = 0; t < threads; ++t)
      decimators.push_back(std::make_unique<TileDecimator>(s, o, static_cast<std::uint16_t>(t + 1)));
    inside.resize(threads);
    border.resize(threads);
  }
};

// The rank-th smallest of the costs in the lists (rank >= 1, at most their count), as
// std::nth_element over all of them would give it: the costs (never negative, so their bits sort
// like them) are counted per bucket of their leading 16 bits in parallel, and only the bucket
// holding the rank-th is selected in.
float kth_cost(const std::vector<std::vector<EdgeCost>>& inside, const std::vector<std::vector<float>>& border,
               std::size_t rank, std::vector<float>& scratch) {
  constexpr std::size_t kBuckets = 1u << 16;
  auto bucket = [](float cost) {
    std::uint32_t bits;
    std::memcpy(&bits, &cost, sizeof bits);
    return bits >> 16;
  };
  const std::size_t threads = inside.size();
  std::vector<std::vector<std::uint32_t>> counts(threads);
#pragma omp parallel for schedule(static, 1)
  for (std::int64_t list = 0; list < static_cast<std::int64_t>(threads); ++list) {
    auto& c = counts[static_cast<std::size_t>(list)];
    c.assign(kBuckets, 0);
    for (const EdgeCost& e : inside[static_cast<std::size_t>(list)]) ++c[bucket(e.cost)];
    for (float cost : border[static_cast<std::size_t>(list)]) ++c[bucket(cost)];
  }
  std::size_t below = 0, b = 0;
  for (; b + 1 < kBuckets; ++b) {  // rank <= the costs' count: found before the last bucket at the latest
    std::size_t in_bucket = 0;
    for (const auto& c : counts) in_bucket += c[b];
    if (below + in_bucket >= rank) break;
    below += in_bucket;
  }
  scratch.clear();
  for (std::size_t t = 0; t < threads; ++t) {
    for (const EdgeCost& e : inside[t])
      if (bucket(e.cost) == b) scratch.push_back(e.cost);
    for (float cost : border[t])
      if (bucket(cost) == b) scratch.push_back(cost);
  }
  const auto k = static_cast<std::ptrdiff_t>(rank - 1 - below);
  std::nth_element(scratch.begin(), scratch.begin() + k, scratch.end());
  return scratch[static_cast<std::size_t>(k)];
}

void plan_phase(const State& s, std::size_t tiles, std::size_t wanted, Workspace& w, Context& ctx) {
  const std::size_t n = s.mesh.vertices.size();
  auto& per_thread = w.inside;
  auto& border_costs = w.border;
  for (auto& list : per_thread) list.clear(), list.reserve(3 * n / per_thread.size() + 1024);  // a closed mesh's 3 edges a vertex
  for (auto& list : border_costs) list.clear();
  parallel_for(n, ctx, [&](std::size_t vi) {
    const auto u = static_cast<std::uint32_t>(vi);
    if (!s.regular[u] || !s.alive[u]) return;
    const auto thread = static_cast<std::size_t>(omp_get_thread_num());
    for (std::uint32_t t : s.fans.of(u)) {
      if (s.dead[t]) continue;
      const std::uint32_t a = opposite_edge(s.mesh.triangles[t], u).first;
      if (a < u || !s.regular[a]) continue;
      const Quadric q = s.quadrics[u] + s.quadrics[a];
      const auto cost = static_cast<float>(endpoint_placement(q, to_d3(s.mesh.vertices[u]), to_d3(s.mesh.vertices[a])).cost);
      if (!s.locked[u] && !s.locked[a]) per_thread[thread].push_back({cost, u, a});
      else border_costs[thread].push_back(cost);
    }
  });
  PhasePlan& plan = w.plan;
  plan.threshold = HUGE_VALF;
  const std::size_t threads = per_thread.size();
  std::size_t total = 0;
  for (std::size_t t = 0; t < threads; ++t) total += per_thread[t].size() + border_costs[t].size();
  const std::size_t rank = std::min(total, 3 * wanted);
  plan.first.assign(tiles + 1, 0);
  plan.quota.assign(tiles, 0);
  plan.edges.clear();
  if (rank == 0) return;
  plan.threshold = kth_cost(per_thread, border_costs, rank, w.costs);
  // Counting sort of the cheap inside edges by tile, each thread's list counted and scattered
  // in parallel (the order within a tile is made canonical later).
  std::vector<std::vector<std::size_t>> fill(threads, std::vector<std::size_t>(tiles, 0));
#pragma omp parallel for schedule(static, 1)
  for (std::int64_t list = 0; list < static_cast<std::int64_t>(threads); ++list)
    for (const EdgeCost& e : per_thread[static_cast<std::size_t>(list)])
      if (e.cost <= plan.threshold) ++fill[static_cast<std::size_t>(list)][s.tile[e.u]];
  for (std::size_t k = 0; k < tiles; ++k) {
    std::size_t at = plan.first[k];
    for (std::size_t t = 0; t < threads; ++t) at += std::exchange(fill[t][k], at);
    plan.first[k + 1] = at;
  }
  plan.edges.resize(plan.first[tiles]);
#pragma omp parallel for schedule(static, 1)
  for (std::int64_t list = 0; list < static_cast<std::int64_t>(threads); ++list) {
    std::vector<std::size_t>& at = fill[static_cast<std::size_t>(list)];
    for (const EdgeCost& e : per_thread[static_cast<std::size_t>(list)])
      if (e.cost <= plan.threshold) plan.edges[at[s.tile[e.u]]++] = e;
  }
  for (std::size_t k = 0; k < tiles; ++k)
    plan.quota[k] = ((plan.first[k + 1] - plan.first[k]) * wanted + rank - 1) / rank;
}

// One phase on the tiling: the tiles in parallel, border vertices locked. Returns the triangles removed.
std::size_t decimate_tiles(State& s, const Tiling& tiling, std::size_t wanted, Workspace& w, Context& ctx) {
  s.tile = tiling.tile;
  lock_tile_borders(s, ctx);
  plan_phase(s, tiling.count, wanted, w, ctx);
  const PhasePlan& plan = w.plan;
  std::vector<std::size_t> removed(tiling.count, 0);
#pragma omp parallel
  {
    TileDecimator& decimator = *w.decimators[static_cast<std::size_t>(omp_get_thread_num())];
#pragma omp for schedule(dynamic, 1)
    for (std::int64_t k = 0; k < static_cast<std::int64_t>(tiling.count); ++k)
      if (plan.quota[k] > 0) {
        // Threads gathered the edges in a schedule-dependent order: sorted, the result does not
        // depend on the number of threads.
        const std::span<EdgeCost> edges(w.plan.edges.data() + plan.first[k], plan.first[k + 1] - plan.first[k]);
        std::sort(edges.begin(), edges.end(),
                  [](const EdgeCost& a, const EdgeCost& b) { return a.u != b.u ? a.u < b.u : a.w < b.w; });
        removed[k] = decimator.run(std::span<const EdgeCost>(edges), 2 * plan.quota[k], plan.threshold, ctx);
      }
  }
  std::size_t total = 0;
  for (std::size_t r : removed) total += r;
  return total;
}

// The vertices in the order of their cubes (and of their index within a cube).
std::vector<std::uint32_t> vertices_by_cube(const std::vector<Vec3f>& vertices, double size) {
  const std::size_t n = vertices.size();
  std::vector<std::uint32_t> order(n);
  std::size_t cells = 0;
  if (const std::vector<std::uint32_t> cell = dense_cells(vertices, size, 0, cells); !cell.empty()) {
    std::vector<std::uint32_t> start(cells + 1, 0);  // a stable counting sort
    for (std::uint32_t c : cell) ++start[c + 1];
    for (std::size_t c = 0; c < cells; ++c) start[c + 1] += start[c];
    for (std::size_t v = 0; v < n; ++v) order[start[cell[v]]++] = static_cast<std::uint32_t>(v);
    return order;
  }
  std::vector<std::pair<std::uint64_t, std::uint32_t>> keyed(n);
  for (std::size_t v = 0; v < n; ++v) keyed[v] = {cube_key(vertices[v], size, 0), static_cast<std::uint32_t>(v)};
  sort_keys(keyed.begin(), keyed.end());
  for (std::size_t i = 0; i < n; ++i) order[i] = keyed[i].second;
  return order;
}

// Renumbers the vertices tile by tile (cubes of side `size`) and sorts the triangles by their first
// vertex, so each tile's data is contiguous: threads working on different tiles then never write
// the same cache line, and a tile's working set stays in cache.
void order_by_tiles(TriangleMesh& mesh, double size) {
  const std::size_t n = mesh.vertices.size();
  const std::vector<std::uint32_t> old_index = vertices_by_cube(mesh.vertices, size);
  std::vector<std::uint32_t> new_index(n);
  for (std::size_t i = 0; i < n; ++i) new_index[old_index[i]] = static_cast<std::uint32_t>(i);
  gather_vertices(mesh, old_index);
  // The triangles renumbered and grouped by their first vertex (a stable counting sort).
  std::vector<std::uint32_t> first(n + 1, 0);
  for (const Triangle& t : mesh.triangles) ++first[new_index[t[0]] + 1];
  for (std::size_t v = 0; v < n; ++v) first[v + 1] += first[v];
  std::vector<Triangle> sorted(mesh.triangles.size());
  for (const Triangle& t : mesh.triangles) sorted[first[new_index[t[0]]]++] = {new_index[t[0]], new_index[t[1]], new_index[t[2]]};
  mesh.triangles = std::move(sorted);
}

}  // namespace

QemResult decimate_qem(TriangleMesh& mesh, const QemOptions& options, Context& ctx) {
  QemResult result;
  const std::size_t before = mesh.triangles.size();
  if (before <= options.target_triangles) return result;
  ctx.begin_stage("decimate", before - options.target_triangles);
  // Tiles of about 8000 triangles fit a core's cache. In each phase every tile collapses, in cost
  // order, what is cheaper than a global threshold (so the reduction adapts to the surface as a
  // global order would); the grid shifts by half a tile between phases, moving the borders.
  const double tile = 64 * mean_edge_length(mesh);
  const bool tiled = before > 20000 && tile > 0;
  if (tiled) order_by_tiles(mesh, tile);
  State s = make_state(mesh, options.max_error > 0, options.half_edge, ctx);
  std::size_t live = before;
  Workspace workspace(s, options);
  if (tiled) {
    for (int phase = 0; phase < kMaxTilePhases && live > options.target_triangles; ++phase) {
      const std::size_t wanted = (live - options.target_triangles) / 2;
      if (2 * wanted < live / 10) break;  // the last 10 % of the triangles in the global order
      // The tiles grow with the edges (a tile keeps about as many triangles, so its border band
      // keeps its share), and their grid is offset from the origin, where walls often lie: a flat
      // surface on a tile face would be all border.
      const double size = tile * std::sqrt(static_cast<double>(before) / static_cast<double>(live));
      const Tiling tiling = make_tiling(mesh.vertices, size, (0.29 + 0.5 * (phase % 2)) * size, ctx);
      const std::size_t removed = decimate_tiles(s, tiling, wanted, workspace, ctx);
      ctx.throw_if_cancelled();
      live -= removed;
      ctx.advance(removed);
      ++result.passes;
      if (removed < wanted) break;  // under half of the wish: the tiles' cheap edges are running out
    }
  }
  // The whole mesh down to the target, whatever the tiles left.
  if (live > options.target_triangles) {
    std::vector<std::uint32_t> all;
    s.locked.resize(mesh.vertices.size());
    s.tile.assign(mesh.vertices.size(), 0);
    for (std::size_t v = 0; v < mesh.vertices.size(); ++v) {
      s.locked[v] = !s.regular[v] || !s.alive[v];
      if (!s.locked[v]) all.push_back(static_cast<std::uint32_t>(v));
    }
    const std::size_t removed = workspace.decimators[0]->run(all, live - options.target_triangles, ctx);
    live -= removed;
    ctx.advance(removed);
    ++result.passes;
  }
  ctx.throw_if_cancelled();
  result.collapses = (before - live) / 2;
  std::size_t out = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (!s.dead[t]) mesh.triangles[out++] = mesh.triangles[t];
  mesh.triangles.resize(out);
  remove_unreferenced_vertices(mesh);
  return result;
}

}  // namespace surfrec::post::detail
