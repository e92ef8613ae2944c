#pragma once
/// \file
/// \brief The OpenVDB volume format: a reconstruction's level set as `.vdb` grids that Blender's
/// Volume objects and Houdini read.
///
/// A `.vdb` file written by surfrec holds three float grids (and a vector grid) on one world-space transform whose voxel
/// (i, j, k) is the lattice point (i, j, k)·cube_size (voxel size = cube size):
/// - `surface`: a narrow-band signed distance field (grid class level set, negative inside,
///   background = half width × voxel size), rebuilt from the final surface mesh;
/// - `phi`: the level set Φ itself (Φ > 0 inside, surface at Φ = 0), background −c, at every lattice
///   point of the blocks the particles reach whose value differs from the background;
/// - `density`: Φ + c where it is positive, the normalised SPH density (grid class fog volume,
///   background 0): what Blender renders by default.
/// - `velocity` (when the particles have a 3-component float attribute `velocity`): their velocity
///   SPH-interpolated with Shepard normalisation, Σ_j V_j v_j W / Σ_j V_j W, where the density is
///   positive (a vec3s grid, background 0), for motion blur.
/// Grid metadata `surfrec_iso_value` holds c; file metadata `creator` is "surfrec".

#include <filesystem>
#include <memory>
#include <vector>

#include "surfrec/io/volume_io.hpp"

namespace surfrec::vdb {

/// \brief Half width of the `surface` grid's narrow band, in voxels.
inline constexpr float surface_half_width = 3.0f;

/// \brief The C function the plugin exports: writes `volume` into `path` (UTF-8) and returns
/// nullptr, or a message saying what failed (valid until the next call on the same thread).
using PluginWrite = const char* (*)(const io::LevelSetVolume* volume, const char* path);
/// \brief Its exported name. The suffix is the interface's version: raise it whenever
/// io::LevelSetVolume or this signature changes, so that a plugin left from another build is
/// refused ("has no surfrec_vdb_write_v2") instead of misreading the volume.
inline constexpr const char* plugin_write_symbol = "surfrec_vdb_write_v2";

/// \brief Where the plugin is looked for, in order: `$SURFREC_VDB_PLUGIN`, the file this build
/// made, and a file of the same name beside the running executable.
std::vector<std::filesystem::path> plugin_candidates();

/// \brief The `.vdb` volume format. It loads the plugin (the only part linked with OpenVDB, about
/// 55 ms to load) on its first write, so that processes that write no volume never load OpenVDB.
std::unique_ptr<io::VolumeFormat> make_vdb_format();

/// \brief Adds the `.vdb` format to `registry`.
void register_vdb_format(io::VolumeFormatRegistry& registry);

}  // namespace surfrec::vdb
