# surfrec_viewer_core: application state, job control, config editing and the folder/frame model.
# No GL and no ImGui here, so the unit tests drive it without a display.
find_package(Threads REQUIRED)
add_library(surfrec_viewer_core STATIC
  progress_context.cpp folder_model.cpp config_model.cpp reconstruction_job.cpp batch_job.cpp application.cpp)
target_include_directories(surfrec_viewer_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(surfrec_viewer_core PUBLIC surfrec::core Threads::Threads)
if(TARGET surfrec::vtk)
  target_link_libraries(surfrec_viewer_core PRIVATE surfrec::vtk)
  target_compile_definitions(surfrec_viewer_core PRIVATE SURFREC_HAVE_VTK=1)
endif()
if(TARGET surfrec::post)
  target_link_libraries(surfrec_viewer_core PRIVATE surfrec::post)
  target_compile_definitions(surfrec_viewer_core PRIVATE SURFREC_HAVE_OPENMESH=1)
endif()
