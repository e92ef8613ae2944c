#pragma once
// Where the benchmarks find the shared simulator data.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"
#if SURFREC_HAVE_VTK
#include "surfrec/io/vtk_formats.hpp"
#endif

namespace surfrec::bench {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SURFREC_SHARED_DATA")) return env;
  return SURFREC_BENCH_DATA;
}

inline void register_formats() {
#if SURFREC_HAVE_VTK
  static const bool done = [] {
    io::register_vtk_formats(io::particle_formats(), io::mesh_formats());
    return true;
  }();
  (void)done;
#endif
}

}  // namespace surfrec::bench
