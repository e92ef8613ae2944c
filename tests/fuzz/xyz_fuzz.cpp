// Raw XYZ particles (little-endian float triples) from memory.
#include <cstdint>

#include "surfrec/core/error.hpp"
#include "surfrec/io/particle_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  try {
    const surfrec::ParticleSet set = surfrec::io::read_particles_from_memory({data, size}, "xyz", "fuzz.xyz");
    if (set.positions.size() != size / 12) __builtin_trap();
  } catch (const surfrec::Error&) {
  }
  return 0;
}
