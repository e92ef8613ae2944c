# surfrec-viewer: the ImGui/GLFW front end over surfrec_viewer_core and the renderer.
find_package(glfw3 3.3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(IMGUI REQUIRED IMPORTED_TARGET imgui)

add_executable(surfrec-viewer main.cpp panels.cpp viewer_options.cpp)
target_link_libraries(surfrec-viewer PRIVATE surfrec_viewer_core surfrec_viewer_render surfrec_viewer_view
                      glfw PkgConfig::IMGUI CLI11::CLI11 ${CMAKE_DL_LIBS})
# Fallback for the surfrec binary named in Slurm scripts when none sits beside the viewer.
target_compile_definitions(surfrec-viewer PRIVATE SURFREC_CLI_PATH="$<TARGET_FILE:surfrec>")
install(TARGETS surfrec-viewer)
