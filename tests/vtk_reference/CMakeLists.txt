# surfrec_vtk: the VTK IO adapter. VTK stays PRIVATE so nothing that links surfrec::vtk sees VTK.
find_package(VTK QUIET COMPONENTS CommonCore CommonDataModel IOCore IOLegacy IOXML IOPLY)
if(NOT VTK_FOUND)
  message(WARNING "VTK (components CommonCore CommonDataModel IOCore IOLegacy IOXML IOPLY) not found: "
                  "surfrec_vtk is not built. Set SURFREC_WITH_VTK=OFF to silence this.")
  return()
endif()
if(VTK_VERSION VERSION_LESS 9.1)
  message(FATAL_ERROR "surfrec_vtk needs VTK 9.1 or newer, found ${VTK_VERSION}")
endif()

add_library(surfrec_vtk src/vtk_formats.cpp)
add_library(surfrec::vtk ALIAS surfrec_vtk)
target_include_directories(surfrec_vtk PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(surfrec_vtk
  PUBLIC surfrec::core
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::IOCore VTK::IOLegacy VTK::IOXML VTK::IOPLY)
vtk_module_autoinit(TARGETS surfrec_vtk
  MODULES VTK::CommonCore VTK::CommonDataModel VTK::IOCore VTK::IOLegacy VTK::IOXML VTK::IOPLY)
