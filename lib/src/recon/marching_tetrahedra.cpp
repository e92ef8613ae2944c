// Marching tetrahedra: every cube split into six tetrahedra around its main diagonal
// (Freudenthal/Kuhn split: the same in every cell, so faces match), no ambiguous cases; the
// mesh is always closed and manifold, with about twice as many triangles as Marching Cubes.
#include "../builtins.hpp"
#include "block_extraction.hpp"
#include "surfrec/config/param_reader.hpp"

namespace surfrec::recon {
namespace {

class MtPolygonizer {
 public:
  static constexpr int kDirections = 7;
  // Direction d has offset bits (d+1): x = bit 0, y = bit 1, z = bit 2.
  static constexpr std::array<std::array<int, 3>, 7> kOffsets{
      {{1, 0, 0}, {0, 1, 0}, {1, 1, 0}, {0, 0, 1}, {1, 0, 1}, {0, 1, 1}, {1, 1, 1}}};

  MtPolygonizer() {
    static constexpr int axes[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
    for (int t = 0; t < 6; ++t) {
      int corner = 0;
      tets_[t][0] = 0;
      for (int k = 0; k < 3; ++k) tets_[t][k + 1] = corner |= 1 << axes[t][k];
    }
    // Per tetrahedron and sign pattern, triangles oriented with the normal pointing to the outside
    // vertices: decided once from edge midpoints.
    for (int t = 0; t < 6; ++t)
      for (int bits = 1; bits < 15; ++bits) build_case(t, bits);
  }

  std::uint16_t cell_index(const float (&v)[8]) const {
    int index = 0;
    for (int k = 0; k < 8; ++k)  // a branch, not a shifted comparison: see McPolygonizer::cell_index
      if (v[k] > 0) index |= 1 << k;
    return static_cast<std::uint16_t>(index);
  }

  template <class Emit>
  void triangles(std::uint16_t index, Emit&& emit) const {
    for (int t = 0; t < 6; ++t) {
      int bits = 0;
      for (int k = 0; k < 4; ++k) bits |= ((index >> tets_[t][k]) & 1) << k;
      const auto& list = cases_[t][bits];
      for (std::size_t i = 0; i + 2 < list.size(); i += 3) emit(list[i], list[i + 1], list[i + 2]);
    }
  }

 private:
  static Vec3f corner_position(int c) {
    return {static_cast<float>(c & 1), static_cast<float>((c >> 1) & 1), static_cast<float>((c >> 2) & 1)};
  }
  static detail::EdgeRef edge(int a, int b) {
    const int lo = a & b;  // tetrahedron edges join corners whose bits nest
    const int step = (a | b) ^ lo;
    return {static_cast<std::uint8_t>(lo), static_cast<std::uint8_t>(step - 1)};
  }
  void build_case(int t, int bits) {
    std::vector<int> in, out;
    for (int k = 0; k < 4; ++k) ((bits >> k) & 1 ? in : out).push_back(tets_[t][k]);
    std::vector<std::pair<int, int>> poly;  // crossing edges (inside corner, outside corner)
    if (in.size() == 1 || out.size() == 1) {
      const bool one_in = in.size() == 1;
      const int apex = one_in ? in[0] : out[0];
      for (int o : one_in ? out : in) poly.push_back(one_in ? std::make_pair(apex, o) : std::make_pair(o, apex));
    } else {  // quad: cycle in0-out0, in0-out1, in1-out1, in1-out0
      poly = {{in[0], out[0]}, {in[0], out[1]}, {in[1], out[1]}, {in[1], out[0]}};
    }
    Vec3f centre_in{}, centre_out{};
    for (int c : in) centre_in += corner_position(c) * (1.0f / static_cast<float>(in.size()));
    for (int c : out) centre_out += corner_position(c) * (1.0f / static_cast<float>(out.size()));
    auto mid = [](std::pair<int, int> e) { return (corner_position(e.first) + corner_position(e.second)) * 0.5f; };
    const Vec3f n = cross(mid(poly[1]) - mid(poly[0]), mid(poly[2]) - mid(poly[0]));
    if (dot(n, centre_out - centre_in) < 0) std::reverse(poly.begin(), poly.end());
    auto& list = cases_[t][bits];
    for (std::size_t k = 1; k + 1 < poly.size(); ++k) {
      list.push_back(edge(poly[0].first, poly[0].second));
      list.push_back(edge(poly[k].first, poly[k].second));
      list.push_back(edge(poly[k + 1].first, poly[k + 1].second));
    }
  }

  int tets_[6][4]{};
  std::vector<detail::EdgeRef> cases_[6][16];
};

class MarchingTetrahedra final : public SurfaceExtractor {
 public:
  std::string name() const override { return "marching_tetrahedra"; }
  using SurfaceExtractor::extract;
  TriangleMesh extract(const levelset::Field& field, Context& ctx, MemoryBudget* budget,
                       ExtractionStats* stats) const override {
    static const MtPolygonizer polygonizer;
    return detail::extract_streamed(field, polygonizer, ctx, budget, stats);
  }
};

}  // namespace
}  // namespace surfrec::recon

namespace surfrec::detail {
std::unique_ptr<recon::SurfaceExtractor> make_marching_tetrahedra(config::ParamReader&) {
  return std::make_unique<recon::MarchingTetrahedra>();
}
}  // namespace surfrec::detail
