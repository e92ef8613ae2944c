#pragma once
/// \file
/// \brief Fixed-radius neighbourhood search over particle positions.

#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/core/types.hpp"

namespace surfrec::neighbors {

/// \brief Neighbour sets in compressed-row form: the neighbours of query q are
/// `indices[offsets[q]] … indices[offsets[q+1]-1]` (particle indices, in no particular order).
/// \ingroup neighbors
struct NeighborList {
  std::vector<std::uint64_t> offsets{0};
  std::vector<std::uint32_t> indices;
  std::size_t size() const { return offsets.size() - 1; }
};

/// \brief Finds, for each particle, all particles within a radius (itself included).
///
/// Usage: build() once per frame, then query() consecutive ranges of particles; each call
/// returns the neighbour lists of one range, so memory stays bounded however many particles
/// there are. Implementations parallelise internally with OpenMP; query() is const and may be
/// called concurrently.
/// \ingroup neighbors
class NeighborSearch {
 public:
  virtual ~NeighborSearch() = default;
  /// \brief Registry name.
  virtual std::string name() const = 0;
  /// \brief Indexes `positions` (kept by reference until the next build) for searches of `radius`.
  /// \throw InvalidInput if radius ≤ 0; Cancelled if ctx is cancelled.
  virtual void build(std::span<const Vec3f> positions, float radius, Context& ctx) = 0;
  /// \brief Neighbours (distance < radius, self included) of particles first … last−1, into `out`
  /// (cleared first; out.size() == last − first afterwards).
  virtual void query(std::size_t first, std::size_t last, NeighborList& out) const = 0;

  /// \brief The order the search stores the particles in, if it keeps them in one of its own
  /// (spatially coherent: the stored particle k is particle storage_order()[k]); empty if it
  /// keeps none, and then the stored numbering is the particles' own.
  virtual std::span<const std::uint32_t> storage_order() const { return {}; }
  /// \brief The positions in storage order (empty when storage_order() is).
  virtual std::span<const Vec3f> stored_positions() const { return {}; }
  /// \brief query() in the stored numbering, for the queries first … last−1 and the neighbours
  /// returned alike: for stored particle k, the neighbours query() gives for particle
  /// storage_order()[k], in the same order, each as its stored number. Passes over every particle's
  /// neighbours then read memory in spatial order.
  virtual void query_stored(std::size_t first, std::size_t last, NeighborList& out) const { query(first, last, out); }
};

/// \brief Registry: "spatial_hash" (spec §2.2), "sorted_grid" (z-curve sorted cells), "brute_force" (tests).
Registry<NeighborSearch>& neighbor_search_registry();

}  // namespace surfrec::neighbors
