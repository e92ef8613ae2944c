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
foreach(plugin surfrec_vdb surfrec_openmesh)
  if(TARGET ${plugin})
    add_dependencies(surfrec_python ${plugin})
    add_custom_command(TARGET surfrec_python POST_BUILD
      COMMAND ${CMAKE_COMMAND} -E copy_if_different $<TARGET_FILE:${plugin}> ${SURFREC_PYTHON_PACKAGE}/
      VERBATIM)
  endif()
endforeach()
