// Marching Cubes (Lorensen & Cline 1987) over the sparse grid, with a generated case table and
// face-consistent resolution of ambiguous faces (so neighbouring cells always agree: the mesh is
// closed). By default ("ambiguity": "separate") the two inside corners of an ambiguous face are
// always kept apart: the plain 256-case table, with the same polygons in every cell as the classic
// tables other tools use (split into triangles along other diagonals in many cases, as the table is
// generated, not transcribed). "asymptotic_decider" decides each such face by its bilinear saddle value
// (Nielson & Hamann 1991), which follows thin sheets better.
#include "../builtins.hpp"
#include "block_extraction.hpp"
#include "mc_table.hpp"
#include "surfrec/config/param_reader.hpp"

namespace surfrec::recon {
namespace {

class McPolygonizer {
 public:
  static constexpr int kDirections = 3;
  static constexpr std::array<std::array<int, 3>, 3> kOffsets{{{1, 0, 0}, {0, 1, 0}, {0, 0, 1}}};

  explicit McPolygonizer(bool asymptotic_decider) : decider_(asymptotic_decider), table_(detail::McTable::instance(asymptotic_decider)) {
    for (int e = 0; e < 12; ++e)
      edges_[e] = {static_cast<std::uint8_t>(detail::mc_edge_origin(e)), static_cast<std::uint8_t>(detail::mc_edge_axis(e))};
    for (int l = 0; l < 4; ++l) edges_[12 + l] = {static_cast<std::uint8_t>(detail::EdgeRef::kCentre | l), 0};
  }

  std::uint16_t cell_index(const float (&v)[8]) const {
    int index = 0;
    // Written with a branch: GCC 12 with -fsanitize=undefined miscompiles `index |= (v[k] > 0) << k`
    // here to 0 (docs/reliability.md); any compiler turns this form into branch-free code as well.
    for (int k = 0; k < 8; ++k)
      if (v[k] > 0) index |= 1 << k;
    if (decider_) {
      const auto& faces = detail::mc_faces();
      for (int f = 0; f < 6; ++f) {
        if (!detail::mc_face_is_ambiguous(index & 0xff, f)) continue;
        const double a = v[faces[f][0]], b = v[faces[f][1]], c = v[faces[f][2]], d = v[faces[f][3]];
        // Bilinear saddle value (ac − bd)/(a + c − b − d); > 0 joins the inside corners.
        const double saddle = (a * c - b * d) / (a + c - b - d);
        if (saddle > 0) index |= 1 << (8 + f);
      }
    }
    return static_cast<std::uint16_t>(index);
  }

  template <class Emit>
  void triangles(std::uint16_t index, Emit&& emit) const {
    for (const std::uint8_t* e = table_.begin(index); e != table_.end(index); e += 3)
      emit(edges_[e[0]], edges_[e[1]], edges_[e[2]]);
  }

 private:
  bool decider_;
  const detail::McTable& table_;
  std::array<detail::EdgeRef, 16> edges_{};
};

class MarchingCubes final : public SurfaceExtractor {
 public:
  explicit MarchingCubes(bool asymptotic_decider) : asymptotic_decider_(asymptotic_decider) {}
  std::string name() const override { return "marching_cubes"; }
  using SurfaceExtractor::extract;
  TriangleMesh extract(const levelset::Field& field, Context& ctx, MemoryBudget* budget,
                       ExtractionStats* stats) const override {
    const McPolygonizer polygonizer(asymptotic_decider_);
    return detail::extract_streamed(field, polygonizer, ctx, budget, stats);
  }

 private:
  bool asymptotic_decider_;
};

}  // namespace
}  // namespace surfrec::recon

namespace surfrec::detail {
std::unique_ptr<recon::SurfaceExtractor> make_marching_cubes(config::ParamReader& reader) {
  const std::string ambiguity =
      reader.choice("ambiguity", "separate", {"separate", "asymptotic_decider"},
                    "how faces with alternating corner signs are split: bilinear saddle test, or always "
                    "keep inside corners apart (the plain 256-case table)");
  return std::make_unique<recon::MarchingCubes>(ambiguity == "asymptotic_decider");
}
}  // namespace surfrec::detail
