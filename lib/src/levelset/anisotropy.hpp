#pragma once
/// \file
/// \brief Per-particle anisotropic kernels after Yu & Turk, "Reconstructing Surfaces of
/// Particle-Based Fluids Using Anisotropic Kernels" (ACM TOG 2013), §4: a weighted covariance of
/// each particle's neighbours, its eigen decomposition with clamped eigenvalues, the kernel shape
/// G, and the Laplacian-smoothed centre. Private to the library.
///
/// Units: G is kept as the dimensionless A = h·G, so that the kernel of particle j is
/// W_j(x) = det(A_j) · W(|A_j (x − x̄_j)|), W the isotropic kernel (its table), and A = I gives
/// W back exactly.

#include <array>
#include <cstdint>
#include <span>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/core/types.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"

namespace surfrec::levelset::detail {

/// \brief The parameters of the paper, with our normalisation (see the level set's description).
struct AnisotropyParams {
  float neighborhood_radius = 0;  ///< r_i, world units: neighbours within it shape the kernel
  double k_r = 5;                 ///< largest ratio of the largest to the smallest eigenvalue (4 in the paper)
  double k_s = 1;                 ///< scale of the clamped eigenvalues of an isotropic neighbourhood (1: about the isotropic kernel)
  double k_s_flat = 1.6;          ///< the scale of a flat neighbourhood's (smallest eigenvalue at the k_r clamp)
  double flat_stretch = 1.5;      ///< further factor on a flat kernel's long axes (along the surface)
  double k_n = 0.5;               ///< the sphere of particles with few neighbours, relative to the isotropic kernel
  int min_neighbors = 2;          ///< N_ε: particles with at most this many other neighbours stay spheres
  double max_stretch = 2;         ///< largest semi-axis, relative to the isotropic support (bounds the reach)
  double lambda = 0.5;            ///< centre smoothing: x̄ = (1 − λ) x + λ · weighted mean of the neighbours (0.9 in the paper)
  /// Eigenvalues divided by their geometric mean (every kernel keeps the isotropic volume) rather
  /// than by reference_variance() (kernels grow with the spread of their neighbours).
  bool volume_preserving = false;
  /// Passes of covariance smoothing before the decomposition: each replaces a particle's
  /// covariance by the weighted mean (same weights as the covariance) of its neighbours' (an
  /// addition to the paper; it steadies the kernels of jittered flat surfaces).
  int covariance_smoothing = 2;
  /// The surface passes (not in the paper; 0 turns each off). A particle is flat where its
  /// neighbourhood's flatness (as the scale uses it: 1 − the clamp position of its smallest
  /// eigenvalue) reaches surface_flatness; two flat particles share a surface where their normals
  /// (the smallest eigenvalue's vectors, turned away from the neighbourhood's mean) agree to
  /// surface_agreement. First surface_covariance passes replace each flat particle's covariance by
  /// the weighted mean of those of the flat neighbours on its surface (kernels as steady as the
  /// surface, not mixed with the layer below); then surface_smoothing passes move each flat
  /// particle's centre along its normal to the weighted mean offset of those neighbours' centres,
  /// in all by at most surface_max_shift times neighborhood_radius, and the densities are taken
  /// again at the particles moved so (see compute_kernels()).
  int surface_covariance = 8;
  int surface_smoothing = 12;
  double surface_flatness = 0.3;
  double surface_agreement = 0.9;
  double surface_max_shift = 0.0625;
  /// With covariance smoothing: the most bytes of neighbour lists (indices and offsets) kept from
  /// the first pass for the smoothing passes (beyond it every pass queries the search again). Not a parameter of the
  /// kernels: their values are the same either way.
  std::size_t kept_list_bytes = std::size_t{512} << 20;
};

/// \brief Whether compute_kernels() keeps the neighbourhoods (covariance smoothing or surface passes).
inline bool keeps_neighbourhoods(const AnisotropyParams& p) {
  return p.covariance_smoothing > 0 || p.surface_covariance > 0 || p.surface_smoothing > 0;
}

/// \brief Eigenvalues (descending) and unit eigenvectors (`vectors[k]` belongs to `values[k]`) of
/// a symmetric 3×3 matrix given as {xx, xy, xz, yy, yz, zz}, by cyclic Jacobi rotations (accurate
/// for repeated and zero eigenvalues; always finite for finite input; a right-handed frame).
struct SymmetricEigen {
  std::array<double, 3> values{};
  std::array<std::array<double, 3>, 3> vectors{};
};
SymmetricEigen symmetric_eigen(const std::array<double, 6>& m);

/// \brief One particle's kernel: the smoothed centre x̄, A = h·G as {xx, xy, xz, yy, yz, zz},
/// det(A), and the half extents of its support box around x̄ in units of the isotropic support
/// (the support of W_j is the ellipsoid |A (x − x̄)| < H).
struct ParticleKernel {
  Vec3f centre;
  std::array<float, 6> A{1, 0, 0, 1, 0, 1};
  float det = 1;
  std::array<float, 3> reach{1, 1, 1};
  bool spherical = true;  ///< too few neighbours (or a degenerate neighbourhood): a sphere
};

/// \brief The kernel of a particle at `x` from its neighbours (other particles, `x` itself may be
/// among them: it adds nothing to the covariance). Degenerate neighbourhoods (none, duplicates,
/// collinear or coplanar ones) give finite kernels: clamped ellipsoids or, with at most
/// `min_neighbors` others, spheres.
ParticleKernel kernel_of(Vec3f x, std::span<const Vec3f> neighbours, const AnisotropyParams& params);

/// \brief What a particle's neighbourhood gives before the decomposition: the smoothed centre, the
/// weighted covariance {xx, xy, xz, yy, yz, zz} about the weighted mean, and how many other
/// particles lie within the radius.
struct Neighbourhood {
  Vec3f centre;
  std::array<double, 6> covariance{};
  int others = 0;
  bool empty = true;  ///< no neighbour within the radius (not even the particle itself)
};
Neighbourhood neighbourhood_of(Vec3f x, std::span<const Vec3f> neighbours, const AnisotropyParams& params);

/// \brief The kernel of a neighbourhood (its covariance possibly smoothed): kernel_of() is
/// kernel_from(neighbourhood_of()).
ParticleKernel kernel_from(const Neighbourhood& hood, const AnisotropyParams& params);

/// \brief kernel_of() for every particle, neighbours from `search` (built over `positions` with a
/// radius ≥ params.neighborhood_radius), in parallel; with covariance smoothing or surface passes,
/// every particle's neighbourhood is kept and smoothed before the decompositions
/// (kernel_bytes_per_particle()), over the first pass's neighbour lists where they fit in
/// params.kept_list_bytes. If `densities` is given, the same neighbour lists also give every
/// particle's SPH density Σ_j W(|x_i − x_j|) under `density_kernel` (the search's radius must then
/// be its support), the values compute_densities() gives; where surface_smoothing moved centres,
/// the densities are those of the positions moved by the same steps (without eq. 6's smoothing),
/// so that a particle's volume matches where its kernel now sits. The surface passes' links (8
/// bytes per same-surface neighbour of each flat particle, counted before they are made) are
/// reserved in `budget` if given, which throws InvalidInput naming them when they do not fit.
std::vector<ParticleKernel> compute_kernels(std::span<const Vec3f> positions, const neighbors::NeighborSearch& search,
                                            const AnisotropyParams& params, Context& ctx,
                                            const kernels::KernelTable* density_kernel = nullptr,
                                            std::vector<float>* densities = nullptr, MemoryBudget* budget = nullptr);

/// \brief True if the flatness of covariance `m` is certainly below params.surface_flatness, from
/// Gershgorin's discs alone (every eigenvalue lies within [a_ii − r_i, a_ii + r_i], r_i the rest of
/// row i): the surface passes then need no decomposition of it. flatness < f exactly when
/// λ_min / λ_max > 1/k_r + (1 − f)(1 − 1/k_r); a margin keeps the decision that of the decomposed
/// eigenvalues.
bool surely_not_flat(const std::array<double, 6>& m, const AnisotropyParams& params);

/// \brief The most compute_kernels() holds per particle at once: the kernels, and with covariance
/// smoothing or surface passes the neighbourhoods and a pass's smoothed covariances (or the
/// surface passes' normals and steps).
std::size_t kernel_bytes_per_particle(const AnisotropyParams& params);

/// \brief The per-axis variance of neighbours spread uniformly over a ball of radius R under the
/// weights w = 1 − (d/R)³: 0.15 R². A full neighbourhood's covariance divided by it is about the
/// identity, which is how the eigenvalues are made dimensionless.
constexpr double reference_variance(double R) { return 0.15 * R * R; }

}  // namespace surfrec::levelset::detail
