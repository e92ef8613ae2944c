// Mesh bounding-box filter, like splashsurf's --mesh-aabb-min/max and --mesh-aabb-clamp-verts:
// triangles with a vertex outside the box are removed ("clip"), or, with clamp_vertices, the
// vertices outside are moved onto the box and every triangle is kept.
#include <algorithm>
#include <limits>
#include <string>

#include "mesh_util.hpp"
#include "post_detail.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {
namespace {

constexpr double kFar = 1e30;  // world units; beyond any simulation, within float

struct ClipBoxParams {
  Vec3f min{-std::numeric_limits<float>::infinity(), -std::numeric_limits<float>::infinity(),
            -std::numeric_limits<float>::infinity()};
  Vec3f max{std::numeric_limits<float>::infinity(), std::numeric_limits<float>::infinity(),
            std::numeric_limits<float>::infinity()};
  bool clamp_vertices = false;
};

// Inside or on the boundary; a NaN coordinate is outside.
bool inside(Vec3f p, const ClipBoxParams& box) {
  return p.x >= box.min.x && p.y >= box.min.y && p.z >= box.min.z && p.x <= box.max.x && p.y <= box.max.y &&
         p.z <= box.max.z;
}

Vec3f clamp_into(Vec3f p, const ClipBoxParams& box) {
  return {std::clamp(p.x, box.min.x, box.max.x), std::clamp(p.y, box.min.y, box.max.y),
          std::clamp(p.z, box.min.z, box.max.z)};
}

// Removes the triangles with a vertex outside the box, then the vertices no triangle uses.
void clip_triangles(TriangleMesh& mesh, const ClipBoxParams& box) {
  std::vector<char> in(mesh.vertices.size());
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v) in[v] = inside(mesh.vertices[v], box);
  std::erase_if(mesh.triangles, [&](const auto& t) { return !in[t[0]] || !in[t[1]] || !in[t[2]]; });
  remove_unreferenced_vertices(mesh);
}

// Area-weighted face normals for the vertices marked in `stale`. The others keep theirs, and so
// does a stale vertex whose faces all became degenerate (flattened onto a box edge or corner).
void renormalize(TriangleMesh& mesh, const std::vector<char>& stale) {
  std::vector<Vec3f> sum(mesh.vertices.size());
  for (const auto& t : mesh.triangles) {
    if (!stale[t[0]] && !stale[t[1]] && !stale[t[2]]) continue;
    const Vec3f n = cross(mesh.vertices[t[1]] - mesh.vertices[t[0]], mesh.vertices[t[2]] - mesh.vertices[t[0]]);
    for (std::uint32_t v : t)
      if (stale[v]) sum[v] += n;
  }
  for (std::size_t v = 0; v < stale.size(); ++v)
    if (stale[v] && squared_norm(sum[v]) > 0) mesh.normals[v] = normalized(sum[v]);
}

// Moves the vertices outside the box onto it; the normals of every vertex of a triangle with a
// moved vertex are recomputed from the faces.
void clamp_vertices(TriangleMesh& mesh, const ClipBoxParams& box) {
  std::vector<char> moved(mesh.vertices.size(), 0);
  bool any = false;
  for (std::size_t v = 0; v < mesh.vertices.size(); ++v)
    if (!inside(mesh.vertices[v], box)) {
      mesh.vertices[v] = clamp_into(mesh.vertices[v], box);
      moved[v] = 1;
      any = true;
    }
  if (!any || mesh.normals.size() != mesh.vertices.size()) return;
  std::vector<char> stale = moved;
  for (const auto& t : mesh.triangles)
    if (moved[t[0]] || moved[t[1]] || moved[t[2]]) stale[t[0]] = stale[t[1]] = stale[t[2]] = 1;
  renormalize(mesh, stale);
}

class ClipBox final : public PostStep {
 public:
  explicit ClipBox(ClipBoxParams p) : p_(p) {}
  std::string name() const override { return "clip_box"; }

  void apply(TriangleMesh& mesh, const PostInput&, Context& ctx) const override {
    check_indices(mesh, "clip_box");
    require_no_quads(mesh, "clip_box");
    if (p_.clamp_vertices) clamp_vertices(mesh, p_);
    else clip_triangles(mesh, p_);
    ctx.throw_if_cancelled();
  }

 private:
  ClipBoxParams p_;
};

Vec3f to_vec(const std::array<double, 3>& c) {
  return {static_cast<float>(c[0]), static_cast<float>(c[1]), static_cast<float>(c[2])};
}

}  // namespace

std::unique_ptr<PostStep> make_clip_box(config::ParamReader& reader) {
  ClipBoxParams p;
  const auto low = reader.vector3("min", -kFar, kFar,
                                  "lower corner [x, y, z] of the box, world units; null or []: unbounded below");
  const auto high = reader.vector3("max", -kFar, kFar,
                                   "upper corner [x, y, z] of the box, world units; null or []: unbounded above");
  if (low && high)
    for (std::size_t k = 0; k < 3; ++k)
      if ((*high)[k] < (*low)[k])
        throw ConfigError(reader.pointer_of("max"), std::string("lies below min on the ") + "xyz"[k] + " axis (" +
                                                        nlohmann::json((*high)[k]).dump() + " < " +
                                                        nlohmann::json((*low)[k]).dump() + ")");
  if (low) p.min = to_vec(*low);
  if (high) p.max = to_vec(*high);
  p.clamp_vertices = reader.boolean("clamp_vertices", false,
                                    "move the vertices outside the box onto it and keep every triangle, instead of "
                                    "removing each triangle with a vertex outside");
  return std::make_unique<ClipBox>(p);
}

}  // namespace surfrec::post::detail
