// Spatial hashing (spec §2.2): a uniform grid whose cell size is the search radius, with only the
// occupied cells stored in a hash map; a query visits the 27 cells around the query particle.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <unordered_map>
#include <vector>

#include "../builtins.hpp"
#include "search_common.hpp"
#include "surfrec/config/param_reader.hpp"

namespace surfrec::neighbors {
namespace {

struct CellHash {
  std::size_t operator()(const detail::Cell& c) const { return static_cast<std::size_t>(detail::hash_cell(c)); }
};

class SpatialHashSearch final : public NeighborSearch {
 public:
  std::string name() const override { return "spatial_hash"; }

  void build(std::span<const Vec3f> positions, float radius, Context& ctx) override {
    ctx.throw_if_cancelled();
    inverse_cell_ = detail::validate_build(positions, radius, "spatial_hash", true);
    positions_ = {};
    cells_.clear();
    radius_squared_ = radius * radius;
    std::unordered_map<detail::Cell, std::vector<std::uint32_t>, CellHash> cells;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if ((i & 0xffff) == 0) ctx.throw_if_cancelled();
      cells[detail::cell_of(positions[i], inverse_cell_)].push_back(static_cast<std::uint32_t>(i));
    }
    cells_ = std::move(cells);
    positions_ = positions;
  }

  void query(std::size_t first, std::size_t last, NeighborList& out) const override {
    detail::check_query_range(first, last, positions_.size(), "spatial_hash");
    detail::fill_neighbor_list(first, last, out, {}, [this](std::size_t i, std::vector<std::uint32_t>& buffer, detail::NoState&) {
      const Vec3f p = positions_[i];
      const detail::Cell c = detail::cell_of(p, inverse_cell_);
      for (std::int64_t dz = -1; dz <= 1; ++dz)
        for (std::int64_t dy = -1; dy <= 1; ++dy)
          for (std::int64_t dx = -1; dx <= 1; ++dx) {
            const auto it = cells_.find(detail::Cell{c.x + dx, c.y + dy, c.z + dz});
            if (it == cells_.end()) continue;
            for (const std::uint32_t j : it->second)
              if (detail::squared_distance(positions_[j], p) < radius_squared_) buffer.push_back(j);
          }
    });
  }

 private:
  std::span<const Vec3f> positions_;
  float radius_squared_ = 0;
  double inverse_cell_ = 0;
  std::unordered_map<detail::Cell, std::vector<std::uint32_t>, CellHash> cells_;
};

}  // namespace
}  // namespace surfrec::neighbors

namespace surfrec::detail {

std::unique_ptr<neighbors::NeighborSearch> make_spatial_hash_search(config::ParamReader&) {
  // No parameters: the caller's finish() rejects any key given.
  return std::make_unique<neighbors::SpatialHashSearch>();
}

}  // namespace surfrec::detail
