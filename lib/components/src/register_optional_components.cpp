#include "surfrec/components.hpp"

#include <mutex>

#if SURFREC_HAVE_POST
#include "surfrec/post/openmesh_steps.hpp"
#include "surfrec/post/post_step.hpp"
#endif
#if SURFREC_HAVE_OPENVDB
#include "surfrec/io/volume_io.hpp"
#include "surfrec/vdb/vdb_format.hpp"
#endif

namespace surfrec {

void register_optional_components() {
  static std::once_flag once;
  std::call_once(once, [] {
#if SURFREC_HAVE_POST
    post::register_post_steps(post::post_step_registry());
#endif
#if SURFREC_HAVE_OPENVDB
    vdb::register_vdb_format(io::volume_formats());
#endif
  });
}

}  // namespace surfrec
