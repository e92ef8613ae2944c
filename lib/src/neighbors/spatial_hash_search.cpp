// Spatial hashing (spec §2.2): a uniform grid whose cell size is the search radius, with only the
// occupied cells stored in a hash map; a query visits the 27 cells around the query particle.
#include <array>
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

/// The particles of one occupied cell, with a copy of their positions so a scan reads contiguous memory.
struct Bucket {
  std::vector<std::uint32_t> index;
  std::vector<Vec3f> position;
};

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
    std::unordered_map<detail::Cell, Bucket, CellHash> cells;
    for (std::size_t i = 0; i < positions.size(); ++i) {
      if ((i & 0xffff) == 0) ctx.throw_if_cancelled();
      Bucket& bucket = cells[detail::cell_of(positions[i], inverse_cell_)];
      bucket.index.push_back(static_cast<std::uint32_t>(i));
      bucket.position.push_back(positions[i]);
    }
    cells_ = std::move(cells);
    positions_ = positions;
  }

  void query(std::size_t first, std::size_t last, NeighborList& out) const override {
    detail::check_query_range(first, last, positions_.size(), "spatial_hash");
    // Group the queries by cell (ordered by the cell's hash), so that consecutive queries reuse
    // the 27 bucket lookups of their cell.
    const std::size_t count = last - first;
    std::vector<std::uint64_t> keys(count);
    std::vector<std::uint32_t> order(count);
    for (std::size_t q = 0; q < count; ++q) {
      keys[q] = detail::hash_cell(detail::cell_of(positions_[first + q], inverse_cell_));
      order[q] = static_cast<std::uint32_t>(q);
    }
    detail::radix_sort(keys, order);
    std::vector<std::uint64_t>().swap(keys);
    detail::fill_neighbor_list<BucketCache>(
        first, last, out, order, [this](std::size_t i, detail::IndexBuffer& buffer, BucketCache& cache) {
          const Vec3f p = positions_[i];
          const detail::Cell c = detail::cell_of(p, inverse_cell_);
          if (!cache.valid || !(cache.cell == c)) {
            cache.count = 0;
            for (std::int64_t dz = -1; dz <= 1; ++dz)
              for (std::int64_t dy = -1; dy <= 1; ++dy)
                for (std::int64_t dx = -1; dx <= 1; ++dx) {
                  const auto it = cells_.find(detail::Cell{c.x + dx, c.y + dy, c.z + dz});
                  if (it != cells_.end()) cache.buckets[static_cast<std::size_t>(cache.count++)] = &it->second;
                }
            cache.cell = c;
            cache.valid = true;
          }
          for (int b = 0; b < cache.count; ++b) {
            const Bucket& bucket = *cache.buckets[static_cast<std::size_t>(b)];
            detail::scan_candidates(bucket.position.data(), bucket.index.data(), 0,
                                    static_cast<std::uint32_t>(bucket.index.size()), p, radius_squared_, buffer);
          }
        });
  }

 private:
  /// The occupied cells around the last query cell, per chunk of queries.
  struct BucketCache {
    bool valid = false;
    detail::Cell cell;
    std::array<const Bucket*, 27> buckets{};
    int count = 0;
  };

  std::span<const Vec3f> positions_;
  float radius_squared_ = 0;
  double inverse_cell_ = 0;
  std::unordered_map<detail::Cell, Bucket, CellHash> cells_;
};

}  // namespace
}  // namespace surfrec::neighbors

namespace surfrec::detail {

std::unique_ptr<neighbors::NeighborSearch> make_spatial_hash_search(config::ParamReader&) {
  // No parameters: the caller's finish() rejects any key given.
  return std::make_unique<neighbors::SpatialHashSearch>();
}

}  // namespace surfrec::detail
