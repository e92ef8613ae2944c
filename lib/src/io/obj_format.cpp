// Wavefront OBJ meshes: `v` positions, `vn` normals (one per vertex, referenced as v//n), `f` faces
// (triangles, and quads where post-processing made them). Text only; per-vertex attributes other
// than normals have no place in OBJ (they stay on .ply, .vtk and .vtp). The reader takes what
// common exporters write: `f` corners as v, v/t, v//n or v/t/n, negative (relative) indices,
// polygons of more than four corners fanned into triangles; other statements are skipped.
#include <array>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <string>
#include <string_view>

#include "formats.hpp"
#include "surfrec/core/error.hpp"
#include "surfrec/io/file_util.hpp"

namespace surfrec::io::detail {

namespace {

// Appends "x y z" with the shortest text that reads back to the same floats.
void append_vec3(std::string& out, const char* tag, Vec3f p) {
  char buffer[96];
  char* end = buffer;
  for (const char* c = tag; *c; ++c) *end++ = *c;
  for (int a = 0; a < 3; ++a) {
    *end++ = ' ';
    end = std::to_chars(end, buffer + sizeof buffer, p[a]).ptr;
  }
  *end++ = '\n';
  out.append(buffer, end);
}

void append_index(std::string& out, std::uint32_t i) {
  char buffer[16];
  out.append(buffer, std::to_chars(buffer, buffer + sizeof buffer, i).ptr);
}

template <std::size_t N>
void append_face(std::string& out, const std::array<std::uint32_t, N>& cell, bool normals) {
  out += 'f';
  for (std::uint32_t v : cell) {
    out += ' ';
    append_index(out, v + 1);
    if (normals) {
      out += "//";
      append_index(out, v + 1);
    }
  }
  out += '\n';
}

// The parser of one file: line by line, errors with the line number.
class ObjParser {
 public:
  ObjParser(std::string_view text, const std::filesystem::path& name) : text_(text), name_(name) {}

  TriangleMesh parse() {
    for (std::size_t pos = 0; pos < text_.size();) {
      const std::size_t eol = std::min(text_.find('\n', pos), text_.size());
      ++line_;
      statement(text_.substr(pos, eol - pos));
      pos = eol + 1;
    }
    finish();
    return std::move(mesh_);
  }

 private:
  [[noreturn]] void fail(const std::string& problem) const { throw IoError::at_line(name_, problem, line_); }

  void statement(std::string_view s) {
    if (!s.empty() && s.back() == '\r') s.remove_suffix(1);
    const std::size_t first = s.find_first_not_of(" \t");
    if (first == std::string_view::npos || s[first] == '#') return;
    s.remove_prefix(first);
    const std::size_t space = s.find_first_of(" \t");
    const std::string_view tag = s.substr(0, space);
    const std::string_view rest = space == std::string_view::npos ? std::string_view() : s.substr(space);
    if (tag == "v") mesh_.vertices.push_back(vec3(rest, "vertex"));
    else if (tag == "vn") normals_.push_back(vec3(rest, "normal"));
    else if (tag == "f") face(rest);
  }

  Vec3f vec3(std::string_view s, const char* what) {
    Vec3f p;
    const char* c = s.data();
    const char* end = s.data() + s.size();
    for (int a = 0; a < 3; ++a) {
      while (c < end && (*c == ' ' || *c == '\t')) ++c;
      const auto [next, ec] = std::from_chars(c, end, p[a]);
      if (ec != std::errc() || !std::isfinite(p[a])) fail(std::string(what) + " needs three finite numbers");
      c = next;
    }
    return p;
  }

  // One corner "v", "v/t", "v//n" or "v/t/n": the vertex index (0-based), and its normal's.
  std::pair<std::uint32_t, long long> corner(std::string_view token) {
    const std::size_t slash = token.find('/');
    const long long v = index(token.substr(0, slash), mesh_.vertices.size(), "vertex");
    long long n = -1;
    if (slash != std::string_view::npos) {
      const std::size_t second = token.find('/', slash + 1);
      if (second != std::string_view::npos && second + 1 < token.size())
        n = index(token.substr(second + 1), normals_.size(), "normal");
    }
    return {static_cast<std::uint32_t>(v), n};
  }

  long long index(std::string_view text, std::size_t count, const char* what) {
    long long i = 0;
    const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), i);
    if (ec != std::errc() || end != text.data() + text.size() || i == 0)
      fail("face corner \"" + std::string(text) + "\" is not a " + what + " index");
    const long long resolved = i > 0 ? i - 1 : static_cast<long long>(count) + i;  // negative: relative
    if (resolved < 0 || resolved >= static_cast<long long>(count))
      fail(std::string(what) + " index " + std::to_string(i) + " is out of range (" + std::to_string(count) + " so far)");
    return resolved;
  }

  void face(std::string_view s) {
    std::vector<std::uint32_t> corners;
    for (std::size_t pos = 0; pos < s.size();) {
      const std::size_t start = s.find_first_not_of(" \t", pos);
      if (start == std::string_view::npos) break;
      const std::size_t stop = std::min(s.find_first_of(" \t", start), s.size());
      const auto [v, n] = corner(s.substr(start, stop - start));
      corners.push_back(v);
      if (n >= 0) corner_normals_.emplace_back(v, static_cast<std::uint32_t>(n));
      pos = stop;
    }
    if (corners.size() < 3) fail("a face needs at least three corners");
    if (corners.size() == 4) {
      mesh_.quads.push_back({corners[0], corners[1], corners[2], corners[3]});
      return;
    }
    for (std::size_t k = 1; k + 1 < corners.size(); ++k) mesh_.triangles.push_back({corners[0], corners[k], corners[k + 1]});
  }

  // Vertex normals, if every vertex got one through its faces.
  void finish() {
    if (corner_normals_.empty()) return;
    std::vector<Vec3f> normals(mesh_.vertices.size());
    std::vector<bool> seen(mesh_.vertices.size(), false);
    for (const auto& [v, n] : corner_normals_) normals[v] = normals_[n], seen[v] = true;
    for (bool s : seen)
      if (!s) return;  // partial normals: leave them out
    mesh_.normals = std::move(normals);
  }

  std::string_view text_;
  std::filesystem::path name_;
  std::uint64_t line_ = 0;
  TriangleMesh mesh_;
  std::vector<Vec3f> normals_;
  std::vector<std::pair<std::uint32_t, std::uint32_t>> corner_normals_;
};

class ObjMeshFormat final : public MeshFormat {
 public:
  std::string name() const override { return "obj"; }
  std::vector<std::string> extensions() const override { return {".obj"}; }
  bool can_read() const override { return true; }
  bool can_write() const override { return true; }
  bool can_parse_memory() const override { return true; }

  TriangleMesh read(const std::filesystem::path& path) const override {
    const std::vector<std::uint8_t> bytes = read_file_bytes(path);
    return parse(bytes, path);
  }

  TriangleMesh parse(std::span<const std::uint8_t> bytes, const std::filesystem::path& name) const override {
    return ObjParser(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), name).parse();
  }

  void write(const TriangleMesh& mesh, const std::filesystem::path& path, const MeshWriteOptions&) const override {
    check_mesh_for_writing(mesh, path);
    const bool normals = mesh.normals.size() == mesh.vertices.size() && !mesh.normals.empty();
    std::ofstream out(path, std::ios::binary);
    if (!out) throw IoError(path, "cannot be opened for writing");
    // The text goes out in chunks (a string of the whole file would be two to three times the
    // mesh's own memory).
    constexpr std::size_t kChunk = kWriteChunkBytes;
    std::string text = "# surfrec\n";
    text.reserve(kChunk + 256);
    auto flush_if_full = [&] {
      if (text.size() < kChunk) return;
      out.write(text.data(), static_cast<std::streamsize>(text.size()));
      text.clear();
    };
    for (const Vec3f& v : mesh.vertices) append_vec3(text, "v", v), flush_if_full();
    if (normals)
      for (const Vec3f& n : mesh.normals) append_vec3(text, "vn", n), flush_if_full();
    for (const auto& t : mesh.triangles) append_face(text, t, normals), flush_if_full();
    for (const auto& q : mesh.quads) append_face(text, q, normals), flush_if_full();
    out.write(text.data(), static_cast<std::streamsize>(text.size()));
    out.flush();
    if (!out) throw IoError(path, "write failed (disk full?)");
  }
};

}  // namespace

std::unique_ptr<MeshFormat> make_obj_mesh_format() { return std::make_unique<ObjMeshFormat>(); }

}  // namespace surfrec::io::detail
