# surfrec_vdb: the OpenVDB volume format (.vdb). The only target that sees OpenVDB; it stays
# PRIVATE, so nothing that links surfrec::vdb needs the OpenVDB headers.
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

add_library(surfrec_vdb src/vdb_format.cpp)
add_library(surfrec::vdb ALIAS surfrec_vdb)
target_include_directories(surfrec_vdb PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(surfrec_vdb PUBLIC surfrec::core PRIVATE OpenVDB::openvdb)
