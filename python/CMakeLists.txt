# The `surfrec` Python module: build/python/surfrec/ is an importable package
# (PYTHONPATH=build/python python3 -c "import surfrec"); scripts/install-python.sh installs it.
find_package(pybind11 2.6 CONFIG REQUIRED)

pybind11_add_module(surfrec_python MODULE NO_EXTRAS  # no LTO: a long link and false -Warray-bounds in it
  src/module.cpp
  src/objects.cpp
  src/context_bridge.cpp
  src/bind_data.cpp
  src/bind_config.cpp
  src/bind_reconstruct.cpp)
target_link_libraries(surfrec_python PRIVATE surfrec::core surfrec::components OpenMP::OpenMP_CXX)
set(SURFREC_PYTHON_PACKAGE ${PROJECT_BINARY_DIR}/python/surfrec)
set_target_properties(surfrec_python PROPERTIES
  OUTPUT_NAME _surfrec
  LIBRARY_OUTPUT_DIRECTORY ${SURFREC_PYTHON_PACKAGE})

# The pure-Python part of the package (the stubs and the marker that it has them) beside the module.
foreach(file __init__.py __init__.pyi py.typed)
  configure_file(surfrec/${file} ${SURFREC_PYTHON_PACKAGE}/${file} COPYONLY)
endforeach()
# pybind11 and nlohmann/json are most of each file's compile time: parse them once.
target_precompile_headers(surfrec_python PRIVATE <pybind11/pybind11.h> <pybind11/numpy.h> <pybind11/stl.h>
                          <nlohmann/json.hpp>)

# The plugins (OpenVDB, OpenMesh) beside the module, so that an installed copy of the package has
# them too (surfrec/__init__.py points SURFREC_VDB_PLUGIN and SURFREC_OPENMESH_PLUGIN at them).
# Each copy depends on its plugin's file, so a rebuilt plugin is copied again even when the module
# itself is not relinked.
set(plugin_copies "")
foreach(plugin surfrec_vdb surfrec_openmesh)
  if(TARGET ${plugin})
    set(copy ${SURFREC_PYTHON_PACKAGE}/${CMAKE_SHARED_MODULE_PREFIX}${plugin}${CMAKE_SHARED_MODULE_SUFFIX})
    add_custom_command(OUTPUT ${copy}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${SURFREC_PYTHON_PACKAGE}
      COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:${plugin}> ${copy}
      DEPENDS ${plugin} $<TARGET_FILE:${plugin}>
      VERBATIM)
    list(APPEND plugin_copies ${copy})
  endif()
endforeach()
if(plugin_copies)
  add_custom_target(surfrec_python_plugins ALL DEPENDS ${plugin_copies})
  add_dependencies(surfrec_python surfrec_python_plugins)
endif()
