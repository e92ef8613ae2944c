// The `decimate` step, two implementations behind one set of parameters:
//  - "qem" (default): surfrec's own quadric-error decimator, parallel over cache-sized tiles
//    (qem_decimate.hpp), bounding the distance of the removed vertices from the result.
//  - "openmesh": OpenMesh's Decimater, run by the OpenMesh plugin (openmesh_decimate.cpp), which
//    is loaded the first time it is asked for.
// Both keep the link condition, so a closed manifold mesh stays closed and manifold.
#include <cmath>

#include "mesh_util.hpp"
#include "openmesh_plugin.hpp"
#include "post_detail.hpp"
#include "qem_decimate.hpp"
#include "surfrec/core/error.hpp"

namespace surfrec::post::detail {
namespace {

struct DecimateParams {
  bool openmesh = false;         // method "openmesh" instead of "qem"
  double ratio = 0.25;
  long long triangles = 0;       // > 0: absolute target, overrides ratio
  double max_error = 0.5;        // cube sizes; 0: unlimited
  double aspect_ratio = 10;      // longest edge / its height; 0: off
  double normal_deviation = 0;   // degrees; 0: off
  double max_normal_flip = 60;   // degrees
};

class Decimate final : public PostStep {
 public:
  explicit Decimate(DecimateParams p) : p_(p) {}
  std::string name() const override { return "decimate"; }

  void apply(TriangleMesh& mesh, const PostInput& input, Context& ctx) const override {
    check_indices(mesh, "decimate");
    require_no_quads(mesh, "decimate");
    const std::size_t before = mesh.triangles.size();
    const std::size_t target = p_.triangles > 0 ? static_cast<std::size_t>(p_.triangles)
                                                : static_cast<std::size_t>(std::llround(p_.ratio * static_cast<double>(before)));
    if (before == 0 || target >= before) return;
    if (p_.max_error > 0 && !(input.cube_size > 0))
      throw InvalidInput("decimate: max_error is in cube sizes, but the cube size is unknown");
    if (p_.openmesh) decimate_openmesh(mesh, target, input, ctx);
    else decimate_own(mesh, target, input, ctx);
    compute_face_weighted_normals(mesh);
  }

 private:
  void decimate_own(TriangleMesh& mesh, std::size_t target, const PostInput& input, Context& ctx) const {
    QemOptions o;
    o.target_triangles = target;
    o.max_error = p_.max_error * input.cube_size;
    o.aspect_ratio = p_.aspect_ratio;
    o.max_normal_flip = p_.max_normal_flip;
    decimate_qem(mesh, o, ctx);
  }

  void decimate_openmesh(TriangleMesh& mesh, std::size_t target, const PostInput& input, Context& ctx) const {
    OpenMeshDecimation request;
    request.mesh = &mesh;
    request.target_triangles = target;
    request.max_error = static_cast<float>(p_.max_error * input.cube_size);
    request.aspect_ratio = static_cast<float>(p_.aspect_ratio);
    request.normal_deviation = static_cast<float>(p_.normal_deviation);
    request.max_normal_flip = p_.max_normal_flip;
    request.ctx = &ctx;
    decimate_with_openmesh(request);
  }

  DecimateParams p_;
};

}  // namespace

std::unique_ptr<PostStep> make_decimate(config::ParamReader& reader) {
  DecimateParams p;
  p.openmesh = reader.choice("method", "qem", {"qem", "openmesh"},
                             "qem: surfrec's own parallel quadric decimator (fast); openmesh: OpenMesh's "
                             "Decimater (about 15x slower)") == "openmesh";
  p.ratio = reader.number("ratio", 0.25, 0, 1, "target triangle count as a fraction of the input's", true);
  p.triangles = reader.integer("triangles", 0, 0, 4000000000LL, "target triangle count; 0: use ratio");
  p.max_error = reader.number("max_error", 0.5, 0, 1000,
                              "largest distance of a removed vertex from the decimated surface, in cube sizes; "
                              "0: unlimited (decimation stops at the target or at this bound)");
  p.aspect_ratio = reader.number("aspect_ratio", 10, 0, 1e6,
                                 "refuse collapses that leave a triangle with longest edge / height above this "
                                 "(unless they improve it; an equilateral triangle has 1.15); 0: off");
  p.normal_deviation = reader.number("normal_deviation", 0, 0, 180,
                                     "openmesh only: largest angle in degrees between the normals of all original "
                                     "triangles merged into one; 0: off");
  p.max_normal_flip = reader.number("max_normal_flip", 60, 1, 180,
                                    "refuse collapses that turn a remaining triangle's normal by more degrees than this");
  return std::make_unique<Decimate>(p);
}

}  // namespace surfrec::post::detail
