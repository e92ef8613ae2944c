// Loads the OpenMesh plugin on first use (see openmesh_plugin.hpp).
#include <new>
#include <string>

#include "openmesh_plugin.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/core/plugin.hpp"

namespace surfrec::post::detail {

std::vector<std::filesystem::path> openmesh_plugin_candidates() {
  return plugin_candidates("SURFREC_OPENMESH_PLUGIN", SURFREC_OPENMESH_PLUGIN_FILE);
}

void decimate_with_openmesh(OpenMeshDecimation request) {
  static const PluginFunction plugin = load_plugin_function("the OpenMesh plugin", openmesh_plugin_candidates(),
                                                            openmesh_decimate_symbol, "SURFREC_OPENMESH_PLUGIN");
  if (!plugin.address) throw InvalidInput("decimate: method \"openmesh\" is not available: " + plugin.error);
  const auto decimate = reinterpret_cast<OpenMeshDecimate>(plugin.address);
  const char* failure = decimate(&request);
  request.ctx->throw_if_cancelled();
  if (request.out_of_memory) throw std::bad_alloc();
  if (failure) throw InvalidInput(failure);
}

}  // namespace surfrec::post::detail
