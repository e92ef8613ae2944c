#pragma once
/// \file
/// \brief Writing a reconstruction's level set as a volume file (OpenVDB `.vdb`); the format is
/// chosen by the file extension, as for meshes.

#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "surfrec/core/particle_set.hpp"
#include "surfrec/core/triangle_mesh.hpp"
#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/sparse_grid.hpp"

namespace surfrec::io {

/// \brief What a volume file is made from: the level set's samples and the surface extracted from it.
struct LevelSetVolume {
  /// Φ at the lattice points (i, j, k)·cube_size (Φ > 0 inside), the blocks the particles reach.
  const levelset::SparseGrid* phi = nullptr;
  float iso_value = 0.6f;  ///< c of Φ = −c + Σ_j V_j W: Φ + c is the normalised density
  /// The final surface (after post-processing), for a signed distance field; may be empty.
  const TriangleMesh* surface = nullptr;
  /// Optional, for a velocity grid: the reconstructed particles (their float attribute "velocity",
  /// 3 components), their normalised densities ρ_j and the reconstruction's kernel.
  const ParticleView* particles = nullptr;
  std::span<const float> densities{};
  const kernels::KernelTable* kernel = nullptr;
};

/// \brief A volume file format. Implementations are stateless.
/// \ingroup io
class VolumeFormat {
 public:
  virtual ~VolumeFormat() = default;
  virtual std::string name() const = 0;
  /// \brief Lower-case extensions including the dot.
  virtual std::vector<std::string> extensions() const = 0;
  /// \brief Throws an IoError naming `path` if the format cannot write here (e.g. a plugin it
  /// needs is missing), before anything is written.
  virtual void check_available(const std::filesystem::path& path) const { (void)path; }
  /// \brief Writes `volume` into `path` (the caller handles the temporary name; see write_volume()).
  /// \throw IoError naming the file.
  virtual void write(const LevelSetVolume& volume, const std::filesystem::path& path) const = 0;
};

/// \brief The registered volume formats (none in a build without OpenVDB).
/// \ingroup io
class VolumeFormatRegistry {
 public:
  void add(std::unique_ptr<VolumeFormat> format);
  /// \brief The format writing the extension of `path`, or nullptr.
  const VolumeFormat* find(const std::filesystem::path& path) const;
  /// \brief Extensions that can be written, e.g. {".vdb"}.
  std::vector<std::string> extensions() const;

 private:
  std::vector<std::unique_ptr<VolumeFormat>> formats_;
};

/// \brief The process-wide volume format registry (filled by register_optional_components()).
VolumeFormatRegistry& volume_formats();

/// \brief True if `path` has the extension of a registered volume format.
bool is_volume_path(const std::filesystem::path& path);

/// \brief Writes a volume atomically (a temporary file in the target folder, then renamed).
/// \throw IoError naming the file: no format for its extension, no level set, or a write failure.
void write_volume(const LevelSetVolume& volume, const std::filesystem::path& path);

}  // namespace surfrec::io
