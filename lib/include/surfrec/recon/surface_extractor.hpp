#pragma once
/// \file
/// \brief Extraction of the Φ = 0 surface of a level-set field as a triangle mesh.

#include <cstdint>
#include <memory>
#include <string>

#include "surfrec/core/context.hpp"
#include "surfrec/core/memory_budget.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/levelset/field.hpp"

namespace surfrec::recon {

/// \brief What a streamed extraction did, for the statistics.
/// \ingroup recon
struct ExtractionStats {
  std::size_t cell_blocks = 0;       ///< blocks of cells that may hold surface (the rest were skipped)
  std::size_t evaluated_blocks = 0;  ///< field blocks whose samples were computed
  double evaluation_seconds = 0;     ///< wall time in Field::evaluate (the splat)
  double polygonization_seconds = 0; ///< wall time finding vertices and triangles
  std::uint64_t peak_window_bytes = 0;  ///< most samples held at once
};

/// \brief Builds a closed, consistently oriented triangle mesh of Φ = 0 (outward normals,
/// n = −∇Φ/|∇Φ|) from a Field, asking it for the samples of a few slabs of blocks at a time.
/// \ingroup recon
class SurfaceExtractor {
 public:
  virtual ~SurfaceExtractor() = default;
  virtual std::string name() const = 0;
  /// \param field  the level set, asked for the samples of the blocks near the surface
  /// \param ctx    progress ("extraction") and cancellation
  /// \param budget if given, the sample window and the mesh are reserved in it
  /// \param stats  if given, filled in
  /// \throw InvalidInput if the budget is exceeded; Cancelled if ctx is cancelled.
  virtual TriangleMesh extract(const levelset::Field& field, Context& ctx, MemoryBudget* budget,
                               ExtractionStats* stats) const = 0;
  /// \brief The same without budget or statistics.
  TriangleMesh extract(const levelset::Field& field, Context& ctx = null_context()) const {
    return extract(field, ctx, nullptr, nullptr);
  }
};

/// \brief Registry: "marching_cubes" and "marching_tetrahedra".
Registry<SurfaceExtractor>& extractor_registry();

}  // namespace surfrec::recon
