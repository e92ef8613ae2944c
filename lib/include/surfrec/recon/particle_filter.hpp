#pragma once
/// \file
/// \brief Particle filters run before the level set: a bounding box (particles outside are
/// dropped) and a droplet filter (particles with too few neighbours are dropped, optionally
/// listed as spray points).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <span>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/types.hpp"

namespace surfrec::recon {

/// \brief What happens to droplets (particles with fewer than `min_neighbors` neighbours).
enum class DropletMode {
  drop,   ///< removed before the level set, counted in the statistics
  spray,  ///< removed before the level set as well, and listed (indices, positions) as spray points
};

/// \brief The most spray points listed in ParticleFilterStats (the count is always complete).
inline constexpr std::size_t max_listed_spray_points = 10000;

/// \brief The `"particle_filter"` configuration section, in world units.
/// \ingroup recon
struct ParticleFilterSettings {
  /// Lower and upper corner of the box; a particle is kept if min ≤ p ≤ max on every axis. An
  /// unset corner leaves that side unbounded; neither set: no box.
  std::optional<Vec3f> box_min, box_max;
  /// Particles with fewer than this many other particles closer than the kernel support are
  /// droplets; 0 turns the droplet filter off.
  std::uint32_t min_neighbors = 0;
  DropletMode droplets = DropletMode::drop;

  bool has_box() const { return box_min.has_value() || box_max.has_value(); }
  /// \brief True if any filter is on (otherwise filtering is skipped entirely, at no cost).
  bool active() const { return has_box() || min_neighbors > 0; }
};

/// \brief What the filters removed.
struct ParticleFilterStats {
  std::size_t particles_in = 0;             ///< particles given to the filters
  std::size_t particles_filtered_box = 0;   ///< removed by the box
  std::size_t droplets = 0;                 ///< removed by the droplet filter (after the box)
  bool spray = false;                       ///< DropletMode::spray: the lists below are filled
  /// Input indices and positions of the first max_listed_spray_points droplets, in input order.
  std::vector<std::uint32_t> spray_indices;
  std::vector<Vec3f> spray_positions;
};

/// \brief The particles that passed the filters, as input indices, and what was removed.
struct ParticleSelection {
  std::vector<std::uint32_t> kept;  ///< ascending input indices
  ParticleFilterStats stats;
};

/// \brief True if `p` lies in the (possibly half-open) box of `settings` (no box: always).
bool inside_box(Vec3f p, const ParticleFilterSettings& settings);

/// \brief For each position, the number of *other* positions closer than `radius` (|p_i − p_j| <
/// radius), counted only up to `cap` (the result is min(count, cap)); uses a grid of cells of size
/// `radius` sorted by cell, in parallel, so the cost is linear in the particles for bounded density.
/// \throw InvalidInput for a non-positive radius or a non-finite position; Cancelled via ctx.
std::vector<std::uint32_t> count_neighbors_up_to(std::span<const Vec3f> positions, float radius, std::uint32_t cap,
                                                 Context& ctx = null_context());

/// \brief Applies the box, then the droplet filter (neighbours counted among the particles inside
/// the box, within `support`), to `positions`.
/// \throw InvalidInput as count_neighbors_up_to(); Cancelled via ctx.
ParticleSelection select_particles(std::span<const Vec3f> positions, const ParticleFilterSettings& settings,
                                   float support, Context& ctx = null_context());

/// \brief The particles at `indices`: positions and every attribute, in the order of `indices`.
ParticleSet gather_particles(const ParticleView& particles, std::span<const std::uint32_t> indices);

}  // namespace surfrec::recon
