# Renderer tests: a real GL 3.3 core context (GLFW window), images read back and checked.
# Without a display they run under Xvfb (xvfb-run); if that is missing they are not registered.
find_package(glfw3 3.3 QUIET)
if(NOT TARGET glfw OR NOT TARGET surfrec_viewer_render)
  message(STATUS "viewer_render_test: GLFW or the renderer is missing, not built")
  return()
endif()

add_executable(viewer_render_test scene_renderer_test.cpp framebuffer_png_test.cpp upload_test.cpp gl_test_context.cpp)
target_link_libraries(viewer_render_test PRIVATE surfrec_test_main surfrec_viewer_render surfrec_viewer_stb glfw)

find_program(SURFREC_XVFB_RUN xvfb-run)
if(WIN32 OR APPLE)
  add_test(NAME viewer_render_test COMMAND viewer_render_test)
elseif(SURFREC_XVFB_RUN)
  # Uses the display the tests run with, or a private Xvfb server when there is none.
  add_test(NAME viewer_render_test
           COMMAND sh -c "if [ -n \"$DISPLAY\" ]; then exec \"$0\"; else exec \"$1\" -a -s '-screen 0 1280x1024x24' \"$0\"; fi"
                   $<TARGET_FILE:viewer_render_test> ${SURFREC_XVFB_RUN})
else()
  message(STATUS "viewer_render_test: xvfb-run not found, the renderer test is built but not registered")
  return()
endif()
set_tests_properties(viewer_render_test PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=2")
