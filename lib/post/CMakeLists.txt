# surfrec_post: mesh post-processing steps (smoothing, decimation, cleanup, attribute transfer).
# The only target that sees OpenMesh; it stays PRIVATE, so nothing that links surfrec::post needs
# the OpenMesh headers.
find_package(OpenMesh QUIET)
if(NOT OpenMesh_FOUND OR NOT TARGET OpenMeshCore OR NOT TARGET OpenMeshTools)
  message(WARNING "OpenMesh (targets OpenMeshCore, OpenMeshTools) not found: surfrec_post is not built. "
                  "Set SURFREC_WITH_OPENMESH=OFF to silence this.")
  return()
endif()

add_library(surfrec_post
  src/openmesh_adapter.cpp
  src/mesh_util.cpp
  src/point_grid.cpp
  src/smoothing.cpp
  src/decimate.cpp
  src/qem_decimate.cpp
  src/cleanup.cpp
  src/transfer_attributes.cpp
  src/local_collapse.cpp
  src/mc_cleanup.cpp
  src/barnacles.cpp
  src/normals.cpp
  src/clip_box.cpp
  src/quads.cpp
  src/register_post_steps.cpp
)
add_library(surfrec::post ALIAS surfrec_post)
target_include_directories(surfrec_post PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(surfrec_post PUBLIC surfrec::core PRIVATE OpenMeshCore OpenMeshTools OpenMP::OpenMP_CXX)
# OpenMesh's headers use M_PI; MSVC only defines it on request.
target_compile_definitions(surfrec_post PRIVATE _USE_MATH_DEFINES)
