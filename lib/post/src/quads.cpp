// Triangle-to-quad merging (splashsurf's --generate-quads). Two triangles sharing an edge become
// one quad when they pass splashsurf's three tests (our reading of convert_tris_to_quads in
// splashsurf_lib 0.14), with d the length of the shared edge (a diagonal of the quad) and R =
// max_edge_diagonal_ratio:
//   1. squareness: every side l of the quad satisfies 1/R <= l / (d/sqrt 2) <= R, i.e. the sides
//      are within a factor R of the side of a square whose diagonal is the shared edge;
//   2. flatness: the two triangle normals differ by at most max_normal_angle degrees;
//   3. convexity: the interior angle at every corner, measured as the sum of the two angles that
//      the diagonal from that corner splits it into (well defined for non-planar quads), is at
//      most max_interior_angle degrees.
// Unlike splashsurf, which takes the candidates in hash-map order, the candidates are taken best
// first by splashsurf's quality (shortest side / longest side), ties by triangle index, so the
// result is deterministic and does not depend on the thread count. Only edges with exactly two
// triangles (opposite orientation, no quad on the edge) are candidates; each triangle joins at
// most one quad. The quad (p, s, q, r) of triangles (p, q, r) and (q, p, s) has the shared edge as
// its diagonal v0-v2, so its triangle view (v0, v1, v2), (v0, v2, v3) is exactly the two original
// triangles: the surface, its volume and its closedness do not change.
#include <algorithm>
#include <cmath>
#include <numbers>

#include "mesh_util.hpp"
#include "post_detail.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {
namespace {

struct QuadParams {
  double max_edge_diagonal_ratio = 1.75;
  double max_normal_angle = 10;     // degrees
  double max_interior_angle = 135;  // degrees
};

struct Vec3d {
  double x = 0, y = 0, z = 0;
};
Vec3d to_double(Vec3f a) { return {a.x, a.y, a.z}; }
Vec3d operator-(Vec3d a, Vec3d b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
double dot(Vec3d a, Vec3d b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
double length(Vec3d a) { return std::sqrt(dot(a, a)); }
Vec3d cross(Vec3d a, Vec3d b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

/// Angle between two vectors in radians; pi for a zero vector (rejects degenerate corners).
double angle_between(Vec3d a, Vec3d b) {
  const double la = length(a), lb = length(b);
  if (!(la > 0) || !(lb > 0)) return std::numbers::pi;
  return std::acos(std::clamp(dot(a, b) / (la * lb), -1.0, 1.0));
}

/// Two triangles sharing an edge: `first` has it as (p, q), `second` as (q, p).
struct Candidate {
  std::uint32_t first = 0, second = 0;  // triangle indices, first < second
  std::array<std::uint32_t, 4> quad{};  // (p, s, q, r)
  double quality = -1;                  // shortest / longest side; < 0: rejected
};

/// One directed side of a cell, keyed by its undirected vertex pair.
struct EdgeUse {
  std::uint64_t key = 0;
  std::uint32_t cell = 0;  // triangle index, or kQuadCell for a quad
  std::uint8_t corner = 0;  // the side goes from corner to corner + 1
  bool operator<(const EdgeUse& o) const { return key < o.key || (key == o.key && cell < o.cell); }
};
constexpr std::uint32_t kQuadCell = 0xffffffffu;

std::uint64_t edge_key(std::uint32_t a, std::uint32_t b) {
  return (std::uint64_t{std::min(a, b)} << 32) | std::max(a, b);
}

/// The triangle pairs across manifold, consistently oriented edges that no quad uses.
std::vector<Candidate> find_pairs(const TriangleMesh& mesh) {
  std::vector<EdgeUse> uses;
  uses.reserve(3 * mesh.triangles.size() + 4 * mesh.quads.size());
  for (std::uint32_t t = 0; t < mesh.triangles.size(); ++t)
    for (std::uint8_t k = 0; k < 3; ++k)
      uses.push_back({edge_key(mesh.triangles[t][k], mesh.triangles[t][(k + 1) % 3]), t, k});
  for (const auto& q : mesh.quads)
    for (std::uint8_t k = 0; k < 4; ++k) uses.push_back({edge_key(q[k], q[(k + 1) % 4]), kQuadCell, k});
  std::sort(uses.begin(), uses.end());
  std::vector<Candidate> pairs;
  for (std::size_t i = 0; i < uses.size();) {
    std::size_t j = i + 1;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    if (j - i == 2 && uses[i + 1].cell != kQuadCell && uses[i].cell != uses[i + 1].cell) {
      const auto& a = mesh.triangles[uses[i].cell];
      const auto& b = mesh.triangles[uses[i + 1].cell];
      const std::uint32_t p = a[uses[i].corner], q = a[(uses[i].corner + 1) % 3], r = a[(uses[i].corner + 2) % 3];
      const std::uint32_t bp = b[uses[i + 1].corner], bq = b[(uses[i + 1].corner + 1) % 3];
      const std::uint32_t s = b[(uses[i + 1].corner + 2) % 3];
      if (bp == q && bq == p && s != r) pairs.push_back({uses[i].cell, uses[i + 1].cell, {p, s, q, r}, -1});
    }
    i = j;
  }
  return pairs;
}

/// The interior angle at corner k of quad x: the two angles the diagonal to the opposite corner
/// splits it into, added.
double interior_angle(const std::array<Vec3d, 4>& x, int k) {
  const Vec3d c = x[k];
  const Vec3d prev = x[(k + 3) % 4] - c, opposite = x[(k + 2) % 4] - c, next = x[(k + 1) % 4] - c;
  return angle_between(prev, opposite) + angle_between(opposite, next);
}

/// splashsurf's quality of the quad if it passes the three tests, else -1.
double score(const TriangleMesh& mesh, const std::array<std::uint32_t, 4>& quad, const QuadParams& p) {
  std::array<Vec3d, 4> x;
  for (int k = 0; k < 4; ++k) x[k] = to_double(mesh.vertices[quad[k]]);
  const double square_side = length(x[2] - x[0]) / std::numbers::sqrt2;
  if (!(square_side > 0)) return -1;
  double shortest = INFINITY, longest = 0;
  for (int k = 0; k < 4; ++k) {
    const double side = length(x[(k + 1) % 4] - x[k]);
    shortest = std::min(shortest, side), longest = std::max(longest, side);
  }
  const double R = p.max_edge_diagonal_ratio;
  if (!(longest <= square_side * R) || !(shortest >= square_side / R)) return -1;
  const double max_interior = p.max_interior_angle * std::numbers::pi / 180;
  for (int k = 0; k < 4; ++k)
    if (!(interior_angle(x, k) <= max_interior)) return -1;
  // The triangles (p, s, q) and (p, q, r).
  const Vec3d n1 = cross(x[1] - x[0], x[2] - x[0]), n2 = cross(x[2] - x[0], x[3] - x[0]);
  if (!(angle_between(n1, n2) <= p.max_normal_angle * std::numbers::pi / 180)) return -1;
  return shortest / longest;
}

/// Best first: highest quality, then lowest triangle indices. Returns the accepted candidates.
std::vector<Candidate> choose(std::vector<Candidate> pairs, std::size_t triangle_count) {
  std::erase_if(pairs, [](const Candidate& c) { return c.quality < 0; });
  std::sort(pairs.begin(), pairs.end(), [](const Candidate& a, const Candidate& b) {
    if (a.quality != b.quality) return a.quality > b.quality;
    return a.first != b.first ? a.first < b.first : a.second < b.second;
  });
  std::vector<char> taken(triangle_count, 0);
  std::vector<Candidate> chosen;
  for (const Candidate& c : pairs) {
    if (taken[c.first] || taken[c.second]) continue;
    taken[c.first] = taken[c.second] = 1;
    chosen.push_back(c);
  }
  std::sort(chosen.begin(), chosen.end(), [](const Candidate& a, const Candidate& b) { return a.first < b.first; });
  return chosen;
}

/// Replaces the chosen triangle pairs by their quads (appended after the mesh's quads, in the
/// order of their first triangle); the other triangles keep their order.
void merge(TriangleMesh& mesh, const std::vector<Candidate>& chosen) {
  std::vector<char> merged(mesh.triangles.size(), 0);
  mesh.quads.reserve(mesh.quads.size() + chosen.size());
  for (const Candidate& c : chosen) {
    merged[c.first] = merged[c.second] = 1;
    mesh.quads.push_back(c.quad);
  }
  std::size_t out = 0;
  for (std::size_t t = 0; t < mesh.triangles.size(); ++t)
    if (!merged[t]) mesh.triangles[out++] = mesh.triangles[t];
  mesh.triangles.resize(out);
}

class Quads final : public PostStep {
 public:
  explicit Quads(QuadParams p) : p_(p) {}
  std::string name() const override { return "quads"; }

  void apply(TriangleMesh& mesh, const PostInput&, Context& ctx) const override {
    check_indices(mesh, "quads");
    if (mesh.triangles.size() >= kQuadCell) throw InvalidInput("quads: the mesh has too many triangles (2^32 or more)");
    std::vector<Candidate> pairs = find_pairs(mesh);
    parallel_for(pairs.size(), ctx, [&](std::size_t i) { pairs[i].quality = score(mesh, pairs[i].quad, p_); });
    merge(mesh, choose(std::move(pairs), mesh.triangles.size()));
    ctx.advance(1);
  }

 private:
  QuadParams p_;
};

}  // namespace

std::unique_ptr<PostStep> make_quads(config::ParamReader& reader) {
  QuadParams p;
  p.max_edge_diagonal_ratio = reader.number(
      "max_edge_diagonal_ratio", 1.75, 1, 100,
      "splashsurf's --quad-max-edge-diag-ratio: every side of the quad must lie within this factor (and its "
      "inverse) of the side of a square whose diagonal is the shared edge, d/sqrt(2)");
  p.max_normal_angle = reader.number("max_normal_angle", 10, 0, 180,
                                     "splashsurf's --quad-max-normal-angle: largest angle in degrees between the "
                                     "normals of the two triangles");
  p.max_interior_angle = reader.number("max_interior_angle", 135, 0, 360,
                                       "splashsurf's --quad-max-interior-angle: largest interior angle in degrees "
                                       "at any corner of the quad (180 and more admit non-convex quads)");
  return std::make_unique<Quads>(p);
}

}  // namespace surfrec::post::detail
