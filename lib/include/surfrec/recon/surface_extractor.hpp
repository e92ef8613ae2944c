#pragma once
/// \file
/// \brief Extraction of the Φ = 0 surface from a sparse grid as a triangle mesh.

#include <memory>
#include <string>

#include "surfrec/core/context.hpp"
#include "surfrec/core/registry.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::recon {

/// \brief Builds a closed, consistently oriented triangle mesh of Φ = 0 (outward normals,
/// n = −∇Φ/|∇Φ|) from a SparseGrid.
/// \ingroup recon
class SurfaceExtractor {
 public:
  virtual ~SurfaceExtractor() = default;
  virtual std::string name() const = 0;
  virtual TriangleMesh extract(const levelset::SparseGrid& grid, Context& ctx) const = 0;
};

/// \brief Registry: "marching_cubes" and "marching_tetrahedra".
Registry<SurfaceExtractor>& extractor_registry();

}  // namespace surfrec::recon
