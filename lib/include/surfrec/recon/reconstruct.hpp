#pragma once
/// \file
/// \brief The whole pipeline for one frame: particles → densities → level set → mesh.

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "surfrec/core/context.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/level_set.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"
#include "surfrec/post/post_step.hpp"
#include "surfrec/recon/particle_filter.hpp"
#include "surfrec/recon/surface_extractor.hpp"

namespace surfrec::recon {

/// \brief Reconstruction parameters in absolute units (the config layer converts from multiples
/// of the particle radius).
/// \ingroup recon
struct ReconstructionParams {
  float particle_radius = 0.025f;  ///< r, world units
  float smoothing_length = 0.05f;  ///< h, world units; kernel support is 2h
  float cube_size = 0.025f;        ///< lattice spacing of the level-set grid, world units
  float iso_value = 0.6f;          ///< c of eq. 12, in (0, 1)
  /// Limit on the reconstruction's large allocations (MemoryBudget), bytes; MemoryBudget::unlimited for none.
  std::uint64_t memory_budget_bytes = MemoryBudget::unlimited;
};

/// \brief The exchangeable components of a pipeline.
/// \ingroup recon
struct Pipeline {
  ReconstructionParams params;
  ParticleFilterSettings particle_filter;  ///< applied before the neighbour search (off by default)
  std::unique_ptr<kernels::Kernel> kernel;
  std::unique_ptr<neighbors::NeighborSearch> neighbor_search;
  std::unique_ptr<levelset::LevelSet> level_set;
  std::unique_ptr<SurfaceExtractor> extractor;
  std::vector<std::unique_ptr<post::PostStep>> post_steps;  ///< run in order after extraction
  /// Also return the level set's samples (Reconstruction::level_set), every reached block evaluated,
  /// for volume output (.vdb). Off by default: the streamed extraction never holds the whole grid.
  bool keep_level_set = false;
};

/// \brief Wall time of one stage, and the mesh size after it (0 before extraction).
struct StageTime {
  std::string name;
  double seconds = 0;
  std::size_t vertices = 0, triangles = 0;
  std::uint64_t peak_rss_bytes = 0;  ///< process peak so far, after the stage
};

/// \brief Metrics of one reconstruction.
/// \ingroup recon
struct ReconstructionStats {
  std::size_t particles = 0;  ///< particles reconstructed (after the particle filter)
  std::size_t vertices = 0, triangles = 0;
  ParticleFilterStats particle_filter;  ///< what the particle filter removed (particles_in: all given)
  std::vector<StageTime> stages;  ///< in pipeline order
  double seconds = 0;             ///< total wall time
  std::uint64_t peak_rss_bytes = 0;
  std::size_t grid_blocks = 0;       ///< level-set blocks whose samples were evaluated
  std::uint64_t grid_bytes = 0;      ///< most level-set samples held at once (the streamed window), bytes
  std::size_t field_blocks = 0;      ///< blocks the particles may reach
  std::size_t proven_inside_blocks = 0, proven_outside_blocks = 0;  ///< classified without evaluation
  std::size_t surface_cell_blocks = 0;  ///< blocks of cells that may hold surface
  std::uint64_t working_peak_bytes = 0;  ///< peak of the reserved working set (MemoryBudget::peak)
  std::vector<std::string> warnings;
};

/// \brief Result of reconstruct_surface().
struct Reconstruction {
  TriangleMesh mesh;
  ReconstructionStats stats;
  std::vector<float> densities;  ///< per reconstructed particle (empty if the level set computes none)
  /// The particles reconstructed (with all attributes) when the particle filter removed some;
  /// empty otherwise: then they are the input particles. `densities` belong to these.
  std::optional<ParticleSet> filtered_particles;
  /// The level set's samples at every block the particles reach, if Pipeline::keep_level_set.
  std::shared_ptr<const levelset::SparseGrid> level_set;
};

/// \brief What a caller of reconstruct_surface() will not read afterwards, so that it can be freed
/// early (it lowers a frame's peak memory by the particles' size).
struct EarlyRelease {
  /// If set, called at most once, as soon as nothing reads the particles any more: the level set
  /// holds its own sorted copy of the positions (or the particle filter made a copy), and no post
  /// step and no volume output reads them. The caller may then free them; the view given to
  /// reconstruct_surface() must not be read after that.
  std::function<void()> particles;
  /// Leave Reconstruction::densities empty unless a post step or a volume output reads them.
  bool densities = false;
  /// With `densities`: give the level set's particle copies back to the system as the extraction
  /// passes them (LevelSetInput::single_pass), so that they and the mesh do not peak together.
  /// A caller that reconstructs more frames in the same process may turn it off: the next frame
  /// reuses that memory and pays a page fault for every page given back (a batch of ten
  /// 318k-particle frames ran 4 % slower with it).
  bool pages = true;
};

/// \brief Reconstructs the surface of one frame.
///
/// Stages: the particle filter (if one is on: stage "particle_filter"; particles outside the box
/// and droplets are removed, with all their attributes, and everything after sees only the rest;
/// if it removes every particle, the mesh is empty and a warning says why), neighbour search (if the level set needs it), densities (eq. 14), classification (blocks
/// proven inside or outside), then splat and extraction, which are streamed together slab by slab
/// (Φ, eq. 12, is evaluated for the blocks near the surface only; each stage's own wall time is
/// reported), then each post-processing step (stage name "post:<type>"). Every large allocation is
/// reserved in a MemoryBudget of `memory_budget_bytes` first.
/// \pre particles not empty, parameters positive and finite, 0 < iso_value < 1
/// \throw InvalidInput for impossible parameters or a grid over the memory budget;
///        Cancelled if ctx is cancelled.
/// \ingroup recon
Reconstruction reconstruct_surface(const ParticleView& particles, const Pipeline& pipeline, Context& ctx = null_context());
/// \brief reconstruct_surface() that frees what `release` names as soon as it can.
Reconstruction reconstruct_surface(const ParticleView& particles, const Pipeline& pipeline, const EarlyRelease& release,
                                   Context& ctx = null_context());

}  // namespace surfrec::recon
