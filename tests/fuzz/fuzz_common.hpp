#pragma once
// Shared by the fuzz targets: the input as a file for parsers that read only from paths, and the
// rule every target enforces (a parser may reject input only with surfrec's own error types).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>
#include <unistd.h>

namespace surfrec::fuzz {

/// A file in the temporary folder, unique per process (fuzzing runs one input at a time per process).
inline std::filesystem::path scratch_file(const std::string& extension) {
  std::error_code ec;
  std::filesystem::path folder = std::filesystem::temp_directory_path(ec);
  if (ec) folder = ".";
  return folder / ("surfrec_fuzz_" + std::to_string(::getpid()) + extension);
}

/// Writes the fuzzer's bytes into `path` (replacing it).
inline void write_bytes(const std::filesystem::path& path, std::span<const std::uint8_t> bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  out.close();
  if (!out) {
    std::fprintf(stderr, "fuzz target: cannot write the scratch file %s\n", path.c_str());
    std::abort();
  }
}

}  // namespace surfrec::fuzz
