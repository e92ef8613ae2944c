// The O(N²) all-pairs search: the test oracle the other searches are checked against.
#include <cstddef>
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "../builtins.hpp"
#include "search_common.hpp"
#include "surfrec/config/param_reader.hpp"

namespace surfrec::neighbors {
namespace {

class BruteForceSearch final : public NeighborSearch {
 public:
  std::string name() const override { return "brute_force"; }

  void build(std::span<const Vec3f> positions, float radius, Context& ctx) override {
    ctx.throw_if_cancelled();
    detail::validate_build(positions, radius, "brute_force", false);
    positions_ = positions;
    radius_squared_ = radius * radius;
  }

  void query(std::size_t first, std::size_t last, NeighborList& out) const override {
    detail::check_query_range(first, last, positions_.size(), "brute_force");
    detail::fill_neighbor_list(first, last, out, {},
                               [this](std::size_t i, detail::IndexBuffer& buffer, detail::NoState&) {
                                 const Vec3f p = positions_[i];
                                 const std::size_t n = positions_.size();
                                 for (std::size_t j = 0; j < n; ++j)
                                   if (detail::squared_distance(positions_[j], p) < radius_squared_)
                                     buffer.push_back(static_cast<std::uint32_t>(j));
                               });
  }

 private:
  std::span<const Vec3f> positions_;
  float radius_squared_ = 0;
};

}  // namespace
}  // namespace surfrec::neighbors

namespace surfrec::detail {

std::unique_ptr<neighbors::NeighborSearch> make_brute_force_search(config::ParamReader&) {
  // No parameters: the caller's finish() rejects any key given.
  return std::make_unique<neighbors::BruteForceSearch>();
}

}  // namespace surfrec::detail
