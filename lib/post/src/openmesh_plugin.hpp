#pragma once
// The seam between surfrec_post and its OpenMesh plugin (surfrec_openmesh, a shared module that is
// the only target linked with OpenMesh). The `decimate` step with method "openmesh" is the one
// user of OpenMesh; loading the plugin only then keeps OpenMesh out of every other process (it adds
// about 1.1 MB of resident memory and its relocations to each start-up).

#include <cstddef>
#include <filesystem>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/triangle_mesh.hpp"

namespace surfrec::post::detail {

/// What OpenMesh's Decimater is asked to do (the `decimate` step's parameters, resolved).
struct OpenMeshDecimation {
  TriangleMesh* mesh = nullptr;  ///< decimated in place; its vertex normals are left to the caller
  std::size_t target_triangles = 0;
  float max_error = 0;         ///< world units; 0: no Hausdorff bound
  float aspect_ratio = 0;      ///< 0: off
  float normal_deviation = 0;  ///< degrees; 0: off
  double max_normal_flip = 60; ///< degrees
  Context* ctx = nullptr;      ///< progress, cancellation (the call returns early) and warnings
  bool out_of_memory = false;  ///< set by the plugin when the call failed for lack of memory
};

/// The C function the plugin exports: decimates `*request` and returns nullptr, or a message
/// saying what failed (valid until the next call on the same thread). Nothing is thrown across the
/// library boundary; a cancelled run returns nullptr and leaves the mesh as it was.
using OpenMeshDecimate = const char* (*)(OpenMeshDecimation* request);
/// Its exported name. The suffix is the interface's version: raise it whenever
/// OpenMeshDecimation, TriangleMesh or Context changes, so that a plugin left from another build is
/// refused ("has no surfrec_openmesh_decimate_v1") instead of misreading the request.
inline constexpr const char* openmesh_decimate_symbol = "surfrec_openmesh_decimate_v1";

/// Where the plugin is looked for: `$SURFREC_OPENMESH_PLUGIN`, the file this build made, a file of
/// the same name beside the running executable (a build without OpenMesh: the variable's file only).
std::vector<std::filesystem::path> openmesh_plugin_candidates();

/// Runs OpenMesh's Decimater through the plugin (loaded on the first call). Throws InvalidInput
/// if the plugin cannot be loaded or fails, std::bad_alloc if it ran out of memory, Cancelled if
/// the context was cancelled.
void decimate_with_openmesh(OpenMeshDecimation request);

}  // namespace surfrec::post::detail
