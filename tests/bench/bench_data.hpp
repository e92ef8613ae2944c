#pragma once
// Where the benchmarks find the shared simulator data.

#include <benchmark/benchmark.h>

#include <cstdlib>
#include <filesystem>
#include <string>

#include "surfrec/io/mesh_io.hpp"
#include "surfrec/io/particle_io.hpp"

namespace surfrec::bench {

inline std::filesystem::path data_dir() {
  if (const char* env = std::getenv("SURFREC_SHARED_DATA")) return env;
  return SURFREC_BENCH_DATA;
}


}  // namespace surfrec::bench
