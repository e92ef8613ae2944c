#pragma once
/// \file
/// \brief Per-particle normalised SPH density (spec eq. 14).

#include <span>
#include <vector>

#include "surfrec/core/context.hpp"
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
/// \return one density per particle, computed in parallel in batches (bounded memory)
/// \ingroup levelset
std::vector<float> compute_densities(std::span<const Vec3f> positions, const neighbors::NeighborSearch& search,
                                     const kernels::KernelTable& kernel, Context& ctx);

}  // namespace surfrec::levelset
