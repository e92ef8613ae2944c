#pragma once
// Factories of the built-in components, one per implementation file. The registries are filled
// from these in register_builtins.cpp, the only place that lists them all.

#include <memory>
#include <string>

#include "surfrec/config/param_reader.hpp"

#include "surfrec/kernels/kernel.hpp"
#include "surfrec/levelset/level_set.hpp"
#include "surfrec/neighbors/neighbor_search.hpp"
#include "surfrec/recon/surface_extractor.hpp"

namespace surfrec::detail {

// kernels/kernels.cpp
std::unique_ptr<kernels::Kernel> make_cubic_spline_kernel(config::ParamReader& params);
std::unique_ptr<kernels::Kernel> make_wendland_c2_kernel(config::ParamReader& params);
std::unique_ptr<kernels::Kernel> make_wendland_c4_kernel(config::ParamReader& params);
std::unique_ptr<kernels::Kernel> make_poly6_kernel(config::ParamReader& params);

// neighbors/*.cpp
std::unique_ptr<neighbors::NeighborSearch> make_spatial_hash_search(config::ParamReader& params);
std::unique_ptr<neighbors::NeighborSearch> make_sorted_grid_search(config::ParamReader& params);
std::unique_ptr<neighbors::NeighborSearch> make_brute_force_search(config::ParamReader& params);

// levelset/*.cpp
std::unique_ptr<levelset::LevelSet> make_sph_level_set(config::ParamReader& params);
std::unique_ptr<levelset::LevelSet> make_zhu_bridson_level_set(config::ParamReader& params);
std::unique_ptr<levelset::LevelSet> make_anisotropic_level_set(config::ParamReader& params);

// recon/*.cpp
std::unique_ptr<recon::SurfaceExtractor> make_marching_cubes(config::ParamReader& params);
std::unique_ptr<recon::SurfaceExtractor> make_marching_tetrahedra(config::ParamReader& params);

}  // namespace surfrec::detail
