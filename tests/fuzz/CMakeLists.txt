# libFuzzer targets, one per input parser (built only with -DSURFREC_FUZZ=ON and clang).
# scripts/reliability/fuzz.sh builds and runs them; tests/CMakeLists.reliability.txt replays their
# corpora in ordinary builds.
set(SURFREC_FUZZ_TARGETS "")

function(surfrec_add_fuzz_target name source)
  cmake_parse_arguments(F "" "" "LIBS;DEFINITIONS" ${ARGN})
  add_executable(fuzz_${name} ${source})
  target_include_directories(fuzz_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(fuzz_${name} PRIVATE surfrec::core ${F_LIBS})
  target_compile_definitions(fuzz_${name} PRIVATE ${F_DEFINITIONS})
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  set(SURFREC_FUZZ_TARGETS ${SURFREC_FUZZ_TARGETS} fuzz_${name} PARENT_SCOPE)
endfunction()

surfrec_add_fuzz_target(bgeo bgeo_fuzz.cpp)
surfrec_add_fuzz_target(bgeo_gzip bgeo_fuzz.cpp)
surfrec_add_fuzz_target(ply ply_fuzz.cpp)
surfrec_add_fuzz_target(xyz xyz_fuzz.cpp)
surfrec_add_fuzz_target(config config_fuzz.cpp)
surfrec_add_fuzz_target(frame_pattern frame_pattern_fuzz.cpp)
surfrec_add_fuzz_target(vtk_legacy vtk_fuzz.cpp DEFINITIONS SURFREC_FUZZ_FORMAT="vtk" SURFREC_FUZZ_MESH_EXTENSION=".vtk")
surfrec_add_fuzz_target(vtk_xml vtk_fuzz.cpp DEFINITIONS SURFREC_FUZZ_FORMAT="vtk_xml" SURFREC_FUZZ_MESH_EXTENSION=".vtp")
add_custom_target(fuzz_targets DEPENDS ${SURFREC_FUZZ_TARGETS})
