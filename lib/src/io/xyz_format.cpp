// Raw particle positions: consecutive little-endian float32 triples, no header.
#include <cstring>
#include <fstream>

#include "formats.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io::detail {
namespace {

class XyzFormat final : public ParticleFormat {
 public:
  std::string name() const override { return "xyz"; }
  std::vector<std::string> extensions() const override { return {".xyz"}; }
  bool sniff(std::string_view) const override { return true; }
  bool has_signature() const override { return false; }

  ParticleSet read(const std::filesystem::path& path) const override { return parse(read_file_bytes(path), path); }

  bool can_parse_memory() const override { return true; }
  ParticleSet parse(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) const override {
    if (bytes.size() % 12 != 0)
      throw IoError(path,
                    "size " + std::to_string(bytes.size()) +
                        " bytes is not a multiple of 12 (three little-endian float32 per particle); the file is "
                        "truncated or not raw XYZ",
                    bytes.size() - bytes.size() % 12);
    ParticleSet set;
    set.positions.resize(bytes.size() / 12);
    const std::uint8_t* p = bytes.data();
    for (auto& x : set.positions) {
      x = {load_le_f32(p), load_le_f32(p + 4), load_le_f32(p + 8)};
      p += 12;
    }
    return set;
  }

  bool can_write() const override { return true; }
  void write(const ParticleSet& set, const std::filesystem::path& path) const override {
    std::ofstream out(path, std::ios::binary);
    for (const Vec3f& p : set.positions)
      for (int a = 0; a < 3; ++a) {
        const float value = p[a];
        std::uint32_t u;
        std::memcpy(&u, &value, 4);
        const char bytes[4] = {static_cast<char>(u), static_cast<char>(u >> 8), static_cast<char>(u >> 16),
                               static_cast<char>(u >> 24)};
        out.write(bytes, 4);
      }
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  }
};

}  // namespace

std::unique_ptr<ParticleFormat> make_xyz_particle_format() { return std::make_unique<XyzFormat>(); }

}  // namespace surfrec::io::detail
