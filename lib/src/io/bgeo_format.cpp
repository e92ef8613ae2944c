// Houdini classic binary geometry ("Bgeo", version 5, big-endian) as written by Partio,
// gzip-compressed or plain. Only points and point attributes are read; primitives are ignored.
#include <cmath>
#include <cstring>
#include <string>

#include "formats.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io::detail {
namespace {

enum HoudiniType : std::int32_t { kFloat = 0, kInt = 1, kString = 2, kIndex = 4, kVector = 5 };

struct AttributeLayout {
  std::string name;
  int components = 0;
  ScalarType type = ScalarType::Float32;
};

class BgeoFormat final : public ParticleFormat {
 public:
  std::string name() const override { return "bgeo"; }
  std::vector<std::string> extensions() const override { return {".bgeo", ".bgeo.gz", ".geo"}; }
  bool sniff(std::string_view head) const override {
    return is_gzip(head) || head.substr(0, 4) == "Bgeo";
  }

  ParticleSet read(const std::filesystem::path& path) const override { return parse(read_file_bytes(path), path); }

  bool can_parse_memory() const override { return true; }
  ParticleSet parse(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) const override {
    const std::string_view head(reinterpret_cast<const char*>(bytes.data()), std::min<std::size_t>(bytes.size(), 4));
    if (!is_gzip(head)) return parse_plain(bytes, path);
    const std::vector<std::uint8_t> plain = gunzip(bytes, path, gzip_output_limit(bytes.size()));
    return parse_plain(plain, path);
  }

  bool can_write() const override { return true; }
  // Writes the Partio layout, gzip-compressed, like SPlisHSPlasH does.
  void write(const ParticleSet& set, const std::filesystem::path& path) const override {
    std::vector<std::uint8_t> b = {'B', 'g', 'e', 'o', 'V'};
    auto be32 = [&b](std::uint32_t v) {
      for (int s = 24; s >= 0; s -= 8) b.push_back(static_cast<std::uint8_t>(v >> s));
    };
    auto bef = [&be32](float f) {
      std::uint32_t u;
      std::memcpy(&u, &f, 4);
      be32(u);
    };
    be32(5);
    const std::uint32_t header[8] = {static_cast<std::uint32_t>(set.size()), 0, 0, 0,
                                     static_cast<std::uint32_t>(set.attributes.size()), 0, 0, 0};
    for (std::uint32_t h : header) be32(h);
    for (const auto& a : set.attributes) {
      b.push_back(static_cast<std::uint8_t>(a.name.size() >> 8));
      b.push_back(static_cast<std::uint8_t>(a.name.size()));
      b.insert(b.end(), a.name.begin(), a.name.end());
      b.push_back(0);
      b.push_back(static_cast<std::uint8_t>(a.components));
      be32(a.type == ScalarType::Int32 ? kInt : (a.components == 3 ? kVector : kFloat));
      for (int c = 0; c < a.components; ++c) be32(0);
    }
    for (std::size_t i = 0; i < set.size(); ++i) {
      bef(set.positions[i].x), bef(set.positions[i].y), bef(set.positions[i].z), bef(1.0f);
      for (const auto& a : set.attributes)
        for (int c = 0; c < a.components; ++c) {
          const std::size_t k = i * a.components + c;
          if (a.type == ScalarType::Int32) be32(static_cast<std::uint32_t>(a.ints[k]));
          else bef(a.floats[k]);
        }
    }
    b.push_back(0x00);
    b.push_back(0xff);
    write_gzip_file(path, b);
  }

 private:
  static ParticleSet parse_plain(std::span<const std::uint8_t> bytes, const std::filesystem::path& path) {
    ByteReader in(bytes.data(), bytes.size(), path);
    if (bytes.size() < 4 || std::string_view(reinterpret_cast<const char*>(bytes.data()), 4) != "Bgeo")
      in.fail("not a BGEO file: magic \"Bgeo\" not found");
    in.take(4, "magic");
    if (in.u8("version marker") != 'V') throw IoError(path, "expected version marker 'V'", 4);
    const std::int32_t version = in.be_i32("version");
    if (version != 5) throw IoError(path, "unsupported BGEO version " + std::to_string(version) + " (only 5)", 5);

    const char* header_names[] = {"point count",          "primitive count",       "point group count",
                                  "primitive group count", "point attribute count", "vertex attribute count",
                                  "primitive attribute count", "detail attribute count"};
    std::int32_t counts[8];
    for (int k = 0; k < 8; ++k) {
      const std::size_t at = in.offset();
      counts[k] = in.be_i32(header_names[k]);
      if (counts[k] < 0) throw IoError(path, std::string("negative ") + header_names[k], at);
    }
    const auto n_points = static_cast<std::size_t>(counts[0]);
    const int n_attributes = counts[4];

    std::vector<AttributeLayout> layout;
    std::size_t record_bytes = 16;  // P as x y z w
    for (int a = 0; a < n_attributes; ++a) {
      AttributeLayout attr;
      const std::uint16_t name_length = in.be_u16("attribute name length");
      const auto* name = in.take(name_length, "attribute name");
      attr.name.assign(reinterpret_cast<const char*>(name), name_length);
      const std::size_t size_at = in.offset();
      const std::uint16_t size = in.be_u16("attribute size");
      const std::size_t type_at = in.offset();
      const std::int32_t type = in.be_i32("attribute type");
      if (size < 1 || size > 4)
        throw IoError(path, "attribute \"" + attr.name + "\" has " + std::to_string(size) +
                                " components; 1 to 4 are supported", size_at);
      attr.components = size;
      switch (type) {
        case kFloat:
        case kVector:
          attr.type = ScalarType::Float32;
          in.take(4u * size, "attribute default");
          break;
        case kInt:
          attr.type = ScalarType::Int32;
          in.take(4u * size, "attribute default");
          break;
        case kIndex: {
          attr.type = ScalarType::Int32;
          const std::int32_t n_strings = in.be_i32("index attribute string count");
          if (n_strings < 0) in.fail("negative string count of index attribute \"" + attr.name + "\"");
          for (std::int32_t s = 0; s < n_strings; ++s) in.take(in.be_u16("string length"), "index attribute string");
          break;
        }
        default:
          throw IoError(path, "attribute \"" + attr.name + "\" has unknown type " + std::to_string(type) +
                                  " (known: 0 float, 1 int, 4 index, 5 vector)", type_at);
      }
      record_bytes += 4u * size;
      layout.push_back(std::move(attr));
    }

    // Check the claimed count against what the file holds before allocating anything for it.
    if (n_points > in.remaining() / record_bytes)
      in.fail("header claims " + std::to_string(n_points) + " points of " + std::to_string(record_bytes) +
              " bytes each, but only " + std::to_string(in.remaining()) + " bytes follow");

    ParticleSet set;
    set.positions.resize(n_points);
    for (const auto& attr : layout) {
      Attribute out;
      out.name = attr.name;
      out.type = attr.type;
      out.components = attr.components;
      (attr.type == ScalarType::Float32 ? out.floats.resize(n_points * attr.components)
                                        : out.ints.resize(n_points * attr.components));
      set.attributes.push_back(std::move(out));
    }
    const std::uint8_t* p = in.take(n_points * record_bytes, "point records");
    for (std::size_t i = 0; i < n_points; ++i) {
      set.positions[i] = {load_be_f32(p), load_be_f32(p + 4), load_be_f32(p + 8)};
      p += 16;
      for (auto& attr : set.attributes) {
        for (int c = 0; c < attr.components; ++c, p += 4) {
          const std::size_t k = i * attr.components + c;
          if (attr.type == ScalarType::Float32) attr.floats[k] = load_be_f32(p);
          else attr.ints[k] = static_cast<std::int32_t>(load_be_u32(p));
        }
      }
    }
    return set;
  }
};

}  // namespace

std::unique_ptr<ParticleFormat> make_bgeo_particle_format() { return std::make_unique<BgeoFormat>(); }

}  // namespace surfrec::io::detail
