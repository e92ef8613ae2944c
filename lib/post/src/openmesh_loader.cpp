// Loads the OpenMesh plugin on first use (see openmesh_plugin.hpp).
#include <new>
#include <string>

#include "openmesh_plugin.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/plugin.hpp"

namespace surfrec::post::detail {

namespace {
constexpr const char* kVariable = "SURFREC_OPENMESH_PLUGIN";
}

#ifndef SURFREC_OPENMESH_PLUGIN_FILE
#define SURFREC_OPENMESH_PLUGIN_FILE ""  // this build made no plugin
#endif

std::vector<std::filesystem::path> openmesh_plugin_candidates() {
  return plugin_candidates(kVariable, SURFREC_OPENMESH_PLUGIN_FILE);
}

void decimate_with_openmesh(OpenMeshDecimation request) {
  static const PluginFunction plugin = [] {
    const auto candidates = openmesh_plugin_candidates();
    if (candidates.empty())
      return PluginFunction{nullptr, std::string("this build has no OpenMesh plugin (it was built without OpenMesh); "
                                                 "use method \"qem\", or set ") +
                                         kVariable + " to a plugin's path"};
    return load_plugin_function("the OpenMesh plugin", candidates, openmesh_decimate_symbol, kVariable);
  }();
  if (!plugin.address) throw InvalidInput("decimate: method \"openmesh\" is not available: " + plugin.error);
  const auto decimate = reinterpret_cast<OpenMeshDecimate>(plugin.address);
  const char* failure = decimate(&request);
  request.ctx->throw_if_cancelled();
  if (request.out_of_memory) throw std::bad_alloc();
  if (failure) throw InvalidInput(failure);
}

}  // namespace surfrec::post::detail
