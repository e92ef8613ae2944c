# surfrec_viewer_core: application state, job control, config editing and the folder/frame model.
# No GL and no ImGui here, so the unit tests drive it without a display.
find_package(Threads REQUIRED)
add_library(surfrec_viewer_core STATIC
  progress_context.cpp folder_model.cpp config_model.cpp reconstruction_job.cpp batch_job.cpp
  mesh_sequence.cpp sequence_cache.cpp playback.cpp sequence_player.cpp application.cpp)
target_include_directories(surfrec_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(surfrec_viewer_core PUBLIC surfrec::core surfrec::components Threads::Threads)
