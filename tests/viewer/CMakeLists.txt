# Viewer tests: viewer_core unit tests (no display), the view/render layers' own tests, and the
# application's screenshot and xdotool tests under Xvfb.
surfrec_add_test(viewer_core_test
  core/folder_model_test.cpp core/config_model_test.cpp core/reconstruction_job_test.cpp
  core/batch_job_test.cpp core/application_test.cpp core/sequence_cache_test.cpp core/playback_test.cpp
  core/application_playback_test.cpp
  LIBS surfrec_viewer_core)
target_compile_definitions(viewer_core_test PRIVATE SURFREC_CLI="$<TARGET_FILE:surfrec>")
add_dependencies(viewer_core_test surfrec)
set_tests_properties(viewer_core_test PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2" TIMEOUT 300)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/view/CMakeLists.txt)
  add_subdirectory(view)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/render/CMakeLists.txt)
  add_subdirectory(render)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/app/CMakeLists.txt AND TARGET surfrec-viewer)
  add_subdirectory(app)
endif()
