# surfrec_vdb: the OpenVDB volume format (.vdb), a plugin module. The only target that sees OpenVDB.
#
# Debian's FindOpenVDB.cmake also asks for Boost iostreams (delayed loading), which surfrec does not
# use, so the library is imported directly; elsewhere (vcpkg) OpenVDB's own package config is used.
find_package(OpenVDB CONFIG QUIET)
if(NOT TARGET OpenVDB::openvdb)
  find_path(SURFREC_OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
  find_library(SURFREC_OPENVDB_LIBRARY openvdb)
  find_package(TBB QUIET)
  find_package(Imath QUIET)
  if(NOT SURFREC_OPENVDB_INCLUDE_DIR OR NOT SURFREC_OPENVDB_LIBRARY OR NOT TARGET TBB::tbb OR NOT TARGET Imath::Imath)
    message(WARNING "OpenVDB (with TBB and Imath) not found: .vdb output is not built. "
                    "Set SURFREC_WITH_OPENVDB=OFF to silence this.")
    return()
  endif()
  add_library(OpenVDB::openvdb UNKNOWN IMPORTED GLOBAL)
  set_target_properties(OpenVDB::openvdb PROPERTIES
    IMPORTED_LOCATION ${SURFREC_OPENVDB_LIBRARY}
    INTERFACE_INCLUDE_DIRECTORIES ${SURFREC_OPENVDB_INCLUDE_DIR}
    INTERFACE_LINK_LIBRARIES "TBB::tbb;Imath::Imath")
else()
  set_target_properties(OpenVDB::openvdb PROPERTIES IMPORTED_GLOBAL TRUE)  # the tests read files back with it
endif()

# The writer is a plugin, loaded only when a .vdb is written: libopenvdb takes about 55 ms to load,
# which every surfrec process would pay otherwise.
add_library(surfrec_vdb MODULE src/vdb_format.cpp)
set_target_properties(surfrec_core PROPERTIES POSITION_INDEPENDENT_CODE ON)  # linked into the plugin
target_include_directories(surfrec_vdb PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(surfrec_vdb PRIVATE surfrec::core OpenVDB::openvdb)

# surfrec_vdb_loader: the ".vdb" volume format that loads the plugin on first use (no OpenVDB).
add_library(surfrec_vdb_loader STATIC src/vdb_loader.cpp)
add_library(surfrec::vdb ALIAS surfrec_vdb_loader)
target_include_directories(surfrec_vdb_loader PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(surfrec_vdb_loader PUBLIC surfrec::core)
target_compile_definitions(surfrec_vdb_loader PRIVATE SURFREC_VDB_PLUGIN_FILE="$<TARGET_FILE:surfrec_vdb>")
add_dependencies(surfrec_vdb_loader surfrec_vdb)
