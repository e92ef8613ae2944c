# surfrec-viewer under X: screenshot checks of the display modes and an xdotool input test.
# Both start their own Xvfb through xvfb-run when no DISPLAY is set.
find_package(Python3 COMPONENTS Interpreter)
find_program(XVFB_RUN xvfb-run)
find_program(XDOTOOL xdotool)
add_executable(viewer_png_check png_check.cpp)
target_link_libraries(viewer_png_check PRIVATE surfrec_viewer_stb)  # stb_image, from the renderer's setup

if(Python3_Interpreter_FOUND AND (XVFB_RUN OR DEFINED ENV{DISPLAY}))
  add_test(NAME viewer_screenshot_test
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/screenshot_test.py $<TARGET_FILE:surfrec-viewer>
                   $<TARGET_FILE:surfrec> $<TARGET_FILE:viewer_png_check> ${CMAKE_CURRENT_BINARY_DIR}/tmp/screenshots)
  set_tests_properties(viewer_screenshot_test PROPERTIES TIMEOUT 900 ENVIRONMENT "XVFB_RUN=${XVFB_RUN};OMP_NUM_THREADS=2")
  add_test(NAME viewer_playback_test
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/playback_test.py $<TARGET_FILE:surfrec-viewer>
                   $<TARGET_FILE:surfrec> $<TARGET_FILE:viewer_png_check> ${CMAKE_CURRENT_BINARY_DIR}/tmp/playback)
  set_tests_properties(viewer_playback_test PROPERTIES TIMEOUT 300 ENVIRONMENT "XVFB_RUN=${XVFB_RUN};OMP_NUM_THREADS=2")
  if(XDOTOOL)
    add_test(NAME viewer_xdotool_test
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/xdotool_test.py $<TARGET_FILE:surfrec-viewer>
                     $<TARGET_FILE:surfrec> ${XDOTOOL} ${CMAKE_CURRENT_BINARY_DIR}/tmp/xdotool)
    set_tests_properties(viewer_xdotool_test PROPERTIES TIMEOUT 600 ENVIRONMENT "XVFB_RUN=${XVFB_RUN};OMP_NUM_THREADS=2")
  endif()
else()
  message(STATUS "viewer screenshot/xdotool tests disabled (need python3 and xvfb-run or a DISPLAY)")
endif()
