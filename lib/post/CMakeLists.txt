# surfrec_post: mesh post-processing steps (smoothing, decimation, cleanup, attribute transfer),
# built everywhere. OpenMesh is seen only by surfrec_openmesh, a plugin module that surfrec_post
# loads when a step first asks for OpenMesh (decimate's method "openmesh"): other processes never
# load OpenMesh, and builds without it (MinGW, a Windows build without the vcpkg feature) have
# every step but that method.
add_library(surfrec_post
  src/mesh_util.cpp
  src/point_grid.cpp
  src/smoothing.cpp
  src/decimate.cpp
  src/openmesh_loader.cpp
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
target_link_libraries(surfrec_post PUBLIC surfrec::core PRIVATE OpenMP::OpenMP_CXX)

# surfrec_openmesh: OpenMesh's Decimater behind decimate's method "openmesh", loaded on first use.
# It compiles the one helper it shares with surfrec_post (mesh_util.cpp) itself: surfrec_post
# depends on the plugin being built, so the plugin cannot link surfrec_post.
if(NOT SURFREC_WITH_OPENMESH)
  return()
endif()
find_package(OpenMesh QUIET)
if(NOT OpenMesh_FOUND OR NOT TARGET OpenMeshCore OR NOT TARGET OpenMeshTools)
  message(WARNING "OpenMesh (targets OpenMeshCore, OpenMeshTools) not found: the OpenMesh plugin (decimate's "
                  "method \"openmesh\") is not built. Set SURFREC_WITH_OPENMESH=OFF to silence this.")
  return()
endif()
add_library(surfrec_openmesh MODULE src/openmesh_decimate.cpp src/openmesh_adapter.cpp src/mesh_util.cpp)
set_target_properties(surfrec_core PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the plugin
target_link_libraries(surfrec_openmesh PRIVATE surfrec::core OpenMeshCore OpenMeshTools OpenMP::OpenMP_CXX)
# OpenMesh's headers use M_PI; MSVC only defines it on request.
target_compile_definitions(surfrec_openmesh PRIVATE _USE_MATH_DEFINES)
target_compile_definitions(surfrec_post PRIVATE SURFREC_OPENMESH_PLUGIN_FILE="$<TARGET_FILE:surfrec_openmesh>")
add_dependencies(surfrec_post surfrec_openmesh)
install(TARGETS surfrec_openmesh LIBRARY DESTINATION bin RUNTIME DESTINATION bin)
