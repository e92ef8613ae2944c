#pragma once
// Writes small BGEO v5 files (as Partio lays them out) for reader tests.

#include <zlib.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "surfrec/core/particle_set.hpp"

namespace surfrec::test {

inline void put_be(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}
inline void put_be16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}
inline void put_bef(std::vector<std::uint8_t>& out, float f) {
  std::uint32_t u;
  std::memcpy(&u, &f, 4);
  put_be(out, u);
}

/// BGEO bytes for `set`; float attributes get Houdini type 0 (1 comp) or 5 (vector), ints type 1.
inline std::vector<std::uint8_t> bgeo_bytes(const ParticleSet& set) {
  std::vector<std::uint8_t> b = {'B', 'g', 'e', 'o', 'V'};
  put_be(b, 5);
  const std::uint32_t header[8] = {static_cast<std::uint32_t>(set.size()), 0, 0, 0,
                                   static_cast<std::uint32_t>(set.attributes.size()), 0, 0, 0};
  for (auto h : header) put_be(b, h);
  for (const auto& a : set.attributes) {
    put_be16(b, static_cast<std::uint16_t>(a.name.size()));
    b.insert(b.end(), a.name.begin(), a.name.end());
    put_be16(b, static_cast<std::uint16_t>(a.components));
    put_be(b, a.type == ScalarType::Int32 ? 1u : (a.components == 1 ? 0u : 5u));
    for (int c = 0; c < a.components; ++c) put_be(b, 0);
  }
  for (std::size_t i = 0; i < set.size(); ++i) {
    put_bef(b, set.positions[i].x);
    put_bef(b, set.positions[i].y);
    put_bef(b, set.positions[i].z);
    put_bef(b, 1.0f);
    for (const auto& a : set.attributes)
      for (int c = 0; c < a.components; ++c) {
        const std::size_t k = i * a.components + c;
        if (a.type == ScalarType::Int32) put_be(b, static_cast<std::uint32_t>(a.ints[k]));
        else put_bef(b, a.floats[k]);
      }
  }
  b.push_back(0x00);
  b.push_back(0xff);
  return b;
}

inline std::vector<std::uint8_t> gzip_bytes(const std::vector<std::uint8_t>& raw) {
  z_stream zs{};
  deflateInit2(&zs, 6, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY);
  std::vector<std::uint8_t> out(deflateBound(&zs, raw.size()) + 64);
  zs.next_in = const_cast<Bytef*>(raw.data());
  zs.avail_in = static_cast<uInt>(raw.size());
  zs.next_out = out.data();
  zs.avail_out = static_cast<uInt>(out.size());
  deflate(&zs, Z_FINISH);
  out.resize(zs.total_out);
  deflateEnd(&zs);
  return out;
}

inline void write_bytes(const std::filesystem::path& path, const std::vector<std::uint8_t>& bytes) {
  std::ofstream out(path, std::ios::binary);
  out.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
}

inline std::vector<std::uint8_t> read_bytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

/// A few particles with id (int), velocity (vector) and density (float).
inline ParticleSet small_particle_set(std::size_t n = 10) {
  ParticleSet s;
  Attribute id{"id", ScalarType::Int32, 1, {}, {}}, vel{"velocity", ScalarType::Float32, 3, {}, {}},
      rho{"density", ScalarType::Float32, 1, {}, {}};
  for (std::size_t i = 0; i < n; ++i) {
    s.positions.push_back({0.1f * i, -0.5f + 0.01f * i, 2.0f});
    id.ints.push_back(static_cast<std::int32_t>(100 + i));
    vel.floats.insert(vel.floats.end(), {1.0f * i, -2.0f, 0.5f});
    rho.floats.push_back(1000.0f - i);
  }
  s.attributes = {id, vel, rho};
  return s;
}

}  // namespace surfrec::test
