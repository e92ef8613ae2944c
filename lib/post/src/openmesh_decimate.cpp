// The OpenMesh plugin (surfrec_openmesh): OpenMesh's Decimater behind the `decimate` step's
// method "openmesh". Half-edge collapses ordered by the quadric error (Garland & Heckbert 1997;
// ModQuadric, area-weighted planes), with binary modules that refuse collapses moving the surface
// too far from the original vertices (ModHausdorff), creating badly shaped triangles
// (ModAspectRatio), bending normals too much (ModNormalDeviation) or folding a triangle over
// (ModNormalFlipping).
#include <OpenMesh/Core/System/omstream.hh>
#include <OpenMesh/Tools/Decimater/DecimaterT.hh>
#include <OpenMesh/Tools/Decimater/ModAspectRatioT.hh>
#include <OpenMesh/Tools/Decimater/ModHausdorffT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalDeviationT.hh>
#include <OpenMesh/Tools/Decimater/ModNormalFlippingT.hh>
#include <OpenMesh/Tools/Decimater/ModQuadricT.hh>
#include <OpenMesh/Tools/Decimater/Observer.hh>
#include <exception>
#include <new>
#include <string>

#include "openmesh_adapter.hpp"
#include "openmesh_plugin.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/plugin.hpp"

namespace surfrec::post::detail {
namespace {

// Forwards the Decimater's progress to the Context and stops it when cancelled.
class CancelObserver final : public OpenMesh::Decimater::Observer {
 public:
  CancelObserver(Context& ctx, std::size_t interval) : Observer(interval), ctx_(ctx), interval_(interval) {}
  void notify(std::size_t) override { ctx_.advance(interval_); }
  bool abort() const override { return ctx_.cancelled(); }

 private:
  Context& ctx_;
  std::size_t interval_;
};

// The library never prints: OpenMesh's log, output and error streams are switched off.
void silence_openmesh() {
  static const bool silenced = [] {
    ::omlog().disable();
    ::omout().disable();
    ::omerr().disable();
    return true;
  }();
  (void)silenced;
}

// Returns false if the Decimater could not be set up.
bool decimate(const OpenMeshDecimation& r) {
  TriangleMesh& mesh = *r.mesh;
  Context& ctx = *r.ctx;
  OmMesh om;
  const OmConversion conversion = to_openmesh(mesh, om);
  if (conversion.detached > 0)
    ctx.warn("decimate: " + std::to_string(conversion.detached) +
             " triangles at non-manifold edges or vertices were kept apart on their own vertices");
  om.request_vertex_status();
  om.request_edge_status();
  om.request_face_status();
  om.request_face_normals();
  om.update_face_normals();

  using Decimater = OpenMesh::Decimater::DecimaterT<OmMesh>;
  Decimater decimater(om);
  OpenMesh::Decimater::ModQuadricT<OmMesh>::Handle quadric;
  decimater.add(quadric);
  decimater.module(quadric).unset_max_err();  // priority only
  OpenMesh::Decimater::ModHausdorffT<OmMesh>::Handle hausdorff;
  if (r.max_error > 0) {
    decimater.add(hausdorff);
    decimater.module(hausdorff).set_tolerance(r.max_error);
  }
  OpenMesh::Decimater::ModAspectRatioT<OmMesh>::Handle aspect;
  if (r.aspect_ratio > 0) {
    decimater.add(aspect);
    decimater.module(aspect).set_aspect_ratio(r.aspect_ratio);
  }
  OpenMesh::Decimater::ModNormalDeviationT<OmMesh>::Handle deviation;
  if (r.normal_deviation > 0) {
    decimater.add(deviation);
    decimater.module(deviation).set_normal_deviation(r.normal_deviation);
  }
  OpenMesh::Decimater::ModNormalFlippingT<OmMesh>::Handle flipping;
  decimater.add(flipping);
  decimater.module(flipping).set_max_normal_deviation(r.max_normal_flip);
  if (!decimater.initialize()) return false;

  CancelObserver observer(ctx, 10000);
  decimater.set_observer(&observer);
  decimater.decimate_to_faces(0, r.target_triangles);
  decimater.set_observer(nullptr);
  if (ctx.cancelled()) return true;  // the caller throws; the mesh stays as it was

  from_openmesh(om, conversion, mesh);
  return true;
}

}  // namespace
}  // namespace surfrec::post::detail

/// The plugin's entry point (detail::OpenMeshDecimate): nothing is thrown across the library boundary.
SURFREC_PLUGIN_EXPORT const char* surfrec_openmesh_decimate_v1(surfrec::post::detail::OpenMeshDecimation* request) {
  thread_local std::string failure;
  if (!request || !request->mesh || !request->ctx) {
    failure = "decimate: the OpenMesh plugin was called without a mesh";
    return failure.c_str();
  }
  try {
    surfrec::post::detail::silence_openmesh();
    if (surfrec::post::detail::decimate(*request)) return nullptr;
    failure = "decimate: OpenMesh could not set up the decimater";
  } catch (const surfrec::Cancelled&) {
    return nullptr;  // the caller sees the cancelled context
  } catch (const std::bad_alloc&) {
    request->out_of_memory = true;
    failure = "out of memory";
  } catch (const std::exception& e) {
    failure = std::string("decimate: ") + e.what();
  } catch (...) {
    failure = "decimate: OpenMesh failed with an unknown error";
  }
  return failure.c_str();
}
