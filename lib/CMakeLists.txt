# surfrec_core: everything that computes. Needs only the standard library, OpenMP, zlib, nlohmann-json.
add_library(surfrec_core
  src/core/error.cpp
  src/core/context.cpp
  src/core/attribute.cpp
  src/core/triangle_mesh.cpp
  src/core/platform.cpp
  src/core/plugin.cpp
  src/core/memory_budget.cpp
  src/io/file_util.cpp
  src/io/particle_io.cpp
  src/io/mesh_io.cpp
  src/io/volume_io.cpp
  src/io/bgeo_format.cpp
  src/io/ply_format.cpp
  src/io/xyz_format.cpp
  src/io/vtk_legacy_writer.cpp
  src/io/vtp_writer.cpp
  src/io/obj_format.cpp
  src/io/vtk_legacy_format.cpp
  src/io/vtk_xml_format.cpp
  src/io/xml_parser.cpp
  src/io/base64.cpp
  src/io/inflate.cpp
  src/io/register_builtin_formats.cpp
  src/io/frame_sequence.cpp
  src/config/param_reader.cpp
  src/config/config.cpp
  src/kernels/kernels.cpp
  src/neighbors/spatial_hash_search.cpp
  src/neighbors/sorted_grid_search.cpp
  src/neighbors/brute_force_search.cpp
  src/levelset/density.cpp
  src/levelset/sparse_grid.cpp
  src/levelset/block_index.cpp
  src/levelset/particle_blocks.cpp
  src/levelset/interior_bound.cpp
  src/levelset/proof_targets.cpp
  src/levelset/ellipsoid_bound.cpp
  src/levelset/field.cpp
  src/levelset/sph_level_set.cpp
  src/levelset/zhu_bridson_level_set.cpp
  src/levelset/anisotropy.cpp
  src/levelset/anisotropic_level_set.cpp
  src/recon/mc_table.cpp
  src/recon/marching_cubes.cpp
  src/recon/marching_tetrahedra.cpp
  src/recon/reconstruct.cpp
  src/recon/reconstructor.cpp
  src/recon/particle_filter.cpp
  src/register_builtins.cpp
  src/batch/frame_job.cpp
  src/batch/batch_runner.cpp
  src/batch/post_job.cpp
  src/batch/slurm_script.cpp
)
add_library(surfrec::core ALIAS surfrec_core)
target_include_directories(surfrec_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(surfrec_core PUBLIC OpenMP::OpenMP_CXX nlohmann_json::nlohmann_json PRIVATE ZLIB::ZLIB ${CMAKE_DL_LIBS})
if(WIN32)
  target_link_libraries(surfrec_core PRIVATE psapi)
endif()

# surfrec_post: mesh post-processing (smoothing, decimation, cleanup, attribute transfer), and with
# OpenMesh its plugin surfrec_openmesh, the only target that sees OpenMesh.
add_subdirectory(post)

# surfrec_vdb: the OpenVDB volume format; the only target that sees OpenVDB.
if(SURFREC_WITH_OPENVDB)
  add_subdirectory(vdb)
endif()

# surfrec_components: registers whichever optional modules this build has (post steps, .vdb), so
# the CLI and the viewer accept the same configurations.
add_subdirectory(components)
