// BGEO particles from memory: plain "Bgeo" v5 and gzip-compressed (the bytes decide, as in files).
#include <cstdint>

#include "surfrec/core/error.hpp"
#include "surfrec/io/particle_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const surfrec::ParticleSet set = surfrec::io::read_particles_from_memory({data, size}, "bgeo", "fuzz.bgeo");
    if (set.positions.empty()) __builtin_trap();  // read_particles_from_memory promises at least one particle
  } catch (const surfrec::Error&) {
  }
  return 0;
}
