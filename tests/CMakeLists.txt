find_package(doctest REQUIRED)

set(SURFREC_SHARED_DATA "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Folder with the shared simulator data (tests that need it skip when it is missing, fail under CI=true)")

add_library(surfrec_test_main STATIC helpers/test_main.cpp helpers/test_data.cpp)
target_include_directories(surfrec_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(surfrec_test_main PUBLIC surfrec::core doctest::doctest ZLIB::ZLIB)
target_compile_definitions(surfrec_test_main PRIVATE
  SURFREC_SHARED_DATA="${SURFREC_SHARED_DATA}"
  SURFREC_TEST_TMP="${CMAKE_CURRENT_BINARY_DIR}/tmp")

# surfrec_add_test(NAME source... [LIBS lib...]): one doctest executable, one ctest entry.
function(surfrec_add_test name)
  cmake_parse_arguments(T "" "" "LIBS" ${ARGN})
  add_executable(${name} ${T_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE surfrec_test_main ${T_LIBS})
  add_test(NAME ${name} COMMAND ${name})
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2")
  # doctest and nlohmann/json are parsed once per test executable rather than once per file.
  list(LENGTH T_UNPARSED_ARGUMENTS sources)
  if(sources GREATER 1)
    target_precompile_headers(${name} PRIVATE <doctest/doctest.h> <nlohmann/json.hpp> <string> <vector>)
  endif()
endfunction()

surfrec_add_test(core_test core/triangle_mesh_test.cpp core/context_test.cpp core/platform_test.cpp core/page_buffer_test.cpp
                 core/plugin_test.cpp)
add_executable(allocator_restart_probe core/allocator_restart_probe.cpp)
target_link_libraries(allocator_restart_probe PRIVATE surfrec::core)
target_compile_definitions(core_test PRIVATE SURFREC_ALLOCATOR_PROBE="$<TARGET_FILE:allocator_restart_probe>")
add_dependencies(core_test allocator_restart_probe)
target_include_directories(core_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)  # core/page_buffer.hpp
surfrec_add_test(config_test config/param_reader_test.cpp config/config_test.cpp)
surfrec_add_test(io_test io/bgeo_format_test.cpp io/ply_format_test.cpp io/xyz_format_test.cpp
                 io/mesh_io_test.cpp io/shared_data_test.cpp io/obj_format_test.cpp)
# The built-in VTK readers (no VTK needed); their tests compare with VTK's own readers when VTK is there.
# surfrec::vtk is tests/vtk_reference/, added by the top-level CMakeLists.txt before this folder.
foreach(t vtk_legacy vtk_xml)
  if(TARGET surfrec::vtk)
    surfrec_add_test(io_${t}_test io/${t}_format_test.cpp LIBS surfrec::vtk)
    target_compile_definitions(io_${t}_test PRIVATE SURFREC_TEST_WITH_VTK=1)
  else()
    surfrec_add_test(io_${t}_test io/${t}_format_test.cpp)
  endif()
  target_include_directories(io_${t}_test PRIVATE ${PROJECT_SOURCE_DIR}/lib/src)
endforeach()
if(TARGET surfrec::vtk)
  surfrec_add_test(io_vtp_writer_test io/vtp_writer_test.cpp LIBS surfrec::vtk)
  target_compile_definitions(io_vtp_writer_test PRIVATE SURFREC_TEST_WITH_VTK=1)
else()
  surfrec_add_test(io_vtp_writer_test io/vtp_writer_test.cpp)
endif()
if(TARGET surfrec::vtk)
  surfrec_add_test(io_vtk_test io/vtk_formats_test.cpp LIBS surfrec::vtk)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.recon.txt)
  include(${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.recon.txt)
endif()
# Viewer tests (viewer_core unit tests, renderer and screenshot tests under Xvfb) live with their own registrations.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/viewer/CMakeLists.txt AND TARGET surfrec_viewer_core)
  add_subdirectory(viewer)
endif()
# Reliability: fault-injection tests and the regression inputs found by fuzzing.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.reliability.txt)
  include(${CMAKE_CURRENT_SOURCE_DIR}/CMakeLists.reliability.txt)
endif()

# The Python module's pytest suite, against this build's module and CLI.
if(TARGET surfrec_python)
  add_test(NAME python_test
           COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/python)
  set_tests_properties(python_test PROPERTIES ENVIRONMENT
    "PYTHONPATH=${PROJECT_BINARY_DIR}/python;SURFREC_CLI=$<TARGET_FILE:surfrec>;OMP_NUM_THREADS=2")
endif()

# The Blender add-on in real, headless Blender (Debian's blender runs the system Python the module is
# built for): installs it into an empty profile, re-meshes on frame_set, bakes, reopens surfrec's .obj.
find_program(BLENDER_EXECUTABLE blender)
if(TARGET surfrec_python AND BLENDER_EXECUTABLE)
  add_test(NAME blender_addon_test
           COMMAND ${BLENDER_EXECUTABLE} -b --factory-startup --python-exit-code 1
                   --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/test_addon.py --
                   --cli $<TARGET_FILE:surfrec> --addon ${PROJECT_SOURCE_DIR}/python/blender/surfrec_blender
                   --workdir ${CMAKE_CURRENT_BINARY_DIR}/tmp/blender_addon)
  set_tests_properties(blender_addon_test PROPERTIES TIMEOUT 300 ENVIRONMENT
    "SURFREC_PYTHONPATH=${PROJECT_BINARY_DIR}/python;OMP_NUM_THREADS=2")
  # The interactive path (worker thread, modal monitor, Esc) needs a window: under Xvfb.
  find_program(XVFB_RUN xvfb-run)
  if(XVFB_RUN)
    add_test(NAME blender_addon_ui_test
             COMMAND ${XVFB_RUN} -a -s "-screen 0 1280x800x24" ${BLENDER_EXECUTABLE} --factory-startup
                     --enable-event-simulate --python-exit-code 1
                     --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/test_addon_ui.py --
                     --cli $<TARGET_FILE:surfrec> --workdir ${CMAKE_CURRENT_BINARY_DIR}/tmp/blender_addon_ui)
    set_tests_properties(blender_addon_ui_test PROPERTIES TIMEOUT 300 ENVIRONMENT
      "SURFREC_PYTHONPATH=${PROJECT_BINARY_DIR}/python;OMP_NUM_THREADS=2")
  endif()
endif()
