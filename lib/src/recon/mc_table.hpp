#pragma once
// Marching Cubes case tables, generated (not transcribed) from the cube's topology: on every face
// the crossing points are joined so that the inside corners lie to the right seen from outside,
// the segments are chained into loops, and each loop is triangulated without a diagonal that
// could also appear in the neighbouring cell. Private to the library.

#include <array>
#include <cstdint>
#include <vector>

namespace surfrec::recon::detail {

/// Cube corner c sits at (c & 1, (c >> 1) & 1, (c >> 2) & 1).
/// Cube edge e (0–11) starts at corner mc_edge_origin(e) and runs along axis mc_edge_axis(e).
inline int mc_edge_axis(int e) { return e / 4; }
int mc_edge_origin(int e);

/// The 6 cube faces, each as 4 corners in counter-clockwise order seen from outside the cube.
const std::array<std::array<int, 4>, 6>& mc_faces();

/// Triangles (triples of cube edges, counter-clockwise seen from outside the fluid) for every
/// corner sign pattern (bit c set = corner c inside) and face choice (bit f set = on face f, if it
/// is ambiguous, the two inside corners are joined). Index: case | (face_bits << 8).
class McTable {
 public:
  /// Codes ≥ kCentreCode in a triangle stand for an extra vertex at the centre of loop
  /// (code − kCentreCode) of the cell, used where no diagonal is safe (never in the 256 plain cases).
  static constexpr std::uint8_t kCentreCode = 12;
  /// The 256 plain cases (no face choices; index < 256), or all 2¹⁴ configurations.
  static const McTable& instance(bool with_face_choices);
  /// Triangles of one configuration, as a flat list of edge indices (3 per triangle).
  const std::uint8_t* begin(int index) const { return edges_.data() + offsets_[index]; }
  const std::uint8_t* end(int index) const { return edges_.data() + offsets_[index + 1]; }
  int triangle_count(int index) const { return (offsets_[index + 1] - offsets_[index]) / 3; }
  /// Loops (polygons) found while generating, for tests: number of configurations whose loops
  /// needed a non-fan triangulation.
  int non_fan_cases() const { return non_fan_cases_; }
  /// Loops triangulated around an extra centre vertex.
  int centre_loops() const { return centre_loops_; }

 private:
  explicit McTable(int configurations);
  std::vector<std::uint32_t> offsets_;
  std::vector<std::uint8_t> edges_;
  int non_fan_cases_ = 0;
  int centre_loops_ = 0;
};

/// True if face f of the cube (see mc_faces()) has its corners inside/outside alternating.
bool mc_face_is_ambiguous(int case_bits, int face);

}  // namespace surfrec::recon::detail
