#pragma once
// Which blocks of a ParticleBlocks grid an interior proof should try (the `sph` and `anisotropic`
// level sets share this). Private to the library.

#include <cstdint>
#include <vector>

#include "particle_blocks.hpp"

namespace surfrec::levelset::detail {

/// Per candidate block of `blocks`: 1 if all 27 bins around it hold particles (27 lookups each, in parallel).
std::vector<char> surrounded_blocks(const ParticleBlocks& blocks);

/// A proof of "inside" only saves work if it helps some block go unevaluated: block b is evaluated unless every
/// block in b − 1 … b + 2 (per axis) is proven, and proofs of "inside" need all 27 bins around a
/// block occupied. So only blocks within reach of a 4³ run of such blocks are worth the attempt
/// (the rest keep "unknown", which is always correct): separable erosion, then dilation, on a
/// dense grid over the candidates' box (worth_proving_sparse() where that box would be large
/// against the number of blocks: a stray particle far away). Blocks next to an empty bin may be
/// provably outside (a cheap test: the kernel at the smallest particle distance, once per
/// particle), so they are always kept.
/// `surrounded` is surrounded_blocks(blocks); returns candidate indices, ascending.
std::vector<std::uint32_t> blocks_worth_proving(const ParticleBlocks& blocks, const std::vector<char>& surrounded);

/// The rows (y, z) of a B³ block within two lattice steps, in y and z, of a neighbour flagged in
/// `exact` (see Field::evaluate_near), or'd into bit y of rows[z] (B entries, zeroed by the
/// caller). Returns true if that is every row.
bool exact_rows(int B, std::uint32_t exact, std::uint64_t* rows);

}  // namespace surfrec::levelset::detail
