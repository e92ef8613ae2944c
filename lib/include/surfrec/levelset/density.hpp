#pragma once
/// \file
/// \brief Per-particle normalised SPH density (spec eq. 14).

#include <span>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/core/types.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

namespace surfrec::levelset {

/// \brief ρ_i = Σ_j W(x_i − x_j; h) over all particles j within the kernel support, i included
/// (spec eq. 14). Dimensionless times 1/volume: a particle in a regular lattice of spacing d has
/// ρ ≈ 1/d³.
/// \param positions particle positions
/// \param search a search already built over `positions` with radius = `kernel.support()`
/// \param kernel the kernel table W(r²)
/// \param ctx progress ("densities") and cancellation
/// \param budget if given, the densities and the neighbour lists of a batch are reserved in it
/// \return one density per particle, computed in parallel in batches of neighbour lists sized from
///         a probe of the neighbour count (a few tens of MB)
/// \throw InvalidInput if the support holds implausibly many particles (more than
///         kMaxMeanNeighbors on average: a particle radius or smoothing length in the wrong unit),
///         naming the parameters, before any large allocation
/// \ingroup levelset
std::vector<float> compute_densities(std::span<const Vec3f> positions, const neighbors::NeighborSearch& search,
                                     const kernels::KernelTable& kernel, Context& ctx, MemoryBudget* budget = nullptr);

/// \brief The mean neighbour count of `search` (built over n particles with the kernel's support)
/// from a probe of a few particles.
/// \throw InvalidInput if it is above kMaxMeanNeighbors, with the message compute_densities() gives
double check_mean_neighbors(std::size_t n, const neighbors::NeighborSearch& search, const kernels::KernelTable& kernel);

/// \brief Mean neighbour count above which compute_densities() refuses (an SPH fluid has 30–60;
/// a particle radius ten times too large gives about 30,000).
inline constexpr double kMaxMeanNeighbors = 5000;

}  // namespace surfrec::levelset
